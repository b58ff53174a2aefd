// Typed case configuration: a case file (strict TOML) and its command-line overrides are parsed
// once into these structs and every value is checked at load (finite, range, cross-key), with
// key and value in the message. Nothing below config/ looks a value up by its key. The schema
// (key, type, unit, default, scenes that use it, documentation) lives in config.cpp and binds
// each key to its field, so the resolved case written beside every result is generated from the
// typed values themselves.
#pragma once
#include <cmath>
#include <map>
#include <optional>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "ngf/mesh/grid.hpp"
#include "ngf/physics/rheology.hpp"

namespace ngf {

enum class SceneKind { planar_shear, annular, chute, split_bottom };
enum class Mode { steady, transient, transient_to_steady };
enum class DriveKind { speed, stress, torque };          // planar: speed | stress; annular: speed | torque
// automatic: estimate for steady, uniform otherwise; file: the state of an earlier result (initial.file)
enum class InitialKind { automatic, estimate, uniform, file };
enum class SteadyMethod { automatic, newton, ptc };
enum class ReducedStart { dynamic, estimate };
enum class SplitProfile { linear, smooth };
// Where pressure.P_min floors the pressure: in I only, or in P/g, mu = tau/P and I.
enum class PressureFloor { inertial, full };
enum class FluidityBCKind { zero_flux, value };

// Names as written in case files and outputs ("planar_shear", "transient-to-steady", ...).
std::string to_string(SceneKind);
std::string to_string(Mode);
std::string to_string(Form);  // Form: physics/rheology.hpp
std::string to_string(DriveKind);
bool is_2d(SceneKind s);  // the split-bottom cell; every other scene is one column of cells

struct CaseConfig {
  std::string name;  // file and directory names: letters, digits, '_', '-', '.' (at most max_name_length)
  SceneKind scene = SceneKind::annular;
  Mode mode = Mode::steady;
  Form form = Form::dynamic;

  std::string material_preset = "hydrogel";
  Material material;  // preset applied, "auto" keys resolved, validated (mu_s, b, alpha, d, rho, phi, t0 > 0, A > 0, drho >= 0, phi <= 1)

  double G = 9.81;  // gravity.G (m/s^2)

  struct Geometry {
    double L = 0.048;                       // planar gap (m)
    double R_i = 0.02, R_o = 0.06;          // annulus (m)
    double H = 0.048;                       // chute thickness; split-bottom fill height (scene default 0.05) (m)
    double theta_deg = 11.0;                // chute tilt (deg)
    double R_S = 0.0475, R_shaft = 0.005, R_out = 0.07;  // split-bottom radii (m)
    double split_width = 0.0;               // resolved ("auto" = d) (m)
    SplitProfile split_profile = SplitProfile::linear;
  } geometry;

  struct Drive {
    DriveKind kind = DriveKind::speed;
    double wall_speed = 1e-3;    // m/s (planar, speed)
    double wall_stress = NAN;    // Pa (planar, stress); NaN when unset
    double inner_speed = 0.01;   // rad/s (annular, speed)
    double inner_torque = NAN;   // N m/m (annular, torque); NaN when unset
    double omega0 = 0.02;        // rad/s (split_bottom)
  } drive;

  struct Pressure {
    double P_top = 100.0;   // Pa (scene defaults: chute and split_bottom 0)
    bool gravity = false;   // planar: the weight of the layer adds to P
    double P_min = 0.0;     // resolved ("auto" = phi drho G_n d / 2, 0 without gravity) (Pa)
    PressureFloor floor = PressureFloor::inertial;  // where P_min applies (docs/model.md section 3)
  } pressure;

  struct Fluidity {
    FluidityBCKind bc_lo = FluidityBCKind::zero_flux, bc_hi = FluidityBCKind::zero_flux;  // chute: bc_lo = value
    double g_lo = 0.0, g_hi = 0.0;  // 1/s
  } fluidity;

  struct Grid {
    int n = 400;                    // 1D cells
    Cluster cluster = Cluster::none;
    double beta = 0.0;
    int nr = 120, nz = 60;          // split-bottom cells
    double r_beta = 3.0, z_beta = 1.5, r_wall_beta = 0.0;
  } grid;

  struct Initial {
    InitialKind kind = InitialKind::automatic;
    std::optional<double> g;  // nullopt = "auto": 1e-3 times the scene's nominal fluidity (resolved by the scene) (1/s)
    // initial.kind = "file": the HDF5 result (or checkpoint) to start from, which of its states
    // (snapshot -1: the final fields; else a snapshot index, or the snapshot nearest to `time`),
    // and whether the run continues at the time of that state (a restart) instead of t = 0.
    std::string file;
    long snapshot = -1;
    double time = NAN;   // s; NaN: by snapshot
    bool resume = false;
  } initial;

  struct Solver {
    double rtol = 1e-6, atol = 1e-8, ftol = 1e-10;
    int max_iters = 100;
    double t_end = 1e4;                 // resolved ("auto" = 1e4 t0) (s)
    int n_out = 40;
    std::vector<double> output_times;   // s
    long max_steps = 100000;
    double ss_tol = 1e-6;
    bool polish = true;
    double handover = 1.0;              // steady measure at which KINSOL is first tried (0: at ss_tol only)
    ReducedStart reduced_start = ReducedStart::dynamic;
    SteadyMethod steady_method = SteadyMethod::automatic;
    bool sequencing = true;
    double mu_eps = 1e-9;
    double arrest_ratio = 1e-12;
  } solver;

  struct Output {
    std::string dir;                 // "" = out/<name>
    double checkpoint_s = 0.0;       // a transient writes its state every this many seconds of wall time (0: never)
    long checkpoint_steps = 0;       // ... and every this many IDA steps (0: never)
    std::vector<double> probes;      // 1D: positions (m); split_bottom: pairs (r/R_S, z/H); empty = scene default
    bool local_solution = false;
    bool snapshots = true;
  } output;

  struct Check {
    // bounds on the form differences, asserted when set (NaN: reported only)
    double max_dw_forms = std::numeric_limits<double>::quiet_NaN(), max_dg_forms = std::numeric_limits<double>::quiet_NaN();
    bool stability = true;
    double perturbation = 1e-3;
  } check;

  struct Series {
    std::string key;                 // "" = a single run
    std::vector<double> values;
  } series;

  // `ngf onset`: the load parameter whose critical value is found (docs/model.md section 6).
  struct Onset {
    std::string parameter;           // a numeric case key; "" = the scene's load (chute geometry.H, ...)
    std::vector<double> bracket;     // [lo, hi] enclosing the onset; empty = searched from the case's value
    double rtol = 1e-10;             // relative tolerance of the critical value
  } onset;

  // A protocol (docs/model.md section 9): stages run one after another from t = 0, each setting
  // drive and load keys of the scene (schedule_keys) to a value stepped to at its start (held
  // through the stage) or ramped linearly from the value at its start; keys a stage does not set
  // keep their value. Empty: the case's constant drive to solver.t_end.
  struct Schedule {
    struct Setting {
      std::string key;    // a case key, e.g. "drive.omega0"
      double value = 0.0;
      bool ramp = false;  // linear from the value at the stage start to `value` at its end
    };
    struct Stage {
      std::string name;
      double duration = 0.0;      // s; the cap of an until-steady stage
      bool until_steady = false;  // ends early once the steady measure falls below solver.ss_tol
      std::vector<Setting> settings;
    };
    std::vector<Stage> stages;  // as listed in [[schedule.stage]]
    // The shorthand of a step-wise shear, [schedule.stepwise]: `count` times, the scene's speed
    // drive at `speed` for a travel (rotation in rad, displacement in m) of `travel`, then at 0 for
    // `pause` seconds; after the listed stages. count = 0: none.
    struct Stepwise {
      double speed = 0.0, travel = 0.0, pause = 0.0;
      long count = 0;
    } stepwise;
    bool empty() const { return stages.empty() && stepwise.count == 0; }
  } schedule;

  // What a case may ask for, checked at load before any work; raised on purpose by the case.
  struct Limits {
    long max_cells = 1000000;        // 1D grid.n, split_bottom grid.nr x grid.nz
    long max_outputs = 10000;        // output times of a transient
    double max_output_mb = 500.0;    // estimated time series of a transient (file and memory) (MB)
    long max_series = 1000;          // members of a series
  } limits;

  // Keys given in the file or by an override (the resolved case marks them "set").
  std::set<std::string> user_set;
  // Keys that were "auto" and have been resolved (the template keeps them "auto").
  std::set<std::string> auto_keys;

  bool is_series() const { return !series.key.empty(); }
};

// Bounds on what is read before any parsing: a case file (or text) of at most max_case_bytes,
// arrays and inline tables nested at most max_toml_nesting deep, keys and table headers of at
// most max_key_parts dotted parts (the TOML parser recurses on each), names of at most
// max_name_length characters (they become file names, with suffixes, under a 255-byte limit).
inline constexpr std::size_t max_case_bytes = 1 << 20;
inline constexpr int max_toml_nesting = 64;
inline constexpr int max_key_parts = 64;
inline constexpr std::size_t max_name_length = 200;

// Loads and validates a case file; `overrides` are "key=value" (value in TOML syntax, or a bare
// word taken as a string; one line). The path must name a regular file (not a directory, FIFO
// or device). Throws InputError naming the path or the key, the value and the fix.
CaseConfig load_case_file(const std::string& path, const std::vector<std::string>& overrides = {});
// The same from TOML text; `name` is the default case name (the file stem).
CaseConfig load_case_text(const std::string& toml_text, const std::string& name,
                          const std::vector<std::string>& overrides = {});
// The built-in default case (annular Couette flow) with overrides; named default_<scene>.
CaseConfig builtin_case(const std::vector<std::string>& overrides = {});

// A copy with more overrides applied and everything validated again ("auto" keys resolved
// again from the new values). How studies derive their cases.
CaseConfig with_overrides(const CaseConfig& c, const std::vector<std::string>& overrides);

// The value of a numeric key of the case (number, integer, or a resolved "auto"), for studies that
// vary a key. Throws InputError naming the key when it is unknown, not numeric, or not used by the
// case's scene; `what` names the option that gave the key ("onset.parameter").
double numeric_value(const CaseConfig& c, const std::string& key, const std::string& what);

// The members of a series: `base` without its series, each with series.key set to one of the
// values and named <base>_<key><value>, validated as cases of their own. O(N) in the number of
// values (a member does not copy the value list). Throws InputError naming the member.
std::vector<CaseConfig> series_members(const CaseConfig& base);

// The stages of the case's schedule: the listed ones, then the step-wise shorthand expanded
// ("step k" at the speed, "pause k" at 0). Empty without a schedule.
std::vector<CaseConfig::Schedule::Stage> schedule_stages(const CaseConfig& c);
// Sum of the stage durations (s); 0 without a schedule.
double schedule_duration(const CaseConfig& c);
// The keys a schedule of the case's scene may set: the drive of drive.kind (a wall speed,
// stress or torque; a chute's tilt geometry.theta_deg; omega0) and pressure.P_top.
std::vector<std::string> schedule_keys(const CaseConfig& c);
// The scene's speed drive key (what the step-wise shorthand sets): "" where there is none (a
// chute, a stress- or torque-driven wall).
std::string schedule_speed_key(const CaseConfig& c);
// The value of a schedule key in the case (its constant drive).
double schedule_value(const CaseConfig& c, const std::string& key);
// A copy with schedule keys set to the given values, not validated again: a stage value may be
// what a constant case refuses (a zero speed in a pause). For the scene at a moment of a schedule.
CaseConfig with_schedule_values(const CaseConfig& c, const std::map<std::string, double>& values);

// Values that only a scene can resolve (e.g. "initial.g" from its nominal fluidity), by key.
using ResolvedValues = std::map<std::string, double>;

// The resolved case as TOML: every key the scene uses, with the value used, unit, doc and
// whether it was set; `scene_values` fills the keys the scene resolved. It loads back as it is.
std::string resolved_toml(const CaseConfig& c, const ResolvedValues& scene_values = {});
// The documented template of the case's scene: like resolved_toml, "auto" keys left "auto".
std::string template_toml(const CaseConfig& c);

// The schema, for documentation and tests: every key with type, unit, default and doc.
struct KeyDoc {
  std::string key, type, unit, doc, default_text;
  std::vector<std::string> scenes;   // empty = every scene
  std::vector<std::string> choices;  // allowed strings; empty = any
};
const std::vector<KeyDoc>& case_keys();

}  // namespace ngf
