// The checks of a case at load: every value finite and in range, orderings and cross-key rules,
// each message naming the key, its value and the fix; and the "auto" keys the case alone decides.
// Inputs are checked before the values derived from them, so a message names the cause.
#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <fmt/format.h>
#include <limits>
#include <map>
#include <numbers>

#include "ngf/errors.hpp"
#include "ngf/mesh/grid.hpp"
#include "schema.hpp"

namespace ngf::config_detail {

namespace {

void require(bool ok, const std::string& msg) {
  if (!ok) throw InputError(msg);
}

// Gravity normal to the layer, which loads P (0 when the weight does not), as the scenes use it.
double normal_gravity(const CaseConfig& c) {
  switch (c.scene) {
    case SceneKind::chute: return c.G * std::cos(c.geometry.theta_deg * std::numbers::pi / 180.0);
    case SceneKind::split_bottom: return c.G;
    case SceneKind::planar_shear: return c.pressure.gravity ? c.G : 0.0;
    case SceneKind::annular: return 0.0;
  }
  return 0.0;
}

// The domain of a 1D scene along its axis (m).
std::pair<double, double> domain_1d(const CaseConfig& c) {
  switch (c.scene) {
    case SceneKind::planar_shear: return {0.0, c.geometry.L};
    case SceneKind::annular: return {c.geometry.R_i, c.geometry.R_o};
    default: return {0.0, c.geometry.H};
  }
}

void positive(const char* key, double v, const std::string& why) {
  require(std::isfinite(v) && v > 0.0, fmt::format("{} = {}: must be positive ({})", key, v, why));
}

// Lengths of a domain beyond this are no granular layer; near the largest double, cell centres
// (the mean of two faces) overflow and the message would blame the pressure.
constexpr double max_length = 1e6;

void length(const char* key, double v) {
  positive(key, v, "m");
  require(v <= max_length, fmt::format("{} = {} m: at most {} m", key, v, max_length));
}

// Keys whose nan means "not set" (the drive value of the other drive kind); check_drive rules.
bool nan_means_unset(const std::string& key) {
  return key == "drive.wall_stress" || key == "drive.inner_torque" || key == "drive.wall_speed" ||
         key == "drive.inner_speed" || key == "check.max_dw_forms" || key == "check.max_dg_forms" ||
         key == "initial.time";
}

// Every number the scene uses is a number and finite, whatever the key and the mode, before any
// rule compares it: nan gets "must be a number", inf "must be finite".
void check_numbers(const CaseConfig& c) {
  for (const Entry& e : schema()) {
    if (!applies(e, c.scene)) continue;
    const Value v = e.bind.get(c);
    if (const double* d = std::get_if<double>(&v)) {
      if (std::isnan(*d) && nan_means_unset(e.key)) continue;
      require(!std::isnan(*d), fmt::format("{} = nan: must be a number", e.key));
      require(std::isfinite(*d), fmt::format("{} = {}: must be finite", e.key, *d));
    } else if (const auto* l = std::get_if<std::vector<double>>(&v)) {
      for (std::size_t k = 0; k < l->size(); ++k)
        require(std::isfinite((*l)[k]), fmt::format("{}[{}] = {}: must be a finite number", e.key, k, (*l)[k]));
    }
  }
}

// The particle must be smaller than the domain: a continuum of grains needs d well below its size.
void check_particle_fits(const CaseConfig& c, double extent, const std::string& extent_text) {
  const double d = c.material.d;
  require(d < extent, fmt::format("material.d = {} m{}: the particle is not smaller than the domain ({})", d,
                                  c.auto_keys.count("material.d") ? " (preset " + c.material_preset + ")" : "",
                                  extent_text));
}

void check_material(const CaseConfig& c) {
  const Material& m = c.material;
  positive("material.mu_s", m.mu_s, "the static yield stress ratio");
  positive("material.b", m.b, "the local rheology coefficient");
  positive("material.alpha", m.alpha, "the rate exponent");
  positive("material.d", m.d, "the particle diameter in m");
  positive("material.rho", m.rho, "the particle density in kg/m^3");
  positive("material.phi", m.phi, "the solid fraction");
  positive("material.t0", m.t0, "the fluidity time scale in s");
  require(m.phi <= 1.0, fmt::format("material.phi = {}: a solid fraction cannot exceed 1", m.phi));
  require(m.d >= 1e-9, fmt::format("material.d = {} m: below any grain (at least 1e-9 m)", m.d));
  require(std::isfinite(m.A) && m.A > 0.0,
          fmt::format("material.A = {}: must be positive; A = 0 is the local limit, which this solver "
                      "does not integrate (use output.local_solution = true for the local profile)", m.A));
  // below that A^2 d^2 underflows against the local terms (the non-local term is round-off)
  require(m.A >= 1e-6, fmt::format("material.A = {}: at least 1e-6 (below, the non-local term is round-off; the local "
                                   "limit is output.local_solution = true)", m.A));
  require(std::isfinite(m.drho) && m.drho >= 0.0, fmt::format("material.drho = {}: must be >= 0", m.drho));
}

void check_geometry_1d(const CaseConfig& c) {
  const auto& g = c.geometry;
  if (c.scene == SceneKind::planar_shear) {
    length("geometry.L", g.L);
    require(std::isfinite(c.G) && c.G >= 0.0, fmt::format("gravity.G = {}: must be >= 0 (m/s^2)", c.G));
    check_particle_fits(c, g.L, fmt::format("geometry.L = {} m", g.L));
  } else if (c.scene == SceneKind::annular) {
    length("geometry.R_i", g.R_i);
    length("geometry.R_o", g.R_o);
    require(g.R_o > g.R_i, fmt::format("geometry.R_o = {}: must exceed R_i = {} (m)", g.R_o, g.R_i));
    check_particle_fits(c, g.R_o - g.R_i, fmt::format("the gap geometry.R_o - geometry.R_i = {} m", g.R_o - g.R_i));
  } else {  // chute
    length("geometry.H", g.H);
    check_particle_fits(c, g.H, fmt::format("geometry.H = {} m", g.H));
    require(std::isfinite(g.theta_deg) && g.theta_deg > 0.0 && g.theta_deg < 90.0,
            fmt::format("geometry.theta_deg = {}: must lie in (0, 90)", g.theta_deg));
    require(std::isfinite(c.G) && c.G > 0.0, fmt::format("gravity.G = {}: a chute needs gravity > 0", c.G));
    require(c.material.drho > 0.0,
            fmt::format("material.drho = {}: a chute flows under its weight, which needs drho > 0", c.material.drho));
  }
}

void check_geometry_2d(const CaseConfig& c) {
  const auto& g = c.geometry;
  length("geometry.R_shaft", g.R_shaft);
  length("geometry.R_S", g.R_S);
  length("geometry.R_out", g.R_out);
  require(g.R_S > g.R_shaft, fmt::format("geometry.R_S = {}: must exceed R_shaft = {} (m)", g.R_S, g.R_shaft));
  require(g.R_out > g.R_S, fmt::format("geometry.R_out = {}: must exceed R_S = {} (m)", g.R_out, g.R_S));
  length("geometry.H", g.H);
  check_particle_fits(c, std::min(g.H, g.R_out - g.R_shaft),
                      fmt::format("geometry.H = {} m, geometry.R_out - geometry.R_shaft = {} m", g.H, g.R_out - g.R_shaft));
  const double room = std::min(g.R_S - g.R_shaft, g.R_out - g.R_S);
  require(std::isfinite(g.split_width) && g.split_width >= 0.0 && g.split_width < room,
          fmt::format("geometry.split_width = {}{}: must lie in [0, distance from R_S to the nearest wall) = [0, {})",
                      g.split_width, c.auto_keys.count("geometry.split_width") ? " (auto: material.d)" : "", room));
  require(std::isfinite(c.G) && c.G >= 0.0, fmt::format("gravity.G = {}: must be >= 0 (m/s^2)", c.G));
}

// One wall driven by a speed or a stress/torque: the unused value must stay unset (nan).
void check_drive_pair(const CaseConfig& c, const char* speed_key, double speed, const char* load_key, double load,
                      DriveKind load_kind, const std::string& load_what) {
  const std::string kind = to_string(c.drive.kind);
  if (c.drive.kind == DriveKind::speed) {
    const char* unit = c.scene == SceneKind::annular ? "rad/s" : "m/s";
    require(std::isfinite(speed) && speed != 0.0, fmt::format("{} = {}: must be non-zero ({})", speed_key, speed, unit));
    require(std::abs(speed) <= 1e6, fmt::format("{} = {} {}: at most 1e6 in magnitude (far beyond dense granular flow; "
                                                "the inertial number would overflow)", speed_key, speed, unit));
    require(std::isnan(load), fmt::format("{} = {} is set but drive.kind = \"speed\" (remove it or set it to nan)", load_key, load));
  } else if (c.drive.kind == load_kind) {
    require(std::isfinite(load) && load != 0.0,
            fmt::format("{} = {}: set a non-zero {} for drive.kind = \"{}\"", load_key, load, load_what, kind));
    require(!c.user_set.count(speed_key) || std::isnan(speed),
            fmt::format("{} = {} is set but drive.kind = \"{}\" (remove it or set it to nan)", speed_key, speed, kind));
  }
}

void check_drive(const CaseConfig& c) {
  const auto& d = c.drive;
  if (c.scene == SceneKind::planar_shear)
    check_drive_pair(c, "drive.wall_speed", d.wall_speed, "drive.wall_stress", d.wall_stress, DriveKind::stress,
                     "wall stress in Pa");
  else if (c.scene == SceneKind::annular)
    check_drive_pair(c, "drive.inner_speed", d.inner_speed, "drive.inner_torque", d.inner_torque, DriveKind::torque,
                     "torque per unit height in N m/m");
  else if (c.scene == SceneKind::split_bottom) {
    require(std::isfinite(d.omega0) && d.omega0 != 0.0, fmt::format("drive.omega0 = {}: must be non-zero (rad/s)", d.omega0));
    require(std::abs(d.omega0) <= 1e6, fmt::format("drive.omega0 = {} rad/s: at most 1e6 in magnitude (far beyond dense "
                                                   "granular flow; the inertial number would overflow)", d.omega0));
  }
}

void check_pressure(const CaseConfig& c) {
  const auto& p = c.pressure;
  require(std::isfinite(p.P_top) && p.P_top >= 0.0, fmt::format("pressure.P_top = {}: must be >= 0 Pa", p.P_top));
  require(std::isfinite(p.P_min) && p.P_min >= 0.0, fmt::format("pressure.P_min = {}: must be >= 0 Pa", p.P_min));
  // without a top load, only the weight of the layer (drho > 0 under gravity) gives P > 0
  const bool weight = normal_gravity(c) > 0.0 && c.material.drho > 0.0;
  if (c.scene == SceneKind::split_bottom)
    require(p.P_top > 0.0 || weight,
            fmt::format("pressure.P_top = {} with gravity.G = {}, material.drho = {}: pressure is zero everywhere: "
                        "set pressure.P_top > 0 or gravity", p.P_top, c.G, c.material.drho));
  else
    require(p.P_top > 0.0 || weight,
            fmt::format("pressure.P_top = {}: pressure is zero everywhere: set pressure.P_top > 0 (or pressure.gravity = "
                        "true with drho > 0)", p.P_top));
}

void check_fluidity_end(FluidityBCKind kind, const char* kind_key, double g, const char* value_key) {
  if (kind == FluidityBCKind::value)
    require(std::isfinite(g) && g >= 0.0, fmt::format("{} = {}: must be >= 0 (1/s)", value_key, g));
  else
    require(g == 0.0, fmt::format("{} = {} is set but {} is not \"value\"", value_key, g, kind_key));
}

// An axis exactly as the scene builds it: the stretching limits of Axis are checked at load.
void check_axis(const AxisSpec& spec, const std::string& keys) {
  try {
    const Axis axis(spec);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", keys, e.what()));
  }
}

void check_grid(const CaseConfig& c) {
  const auto& g = c.grid;
  if (!is_2d(c.scene)) {
    require(g.n >= 3, fmt::format("grid.n = {}: at least 3 cells are needed", g.n));
    require(g.n <= c.limits.max_cells,
            fmt::format("grid.n = {}: more cells than limits.max_cells = {} (raise it on purpose for a larger grid)", g.n,
                        c.limits.max_cells));
    require(g.beta >= 0.0 && g.beta <= 20.0, fmt::format("grid.beta = {}: must lie in [0, 20]", g.beta));
    const auto [lo, hi] = domain_1d(c);
    check_axis({lo, hi, g.n, g.cluster, g.beta},
               fmt::format("grid.n = {}, grid.cluster = \"{}\", grid.beta = {}", g.n, to_string(g.cluster), g.beta));
    return;
  }
  require(g.nr >= 3 && g.nz >= 3,
          fmt::format("grid.nr = {}, grid.nz = {}: at least 3 cells per direction are needed", g.nr, g.nz));
  // about 5 kB per cell at the factorisation (400 x 200 cells: 416 MB); two ints multiply in 64 bits
  const long long cells = static_cast<long long>(g.nr) * g.nz;
  require(cells <= c.limits.max_cells,
          fmt::format("grid.nr x grid.nz = {} x {} = {} cells: more than limits.max_cells = {} (about 5 kB of memory per "
                      "cell; raise it on purpose for a larger grid)", g.nr, g.nz, cells, c.limits.max_cells));
  require(g.r_beta >= 0.0 && g.r_beta <= 20.0, fmt::format("grid.r_beta = {}: must lie in [0, 20]", g.r_beta));
  require(g.z_beta >= 0.0 && g.z_beta <= 20.0, fmt::format("grid.z_beta = {}: must lie in [0, 20]", g.z_beta));
  require(g.r_wall_beta >= 0.0 && g.r_wall_beta <= 10.0, fmt::format("grid.r_wall_beta = {}: must lie in [0, 10]", g.r_wall_beta));
  const double rb = g.r_beta, wb = g.r_wall_beta;
  const auto& geo = c.geometry;
  check_axis({geo.R_shaft, geo.R_out, g.nr, rb > 0 ? Cluster::interior : (wb > 0 ? Cluster::both : Cluster::none),
              rb > 0 ? rb : wb, geo.R_S, wb},
             fmt::format("grid.nr = {}, grid.r_beta = {}, grid.r_wall_beta = {}", g.nr, rb, wb));
  check_axis({0.0, geo.H, g.nz, g.z_beta > 0 ? Cluster::low : Cluster::none, g.z_beta, 0.0},
             fmt::format("grid.nz = {}, grid.z_beta = {}", g.nz, g.z_beta));
}

// Below 1e-12 t0 nothing changes on the model's time scale, and near 1e-150 s IDA's step
// arithmetic underflows (a stop time "behind" t = 0).
void check_t_end(const CaseConfig& c) {
  if (!c.schedule.empty()) return;  // the stages' durations are checked in check_schedule
  const double t_end = c.solver.t_end, t0 = c.material.t0;
  const std::string what =
      c.auto_keys.count("solver.t_end") ? fmt::format("solver.t_end = {} s (auto: 1e4 material.t0)", t_end)
                                        : fmt::format("solver.t_end = {} s", t_end);
  require(t_end > 0.0, fmt::format("{}: must be positive", what));
  require(t_end >= 1e-12 * t0, fmt::format("{}: shorter than 1e-12 material.t0 = {} s, where nothing happens", what, 1e-12 * t0));
  require(t_end >= 1e-60, fmt::format("{}: at least 1e-60 s (IDA's step arithmetic underflows below)", what));
}

// The output times of a transient and the time series kept of them (in memory, then in the HDF5
// file): 8 bytes per value, w and g per cell with snapshots, a few scalars, per output time.
void check_outputs(const CaseConfig& c) {
  const auto& s = c.solver;
  const auto& lim = c.limits;
  require(s.n_out >= 2 && s.n_out <= lim.max_outputs,
          fmt::format("solver.n_out = {}: must lie in [2, limits.max_outputs = {}] (raise the limit on purpose)", s.n_out,
                      lim.max_outputs));
  const bool listed = !s.output_times.empty();
  require(static_cast<long>(s.output_times.size()) <= lim.max_outputs,
          fmt::format("solver.output_times: {} times; at most limits.max_outputs = {}", s.output_times.size(), lim.max_outputs));
  if (c.mode == Mode::steady) return;  // no time series
  // and t = 0 or the final state; with a schedule, each stage's log-spaced times and its two ends
  const double stages = static_cast<double>(schedule_stages(c).size());
  const double times = listed ? s.output_times.size() + 1.0 + 2.0 * stages
                              : (stages > 0 ? stages * (s.n_out + 2.0) : s.n_out + 1.0);
  require(stages == 0 || times <= static_cast<double>(lim.max_outputs),
          fmt::format("the schedule's {} stages with solver.n_out = {} give {:.0f} output times; at most limits.max_outputs "
                      "= {}: lower solver.n_out or list solver.output_times", stages, s.n_out, times, lim.max_outputs));
  const double cells = is_2d(c.scene) ? static_cast<double>(c.grid.nr) * c.grid.nz : c.grid.n;
  const double per_time = (c.output.snapshots ? 2.0 * cells : 0.0) + 10.0;  // fields, scalars and the time
  const double mb = times * per_time * 8.0 / 1e6;
  require(mb <= lim.max_output_mb,
          fmt::format("{} on {:.0f} cells: the time series would take about {:.0f} MB (memory and HDF5 file); at most "
                      "limits.max_output_mb = {}: use fewer output times{}, or raise the limit on purpose",
                      listed ? fmt::format("solver.output_times ({} times)", s.output_times.size())
                             : fmt::format("solver.n_out = {}", s.n_out),
                      cells, mb, lim.max_output_mb, c.output.snapshots ? ", output.snapshots = false" : ""));
}

// The bounds themselves: positive, and below what 32-bit cell indices and the sparse pattern allow.
void check_limits(const CaseConfig& c) {
  const auto& l = c.limits;
  require(l.max_cells >= 3 && l.max_cells <= 100000000,
          fmt::format("limits.max_cells = {}: must lie in [3, 100000000] (cells are indexed in 32 bits)", l.max_cells));
  require(l.max_outputs >= 2 && l.max_outputs <= 1000000000,
          fmt::format("limits.max_outputs = {}: must lie in [2, 1e9]", l.max_outputs));
  require(l.max_output_mb > 0.0 && l.max_output_mb <= 1e7,
          fmt::format("limits.max_output_mb = {}: must lie in (0, 1e7]", l.max_output_mb));
  require(l.max_series >= 1 && l.max_series <= 10000000,
          fmt::format("limits.max_series = {}: must lie in [1, 1e7]", l.max_series));
}

void check_output_dir(const CaseConfig& c) {
  const std::string& d = c.output.dir;
  require(d.size() <= 4096, fmt::format("output.dir: {} characters; at most 4096 (a path)", d.size()));
  require(std::none_of(d.begin(), d.end(), [](char ch) { return static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f; }),
          "output.dir: contains a control character (a line break?)");
}

void check_solver(const CaseConfig& c) {
  const auto& s = c.solver;
  require(c.form != Form::reduced || c.mode == Mode::steady,
          fmt::format("case.form = \"reduced\" is a steady form: use case.mode = \"steady\" (not \"{}\")", to_string(c.mode)));
  require(s.mu_eps > 0.0 && s.mu_eps < 1e-3, fmt::format("solver.mu_eps = {}: must lie in (0, 1e-3)", s.mu_eps));
  require(s.ftol > 0.0 && s.ftol < 1.0, fmt::format("solver.ftol = {}: must lie in (0, 1)", s.ftol));
  // a scaled residual below about 1e-15 is round-off: such a tolerance can never be met
  require(s.ftol >= 1e-15, fmt::format("solver.ftol = {}: below the round-off of the scaled residual (at least 1e-15)", s.ftol));
  require(s.max_iters >= 1 && s.max_iters <= 100000, fmt::format("solver.max_iters = {}: must lie in [1, 100000]", s.max_iters));
  require(s.arrest_ratio > 0.0 && s.arrest_ratio < 1.0, fmt::format("solver.arrest_ratio = {}: must lie in (0, 1)", s.arrest_ratio));
  require(s.rtol > 0.0 && s.rtol < 1.0, fmt::format("solver.rtol = {}: must lie in (0, 1)", s.rtol));
  require(s.rtol >= 1e-14, fmt::format("solver.rtol = {}: IDA cannot integrate to less than round-off (at least 1e-14)", s.rtol));
  require(s.atol > 0.0, fmt::format("solver.atol = {}: must be positive", s.atol));
  check_t_end(c);
  require(s.max_steps >= 1, fmt::format("solver.max_steps = {}: must be at least 1", s.max_steps));
  check_outputs(c);
  for (std::size_t k = 0; k < s.output_times.size(); ++k) {
    const double t = s.output_times[k];
    require(t >= 0.0 && t <= s.t_end && (k == 0 || t > s.output_times[k - 1]),
            fmt::format("solver.output_times[{}] = {}: solver.output_times must increase and lie in [0, solver.t_end] "
                        "= [0, {}] s", k, t, s.t_end));
  }
  require(std::isfinite(s.ss_tol) && s.ss_tol > 0.0, fmt::format("solver.ss_tol = {}: must be positive", s.ss_tol));
  require(std::isfinite(s.handover) && s.handover >= 0.0,
          fmt::format("solver.handover = {}: must be 0 (off) or positive", s.handover));
}

void check_probes(const CaseConfig& c) {
  const std::vector<double>& p = c.output.probes;
  // each probe is a summary entry (and ngf check compares summaries entry by entry)
  const std::size_t points = is_2d(c.scene) ? p.size() / 2 : p.size();
  require(points <= 1000, fmt::format("output.probes: {} points; at most 1000 (the fields hold every cell)", points));
  if (!is_2d(c.scene)) {
    const auto [lo, hi] = domain_1d(c);
    for (double x : p)
      require(x >= lo && x <= hi, fmt::format("output.probes: {} m lies outside the domain [{}, {}] m", x, lo, hi));
    return;
  }
  const auto& g = c.geometry;
  require(p.size() % 2 == 0,
          fmt::format("output.probes: split_bottom takes pairs (r/R_S, z/H); {} values given", p.size()));
  for (std::size_t k = 0; k < p.size(); k += 2) {
    const double r = p[k] * g.R_S, z = p[k + 1] * g.H;
    require(r >= g.R_shaft && r <= g.R_out && z >= 0.0 && z <= g.H,
            fmt::format("output.probes: ({}, {}) lies outside the cell (r = {} m must lie in [R_shaft, R_out] = [{}, {}] m, "
                        "z = {} m in [0, H] = [0, {}] m)", p[k], p[k + 1], r, g.R_shaft, g.R_out, z, g.H));
  }
}

void check_check(const CaseConfig& c) {
  const auto& k = c.check;
  // nan: no bound (the form differences are reported, not asserted)
  require(std::isnan(k.max_dw_forms) || (std::isfinite(k.max_dw_forms) && k.max_dw_forms >= 0.0),
          fmt::format("check.max_dw_forms = {}: must be >= 0 (or nan: no bound)", k.max_dw_forms));
  require(std::isnan(k.max_dg_forms) || (std::isfinite(k.max_dg_forms) && k.max_dg_forms >= 0.0),
          fmt::format("check.max_dg_forms = {}: must be >= 0 (or nan: no bound)", k.max_dg_forms));
  require(std::isfinite(k.perturbation) && k.perturbation > 0.0,
          fmt::format("check.perturbation = {}: must be positive", k.perturbation));
}

// A series sweeps one numeric key the scene uses; every member must itself be a valid case.
// The schedule: a transient mode, keys the scene's drive takes, values it can hold (a speed or
// stress may be 0 in a stage: the drive off), durations, and a fluidity decay over a stage with the
// drive off that stays within double range (ln g falls by mu_s t / t0 with no shear).
void check_schedule(const CaseConfig& c) {
  const auto stages = schedule_stages(c);
  if (c.schedule.empty()) return;
  require(c.mode != Mode::steady, "schedule: a protocol runs in time: set case.mode = \"transient\" or "
                                  "\"transient-to-steady\" (the last stage then runs until steady, its duration the cap)");
  require(stages.size() <= 100000, fmt::format("schedule: {} stages; at most 100000", stages.size()));
  const auto& w = c.schedule.stepwise;
  if (w.count > 0) {
    const std::string key = schedule_speed_key(c);
    require(!key.empty(), fmt::format("schedule.stepwise: scene '{}' with drive.kind = \"{}\" has no speed drive to step "
                                      "(list [[schedule.stage]] tables instead)", to_string(c.scene), to_string(c.drive.kind)));
    require(std::isfinite(w.speed) && w.speed != 0.0 && std::abs(w.speed) <= 1e6,
            fmt::format("schedule.stepwise.speed = {}: must be non-zero, at most 1e6 in magnitude ({})", w.speed, key));
    require(std::isfinite(w.travel) && w.travel > 0.0,
            fmt::format("schedule.stepwise.travel = {}: must be positive (the rotation in rad or displacement in m of a step)", w.travel));
    require(std::isfinite(w.pause) && w.pause >= 0.0, fmt::format("schedule.stepwise.pause = {}: must be >= 0 s", w.pause));
    require(w.count <= 10000, fmt::format("schedule.stepwise.count = {}: at most 10000", w.count));
  }
  const auto keys = schedule_keys(c);
  std::map<std::string, double> value;
  for (const auto& k : keys) value[k] = schedule_value(c, k);
  const bool weight = normal_gravity(c) > 0.0 && c.material.drho > 0.0;
  double off_decades = 0.0;  // decay of g over the consecutive stages with the drive off so far
  for (std::size_t i = 0; i < stages.size(); ++i) {
    const auto& st = stages[i];
    const std::string where = fmt::format("schedule stage {} ('{}')", i + 1, st.name);
    require(std::isfinite(st.duration) && st.duration > 0.0,
            fmt::format("{}: duration = {}: must be a positive number of seconds", where, st.duration));
    require(st.duration >= 1e-12 * c.material.t0,
            fmt::format("{}: duration = {} s is shorter than 1e-12 material.t0, where nothing happens", where, st.duration));
    const std::string drive = keys.front();
    const double drive_from = value[drive];
    double drive_to = drive_from;
    for (const auto& set : st.settings) {
      const std::string what = fmt::format("{}: {} = {}", where, set.key, set.value);
      require(std::find(keys.begin(), keys.end(), set.key) != keys.end(),
              fmt::format("{}: {} is not a key a schedule of scene '{}' (drive.kind = \"{}\") sets; it sets {}", where,
                          set.key, to_string(c.scene), to_string(c.drive.kind), fmt::join(keys, ", ")));
      require(std::isfinite(set.value), what + ": must be finite");
      if (set.key == "pressure.P_top") {
        require(set.value >= 0.0, what + ": must be >= 0 Pa");
        require(set.value > 0.0 || weight, what + ": the pressure would vanish everywhere (no weight in this case)");
      } else if (set.key == "geometry.theta_deg") {
        require(set.value > 0.0 && set.value < 90.0, what + ": must lie in (0, 90)");
      } else if (set.key == "drive.wall_stress" || set.key == "drive.inner_torque") {
        require(std::abs(set.value) <= 1e12, what + ": at most 1e12 in magnitude");
      } else {
        require(std::abs(set.value) <= 1e6, what + ": at most 1e6 in magnitude (the inertial number would overflow)");
      }
      if (set.key == drive) drive_to = set.value;
      value[set.key] = set.value;
    }
    // the drive at the stage start: the previous value, or the value it steps to
    double from = drive_from;
    for (const auto& set : st.settings)
      if (set.key == drive && !set.ramp) from = set.value;
    // The drive off (0 throughout the stage, not a ramp through 0): g decays as exp(-mu_s t / t0),
    // over consecutive such stages together. A drive restarting on it meets mu = gdot / g: beyond
    // about 115 decades of decay the stress ratio and the local fluidity overflow a double, so at
    // most 100 decades.
    if (drive != "geometry.theta_deg" && from == 0.0 && drive_to == 0.0) {
      off_decades += c.material.mu_s * st.duration / c.material.t0 / std::log(10.0);
      require(off_decades <= 100.0,
              fmt::format("{}: with {} = 0 (since this stage or before) the fluidity decays by exp(-mu_s t / t0), {:.0f} "
                          "decades by the end of this stage; a drive restarting on it would overflow a double (at most 100 "
                          "decades): shorten the pause", where, drive, off_decades));
    } else {
      off_decades = 0.0;
    }
  }
  const double total = schedule_duration(c);
  if (!c.auto_keys.count("solver.t_end"))
    require(std::abs(c.solver.t_end - total) <= 1e-12 * total,
            fmt::format("solver.t_end = {} s: with a schedule the run ends with its last stage, at {} s: leave solver.t_end "
                        "auto", c.solver.t_end, total));
}

void check_initial(const CaseConfig& c) {
  const auto& in = c.initial;
  if (in.kind != InitialKind::file) {
    require(in.file.empty(), fmt::format("initial.file = \"{}\" is set but initial.kind = \"{}\" (set initial.kind = \"file\")",
                                         in.file, name_of(initial_names(), in.kind)));
    require(in.snapshot == -1 && std::isnan(in.time) && !in.resume,
            "initial.snapshot, initial.time and initial.resume are for initial.kind = \"file\"");
    return;
  }
  require(!in.file.empty(), "initial.kind = \"file\": set initial.file to an HDF5 result or checkpoint");
  require(in.file.size() <= 4096, "initial.file: longer than 4096 characters");
  require(in.snapshot >= -1, fmt::format("initial.snapshot = {}: -1 (the final fields) or a snapshot index >= 0", in.snapshot));
  require(std::isnan(in.time) || (std::isfinite(in.time) && in.time >= 0.0),
          fmt::format("initial.time = {}: must be >= 0 s (or nan: by initial.snapshot)", in.time));
  require(std::isnan(in.time) || in.snapshot == -1, "initial.time and initial.snapshot both set: give one of them");
  require(!in.resume || c.mode != Mode::steady,
          "initial.resume = true continues a transient at the time of the file's state: case.mode is \"steady\"");
}

void check_series(const CaseConfig& c) {
  if (!c.is_series()) return;
  const std::string& key = c.series.key;
  const Entry* k = find_entry(key);
  require(k != nullptr, fmt::format("series.key = \"{}\": unknown key", key));
  require(key.rfind("series.", 0) != 0 && key.rfind("case.", 0) != 0 && key.rfind("limits.", 0) != 0,
          fmt::format("series.key = \"{}\": a series cannot sweep case.*, series.* or limits.* keys", key));
  require(applies(*k, c.scene), fmt::format("series.key = \"{}\": the key is not used by scene '{}'", key, to_string(c.scene)));
  require(is_numeric(k->type), fmt::format("series.key = \"{}\": the key is not a number (series.values are numbers)", key));
  require(!c.series.values.empty(), "series.key is set but series.values is empty");
  const std::size_t n = c.series.values.size();
  require(n <= static_cast<std::size_t>(c.limits.max_series),
          fmt::format("series.values: {} members; at most limits.max_series = {} (raise it on purpose for a larger series)",
                      n, c.limits.max_series));
  for (double v : c.series.values)
    require(std::isfinite(v), fmt::format("series.values: {} is not a finite number", v));
  (void)series_members(c);  // each member validated as a case of its own
}

// ngf onset: a numeric key the scene uses, a bracket of two increasing finite values, a tolerance.
void check_onset(const CaseConfig& c) {
  const auto& o = c.onset;
  if (!o.parameter.empty()) {
    const Entry* k = find_entry(o.parameter);
    require(k != nullptr, fmt::format("onset.parameter = \"{}\": unknown key", o.parameter));
    require(o.parameter.rfind("series.", 0) != 0 && o.parameter.rfind("case.", 0) != 0 &&
                o.parameter.rfind("limits.", 0) != 0 && o.parameter.rfind("onset.", 0) != 0,
            fmt::format("onset.parameter = \"{}\": cannot be a case.*, series.*, limits.* or onset.* key", o.parameter));
    require(applies(*k, c.scene),
            fmt::format("onset.parameter = \"{}\": the key is not used by scene '{}'", o.parameter, to_string(c.scene)));
    require(is_numeric(k->type), fmt::format("onset.parameter = \"{}\": the key is not a number", o.parameter));
  }
  require(o.bracket.empty() || (o.bracket.size() == 2 && std::isfinite(o.bracket[0]) && std::isfinite(o.bracket[1]) &&
                                o.bracket[0] < o.bracket[1]),
          "onset.bracket: give two finite values [lo, hi] with lo < hi, or none");
  require(std::isfinite(o.rtol) && o.rtol >= 1e-14 && o.rtol <= 1e-2,
          fmt::format("onset.rtol = {}: must lie in [1e-14, 1e-2]", o.rtol));
}

}  // namespace

void resolve_auto(CaseConfig& c) {
  const auto is_auto = [&](const char* key) { return c.auto_keys.count(key) > 0; };
  Material preset;
  if (!Material::preset(c.material_preset, preset)) throw InputError("material.preset: unknown preset");
  struct Item {
    const char* key;
    double Material::*field;
  };
  static const Item items[] = {{"material.mu_s", &Material::mu_s}, {"material.A", &Material::A},
                               {"material.b", &Material::b},       {"material.alpha", &Material::alpha},
                               {"material.d", &Material::d},       {"material.rho", &Material::rho},
                               {"material.drho", &Material::drho}, {"material.phi", &Material::phi}};
  for (const Item& it : items)
    if (is_auto(it.key)) c.material.*it.field = preset.*it.field;
  const Material& m = c.material;
  // the weight of half a particle layer, in the order of operations the scenes have always used
  if (is_auto("pressure.P_min")) c.pressure.P_min = 0.5 * m.phi * m.drho * normal_gravity(c) * m.d;
  if (is_auto("solver.t_end")) c.solver.t_end = c.schedule.empty() ? 1e4 * m.t0 : schedule_duration(c);
  if (is_auto("geometry.split_width")) c.geometry.split_width = m.d;
  // A wall driven by a stress or torque has no speed: the default speed is unset (nan) then, so
  // that the resolved case, where every key is set, loads back; it returns with drive.kind = speed.
  const auto speed_default = [&](const char* key, double& speed) {
    if (c.user_set.count(key)) return;
    if (c.drive.kind != DriveKind::speed) speed = std::numeric_limits<double>::quiet_NaN();
    else if (std::isnan(speed)) speed = std::get<double>(find_entry(key)->def);
  };
  if (c.scene == SceneKind::planar_shear) speed_default("drive.wall_speed", c.drive.wall_speed);
  if (c.scene == SceneKind::annular) speed_default("drive.inner_speed", c.drive.inner_speed);
}

void validate(const CaseConfig& c) {
  check_numbers(c);
  check_limits(c);
  check_material(c);
  if (is_2d(c.scene)) check_geometry_2d(c);
  else check_geometry_1d(c);
  check_drive(c);
  check_pressure(c);
  if (!is_2d(c.scene)) {
    check_fluidity_end(c.fluidity.bc_lo, "fluidity.bc_lo", c.fluidity.g_lo, "fluidity.g_lo");
    check_fluidity_end(c.fluidity.bc_hi, "fluidity.bc_hi", c.fluidity.g_hi, "fluidity.g_hi");
  }
  check_grid(c);
  check_schedule(c);  // before the solver keys: a schedule sets the end time
  if (c.initial.g)
    require(std::isfinite(*c.initial.g) && *c.initial.g > 0.0, fmt::format("initial.g = {}: must be positive (1/s)", *c.initial.g));
  check_solver(c);
  check_probes(c);
  check_output_dir(c);
  check_check(c);
  check_series(c);
  check_onset(c);
  check_initial(c);
  require(std::isfinite(c.output.checkpoint_s) && c.output.checkpoint_s >= 0.0,
          fmt::format("output.checkpoint_s = {}: must be >= 0 s (0: no checkpoints)", c.output.checkpoint_s));
  require(c.output.checkpoint_steps >= 0,
          fmt::format("output.checkpoint_steps = {}: must be >= 0 (0: no checkpoints)", c.output.checkpoint_steps));
}

}  // namespace ngf::config_detail
