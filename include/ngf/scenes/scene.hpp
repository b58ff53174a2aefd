// A scene is one of the flows of docs/model.md section 5, built from a typed case: it provides
// the grid, the model specification on any grid of its family (for grid sequencing), the
// initial state, and its own diagnostics and outputs. The Simulation (sim/) runs any scene the
// same way; a new scene is one class here and one line in Scene::create.
#pragma once
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/model/antiplane_model.hpp"

namespace ngf {

// Cells per direction; ny = 0 for a scene that is one column of cells (1D).
struct GridSize {
  int nx = 0, ny = 0;
  bool two_d() const { return ny > 0; }
  long cells() const { return static_cast<long>(nx) * (ny > 0 ? ny : 1); }
  std::string name() const;  // "400 cells" or "120x60"
  bool operator==(const GridSize&) const = default;
};

// The scene on one grid: what a solve starts from.
struct SceneGrid {
  GridSize size;
  ModelSpec spec;
  double g_nominal = 1.0;          // fluidity scale of the drive (1/s)
  double initial_g = 0.0;          // initial.g, resolved (1e-3 g_nominal when "auto") (1/s)
  std::vector<double> y0;          // initial state of a transient, first guess of a steady solve
  std::vector<double> y_estimate;  // the scene's own estimate (= y0 unless initial.kind = uniform)
  std::string initial_desc;        // what y0 is, for the solve path ("estimate", "uniform g = ...")
  bool y0_is_estimate = true;      // y0 is the scene's estimate (not a uniform or given state)
  // Where the case fixes the stress ratio (a 1D scene with no moving velocity wall): the leading
  // eigenvalue of the fluidity equation linearised about g = 0 on this grid (1/t0 units; 0 within
  // its round-off bound), > 0 iff the dynamic form has a flowing steady state (docs/model.md section 6).
  // NaN where the scene cannot tell before a solve.
  double onset_lambda = NAN;
  bool estimate_is_mode = false;   // y_estimate is the leading mode of g = 0 at its one-mode amplitude
};

// The linear stability of the no-flow state g = 0 on one grid (docs/model.md section 6): where
// the case fixes the stress ratio, the leading eigenvalue of the fluidity equation linearised
// about g = 0, t0 dg/dt = A^2 d^2 lap(g) + (mu - mu_s) g, and its mode.
struct OnsetAnalysis {
  bool defined = false;              // the case fixes the stress ratio (else why_not says why not)
  std::string why_not;
  double lambda = NAN;               // leading eigenvalue (units of 1/t0): g = 0 is unstable iff > lambda_error
  double lambda_error = 0.0;         // its round-off bound
  std::string coordinate;            // "y" or "r"
  std::vector<double> x;             // cell centres (m)
  std::vector<double> mu;            // the stress ratio that the drive fixes, per cell
  std::vector<double> mode, log_mode;  // the eigenfunction (max 1) and its log (finite where it underflows)
};

// A named scalar of a state, with its unit (a time-series entry of a transient).
struct NamedScalar {
  std::string name, unit;
  double value = 0.0;
};

// A solved coarser level of grid sequencing: its model and steady state.
struct SolvedLevel {
  std::unique_ptr<AntiPlaneModel> model;
  std::vector<double> y;
};

// What a finished solve hands to the scene's report besides the state.
struct ReportContext {
  const Fields* fields = nullptr;                      // the fields of the state (computed once by the caller)
  const std::vector<SolvedLevel>* levels = nullptr;    // the coarser sequencing levels, coarsest first (nullptr: none)
  // The next coarser level (the last of `levels`), nullptr if none.
  const SolvedLevel* coarse() const { return levels && !levels->empty() ? &levels->back() : nullptr; }
};

class Scene {
 public:
  virtual ~Scene() = default;
  // The scene of a case (throws InputError when the case and the scene disagree).
  static std::unique_ptr<Scene> create(const CaseConfig& c);

  const CaseConfig& config() const { return c_; }
  SceneKind kind() const { return c_.scene; }

  // The grid of the case and the next coarser level of grid sequencing (nullopt: the coarsest).
  virtual GridSize grid() const = 0;
  virtual std::optional<GridSize> coarser(const GridSize& g) const = 0;
  // The scene on a grid with the given form (the case's form, or dynamic for the reduced
  // form's start): specification, scales and initial state.
  SceneGrid discretize(const GridSize& g, Form form) const {
    SceneGrid s = specify(g, form);
    add_first_guess(s);
    return s;
  }
  SceneGrid discretize() const { return discretize(grid(), c_.form); }
  // The specification and scales alone (size, spec, g_nominal; no first guess, y0 empty): what
  // `ngf describe` and the resolved case need, at O(cells) cost with no solve of any kind.
  virtual SceneGrid specify(const GridSize& g, Form form) const = 0;
  // The loads of the case on the grid of `s` (its axes kept): wall velocities and tractions, the
  // pressure P and the body force. A schedule's scene at a moment gives the model its loads so.
  virtual void set_loads(ModelSpec& s) const = 0;

  // Values only the scene can resolve ("initial.g"), for the resolved case.
  ResolvedValues resolved() const;

  // Names and unit of the velocity unknown: ("v_x", "m/s") or ("omega", "rad/s").
  virtual std::string w_name() const = 0;
  virtual std::string w_unit() const = 0;
  // The normalising velocity of a state (the driving wall's speed, or the fastest speed).
  virtual double w_wall(const AntiPlaneModel& m, const std::vector<double>& y) const = 0;

  // The velocity of the driving wall in a state (w units; 0 where nothing drives a wall, as a
  // chute's base): integrated in time, the wall travel of a transient (rotation or displacement).
  virtual double drive_velocity(const AntiPlaneModel& m, const double* y) const = 0;
  // Scalars recorded at every output time of a transient (besides the steady measure).
  virtual std::vector<NamedScalar> series_scalars(const AntiPlaneModel& m, const double* y) const = 0;
  // The scene's entries of the summary and of the result file for a final state: diagnostics
  // (wall stress, torques, band fit, ...), probes, grid description and attributes. The
  // common fields (w, w_norm, g, mu, P, gdot, I, xi, g_loc) are written by the Simulation.
  virtual void report(const AntiPlaneModel& m, const std::vector<double>& y, const ReportContext& ctx,
                      nlohmann::json& summary, ResultData& data) const = 0;
  // Why the scene has no flowing steady state, when the case alone tells (else `fallback`).
  virtual std::string no_flow_advice(const std::string& fallback) const { return fallback; }
  // Lines for `ngf describe` (grid, pressure range, scales; a chute's H_stop).
  virtual std::string describe() const = 0;
  // The linear stability of g = 0 on grid g (not defined unless the case fixes the stress ratio:
  // a velocity-driven scene flows at any drive).
  virtual OnsetAnalysis onset_analysis(const GridSize& g) const;
  // The case key that is the scene's load for `ngf onset` (chute geometry.H, a stress- or
  // torque-driven wall's drive.wall_stress / drive.inner_torque); "" where onset is not defined.
  virtual std::string onset_parameter() const { return ""; }
  // The critical value of `parameter` in closed form, where the scene has one (a chute's H_stop
  // and critical tilt, the wall stress mu_s P of uniform planar shear); nullopt otherwise.
  virtual std::optional<double> onset_closed_form(const std::string& /*parameter*/) const { return std::nullopt; }

 protected:
  explicit Scene(CaseConfig c) : c_(std::move(c)) {}
  // The first guess on a specified grid: y_estimate, y0 and initial_desc (and, where the scene
  // can tell, onset_lambda), usually through set_initial.
  virtual void add_first_guess(SceneGrid& s) const = 0;
  // initial.kind resolved by the mode: the estimate for steady solves, a uniform g otherwise.
  bool uniform_start() const;
  // initial.g of the case, else 1e-3 of the grid's nominal fluidity.
  double initial_g(const SceneGrid& s) const { return c_.initial.g ? *c_.initial.g : 1e-3 * s.g_nominal; }
  // y0 and the description from the estimate and a uniform state builder.
  template <class UniformFn>
  void set_initial(SceneGrid& s, UniformFn uniform) const {
    s.initial_g = initial_g(s);
    if (uniform_start()) {
      s.y0 = uniform(s.initial_g);
      s.initial_desc = uniform_desc(s.initial_g);
      s.y0_is_estimate = false;
    } else {
      s.y0 = s.y_estimate;
      s.initial_desc = "estimate";
    }
  }
  static std::string uniform_desc(double g);

  CaseConfig c_;
};

}  // namespace ngf
