// The shared part of the 1D scenes (see column_scene.hpp).
#include "column_scene.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <numbers>

#include "ngf/discretization/interpolation.hpp"
#include "ngf/errors.hpp"
#include "ngf/model/linear_stability.hpp"

namespace ngf::detail {

namespace {

// First guess of the fluidity for a steady solve: the local solution where it flows, and in
// still zones (mu <= mu_s) the non-local creep that decays from the nearest flowing cell as
// exp(-int dx / xi(mu)), started at a tenth of the nominal fluidity. Without any flowing cell
// (a sub-yield drive) the guess is uniform, a thousandth of the nominal fluidity.
std::vector<double> creep_estimate(const Material& mat, const Axis& axis, const LocalSolution& loc, double g_nominal) {
  const int n = axis.n();
  const auto& x = axis.centres();
  std::vector<double> decay(n, INFINITY);  // int dx / xi from the nearest flowing cell
  for (int dir : {+1, -1}) {
    double acc = INFINITY;
    for (int k = 0; k < n; ++k) {
      const int i = dir > 0 ? k : n - 1 - k;
      if (loc.mu[i] > mat.mu_s) {
        acc = 0.0;
      } else if (std::isfinite(acc)) {
        const int j = i - dir;  // previous cell along the sweep
        acc += std::abs(x[i] - x[j]) / rheology::xi(mat, std::min(loc.mu[i], mat.mu_s * (1.0 - 1e-9)));
      }
      decay[i] = std::min(decay[i], acc);
    }
  }
  std::vector<double> g(n);
  const double floor = 1e-30 * g_nominal;
  for (int i = 0; i < n; ++i) {
    const double creep = std::isfinite(decay[i]) ? 0.1 * g_nominal * std::exp(-decay[i]) : 1e-3 * g_nominal;
    g[i] = std::max({loc.g[i], creep, floor});
  }
  return g;
}

// The state of fluidity exp(ln_g) with the velocities of momentum balance for it (mu = tau/P).
std::vector<double> consistent_state(const AntiPlaneModel& model, const std::vector<double>& ln_g) {
  std::vector<double> y(2L * model.cells());
  for (int i = 0; i < model.cells(); ++i) y[AntiPlaneModel::iu(i)] = ln_g[i];
  model.solve_momentum(y.data());
  return y;
}

// The steady residual max-norm of a state, each row over its scale (the measure of solver.ftol).
double steady_residual(const AntiPlaneModel& model, const std::vector<double>& y) {
  std::vector<double> F(y.size()), scale(y.size());
  if (model.residual(0.0, y.data(), nullptr, F.data()) != 0) return INFINITY;
  model.residual_scales(scale.data());
  double r = 0.0;
  for (std::size_t k = 0; k < y.size(); ++k) r = std::max(r, std::abs(F[k]) / scale[k]);
  return r;
}

}  // namespace

// What every 1D scene takes from the case and its geometry alike: the fluidity conditions of
// its two walls, and the name and unit of the velocity unknown.
ColumnScene::ColumnScene(CaseConfig c, ColumnLayout layout) : Scene(std::move(c)), layout_(std::move(layout)) {
  const bool axi = layout_.geometry == Geometry::axisymmetric;
  layout_.coordinate = axi ? "r" : "y";
  layout_.w_name = axi ? "omega" : "v_x";
  layout_.w_unit = axi ? "rad/s" : "m/s";
  layout_.g_lo = fluidity_bc(c_.fluidity.bc_lo, c_.fluidity.g_lo);
  layout_.g_hi = fluidity_bc(c_.fluidity.bc_hi, c_.fluidity.g_hi);
}

// Sequencing: a 4 times coarser grid while the grid has more than 100 cells. Not for a
// stress-fixed scene whose first guess is the leading mode (near the onset: the flowing branch's
// amplitude ~ lambda^(1/alpha) moves with the discrete onset, which moves as h^2, so a coarse
// solution is a worse start), nor below a coarse grid's own onset (no flowing state there).
std::optional<GridSize> ColumnScene::coarser(const GridSize& g) const {
  if (!c_.solver.sequencing || g.nx <= 100) return std::nullopt;
  const GridSize gc{g.nx / 4, 0};
  // (the leading mode on this grid starts Newton better than a coarse solution: 1 to 5 iterations)
  if (stress_fixed() && discretize(g, Form::dynamic).estimate_is_mode) return std::nullopt;
  if (stress_fixed() && !(onset_lambda(gc) > 0.0)) return std::nullopt;
  return gc;
}

double ColumnScene::P_drive_wall() const {
  const Material& m = c_.material;
  const double depth = layout_.drive_side == 1 ? 0.0 : layout_.hi - layout_.lo;
  return c_.pressure.P_top + m.phi * m.drho * layout_.G_n * depth;
}

// The walls, the pressure and the body force at the cell centres (depth measured from the high end).
void ColumnScene::set_loads(ModelSpec& s) const {
  const Material& m = c_.material;
  s.w_bc.x_lo = {layout_.w_lo};
  s.w_bc.x_hi = {layout_.w_hi};
  const Axis axis(s.x_axis);
  const int n = axis.n();
  s.P.resize(n);
  for (int i = 0; i < n; ++i) s.P[i] = c_.pressure.P_top + m.phi * m.drho * layout_.G_n * (layout_.hi - axis.centres()[i]);
  s.body_force.clear();
  if (layout_.body_force != 0.0) s.body_force.assign(n, layout_.body_force);
}

SceneGrid ColumnScene::specify(const GridSize& g, Form form) const {
  SceneGrid out;
  out.size = g;
  ModelSpec& s = out.spec;
  const Material& m = c_.material;
  s.geometry = layout_.geometry;
  s.x_axis = {layout_.lo, layout_.hi, g.nx, c_.grid.cluster, c_.grid.beta};
  s.material = m;
  s.form = form;
  s.mu_eps = c_.solver.mu_eps;
  s.g_bc.x_lo = {layout_.g_lo};
  s.g_bc.x_hi = {layout_.g_hi};
  set_loads(s);
  const int n = g.nx;
  s.P_min = c_.pressure.P_min;
  s.floor_everywhere = c_.pressure.floor == PressureFloor::full;

  // scales from the local solution
  const LocalSolution loc = local_solution(s);
  double gmax = 0.0, wmax = 0.0, Pmax = 0.0;
  for (int i = 0; i < n; ++i) {
    gmax = std::max(gmax, loc.g[i]);
    wmax = std::max(wmax, std::abs(loc.w[i]));
    Pmax = std::max(Pmax, s.P[i]);
  }
  if (!(gmax > 0.0)) gmax = rheology::g_loc(m, 1.5 * m.mu_s, std::max(Pmax, s.P_min));  // sub-yield drive
  out.g_nominal = gmax;
  const auto moving = [](const VelocityBC& b) { return b.kind == VelocityBC::velocity && b.value != 0.0; };
  double w_drive = moving(s.w_bc.x_lo[0]) ? std::abs(s.w_bc.x_lo[0].value)
                   : moving(s.w_bc.x_hi[0]) ? std::abs(s.w_bc.x_hi[0].value)
                                            : 0.0;
  if (w_drive == 0.0)
    w_drive = wmax > 0.0 ? wmax
                         : gmax * m.mu_s * (layout_.hi - layout_.lo) *
                               (layout_.geometry == Geometry::axisymmetric ? 1.0 / layout_.lo : 1.0);
  s.w_scale = w_drive;
  return out;
}

void ColumnScene::add_first_guess(SceneGrid& out) const {
  // velocities consistent with the fluidity, so that mu = tau/P from the start
  const AntiPlaneModel model(out.spec);
  const LocalSolution loc = local_solution(out.spec);
  std::vector<double> g_est = creep_estimate(c_.material, model.x_axis(), loc, out.g_nominal);
  for (double& v : g_est) v = std::log(v);
  out.y_estimate = consistent_state(model, g_est);
  if (stress_fixed()) onset_start(out, model, loc, out.spec.form);
  const int n = model.cells();
  set_initial(out, [&](double g0) { return consistent_state(model, std::vector<double>(n, std::log(g0))); });
}

double ColumnScene::onset_lambda(const GridSize& g) const {
  const SceneGrid sg = specify(g, Form::dynamic);
  const AntiPlaneModel model(sg.spec);
  const OnsetMode om = leading_mode(model, local_solution(sg.spec).mu);
  return std::abs(om.lambda) <= om.lambda_error ? 0.0 : om.lambda;
}

OnsetAnalysis ColumnScene::onset_analysis(const GridSize& g) const {
  OnsetAnalysis a;
  const auto moving = [](const VelocityBC& b) { return b.kind == VelocityBC::velocity && b.value != 0.0; };
  if (moving(layout_.w_lo) || moving(layout_.w_hi)) {
    a.why_not = fmt::format("a wall moves at a prescribed speed, so the layer flows at any speed: the onset of flow is "
                            "defined where the case fixes the stress ratio ({})",
                            c_.scene == SceneKind::annular      ? "drive.kind = \"torque\" with drive.inner_torque"
                            : c_.scene == SceneKind::planar_shear ? "drive.kind = \"stress\" with drive.wall_stress"
                                                                  : "no moving wall");
    return a;
  }
  if (!stress_fixed()) {
    a.why_not = "the fluidity prescribed at a wall (g > 0) rules g = 0 out as a steady state: there is no onset of flow";
    return a;
  }
  const SceneGrid sg = specify(g, Form::dynamic);
  const AntiPlaneModel model(sg.spec);
  LocalSolution loc = local_solution(sg.spec);
  const OnsetMode om = leading_mode(model, loc.mu);
  a.defined = true;
  a.lambda = om.lambda;
  a.lambda_error = om.lambda_error;
  a.coordinate = layout_.coordinate;
  a.x = model.x_axis().centres();
  a.mu = std::move(loc.mu);
  a.mode = om.mode;
  a.log_mode = om.log_mode;
  return a;
}

bool ColumnScene::stress_fixed() const {
  const auto moving = [](const VelocityBC& b) { return b.kind == VelocityBC::velocity && b.value != 0.0; };
  const auto g0_steady = [](const FluidityBC& b) { return b.kind == FluidityBC::zero_flux || b.value == 0.0; };
  return !moving(layout_.w_lo) && !moving(layout_.w_hi) && g0_steady(layout_.g_lo) && g0_steady(layout_.g_hi);
}

// The linear stability of g = 0 on this grid. Above the onset the first guess of the dynamic form
// is the better, by the scaled residual max-norm of the solve's tolerance, of the local estimate
// and the leading mode at its one-mode Galerkin amplitude, g = a phi (with the velocity scale of
// that state). Near the onset the flowing branch is weak, of amplitude ~ lambda^(1/alpha), and the
// local estimate (g_loc where mu > mu_s) is decades too fluid; far above it, where g follows g_loc
// (a strong stress drive on a varying pressure), the local estimate is the better one.
void ColumnScene::onset_start(SceneGrid& out, const AntiPlaneModel& model, const LocalSolution& loc, Form form) const {
  const OnsetMode om = leading_mode(model, loc.mu);
  out.onset_lambda = std::abs(om.lambda) <= om.lambda_error ? 0.0 : om.lambda;
  if (!om.unstable() || form != Form::dynamic) return;
  const double ln_a = std::log(galerkin_amplitude(model, loc.mu, om));
  std::vector<double> ln_g(model.cells());
  for (int i = 0; i < model.cells(); ++i) ln_g[i] = ln_a + std::max(om.log_mode[i], std::log(1e-30));
  std::vector<double> y = consistent_state(model, ln_g);
  if (!(steady_residual(model, y) < steady_residual(model, out.y_estimate))) return;
  out.y_estimate = std::move(y);
  out.estimate_is_mode = true;
  double w_max = 0.0;
  for (int i = 0; i < model.cells(); ++i) w_max = std::max(w_max, std::abs(out.y_estimate[AntiPlaneModel::iw(i)]));
  if (w_max > 0.0) out.spec.w_scale = w_max;
}

ColumnScene::WallScalars ColumnScene::wall_scalars(const AntiPlaneModel& m, const double* y) const {
  WallScalars d;
  const Axis& ax = m.x_axis();
  const bool axi = layout_.geometry == Geometry::axisymmetric;
  const int side = layout_.drive_side;
  d.tau = m.boundary_shear_stress(y, side == 0 ? Boundary::x_lo : Boundary::x_hi, 0);
  // the floored pressure: a driving wall may carry P = 0 (a top wall without confinement)
  d.ratio = std::abs(d.tau) / std::max(P_drive_wall(), m.spec().P_min);
  if (axi) {
    const double R = side == 0 ? ax.lo() : ax.hi();
    d.torque = 2.0 * std::numbers::pi * R * R * std::abs(d.tau);
  }
  for (int i = 0; i < ax.n(); ++i) {
    d.flow_rate += y[AntiPlaneModel::iw(i)] * (axi ? ax.centres()[i] : 1.0) * ax.width(i);
    d.max_g = std::max(d.max_g, std::exp(y[AntiPlaneModel::iu(i)]));
  }
  return d;
}

// The driving wall speed, else the case's wall speed (a schedule's pause: the model's wall is at
// rest), else the largest speed in the layer, else (all at rest) the model's velocity scale.
double ColumnScene::w_wall(const AntiPlaneModel& m, const std::vector<double>& y) const {
  const VelocityBC& lo = m.spec().w_bc.x_lo[0];
  const VelocityBC& hi = m.spec().w_bc.x_hi[0];
  if (lo.kind == VelocityBC::velocity && lo.value != 0.0) return lo.value;
  if (hi.kind == VelocityBC::velocity && hi.value != 0.0) return hi.value;
  if (layout_.w_lo.kind == VelocityBC::velocity && layout_.w_lo.value != 0.0) return layout_.w_lo.value;
  if (layout_.w_hi.kind == VelocityBC::velocity && layout_.w_hi.value != 0.0) return layout_.w_hi.value;
  double w = 0.0;
  for (int i = 0; i < m.cells(); ++i)
    if (std::abs(y[AntiPlaneModel::iw(i)]) > std::abs(w)) w = y[AntiPlaneModel::iw(i)];
  return w != 0.0 ? w : m.spec().w_scale;
}

// The reported wall's prescribed velocity, or (a traction wall) the velocity extrapolated to it
// linearly from the two cells next to it.
double ColumnScene::drive_velocity(const AntiPlaneModel& m, const double* y) const {
  const int side = layout_.drive_side;
  const VelocityBC& b = side == 0 ? m.spec().w_bc.x_lo[0] : m.spec().w_bc.x_hi[0];
  if (b.kind == VelocityBC::velocity) return b.value;
  const Axis& ax = m.x_axis();
  const int n = ax.n();
  const int i0 = side == 0 ? 0 : n - 1, i1 = side == 0 ? 1 : n - 2;
  const double xw = side == 0 ? ax.lo() : ax.hi();
  const double x0 = ax.centres()[i0], x1 = ax.centres()[i1];
  const double w0 = y[AntiPlaneModel::iw(i0)], w1 = y[AntiPlaneModel::iw(i1)];
  return w0 + (w0 - w1) * (xw - x0) / (x0 - x1);
}

std::vector<NamedScalar> ColumnScene::series_scalars(const AntiPlaneModel& m, const double* y) const {
  const WallScalars d = wall_scalars(m, y);
  std::vector<NamedScalar> v = {{"wall_stress_ratio", "1", d.ratio},
                                {"wall_shear_stress", "Pa", d.tau},
                                {"max_g", "1/s", d.max_g},
                                {"flow_rate", "m^2/s", d.flow_rate}};
  if (layout_.geometry == Geometry::axisymmetric) v.push_back({"torque_per_height", "N m/m", d.torque});
  return v;
}

std::vector<double> ColumnScene::probes() const {
  if (!c_.output.probes.empty()) return c_.output.probes;
  const double w = layout_.hi - layout_.lo;
  return {layout_.lo + 0.25 * w, layout_.lo + 0.5 * w, layout_.lo + 0.75 * w};
}

void ColumnScene::report(const AntiPlaneModel& m, const std::vector<double>& y, const ReportContext& ctx,
                         nlohmann::json& s, ResultData& data) const {
  const WallScalars d = wall_scalars(m, y.data());
  const double ww = w_wall(m, y);
  const int n = m.cells();
  const Axis& ax = m.x_axis();
  s["w_wall"] = ww;
  s["wall_stress_ratio"] = d.ratio;
  s["wall_shear_stress_Pa"] = d.tau;
  if (layout_.geometry == Geometry::axisymmetric) s["torque_per_height_N"] = d.torque;
  s["flow_rate_m2_per_s"] = d.flow_rate;
  s["max_g_per_s"] = d.max_g;
  s["grid"] = {{"n", n}, {"min_width_m", ax.min_width()}, {"max_width_m", ax.max_width()}};

  std::vector<double> w_norm(n), ln_g(n), mu(n);  // g is interpolated in log space: it spans decades
  Fields own;
  const Fields& f = ctx.fields ? *ctx.fields : (own = m.fields(y.data()));
  for (int i = 0; i < n; ++i) {
    w_norm[i] = f.w[i] / ww;
    ln_g[i] = std::log(f.g[i]);
  }
  nlohmann::json probes = nlohmann::json::array();
  const auto& xc = ax.centres();
  for (double x : this->probes())
    probes.push_back({{layout_.coordinate + "_m", x},
                      {"w_norm", interpolate(xc, w_norm, x)},
                      {"g_per_s", std::exp(interpolate(xc, ln_g, x))},
                      {"mu", interpolate(xc, f.mu, x)}});
  s["probes"] = probes;

  data.string_attrs["geometry"] = to_string(layout_.geometry);
  data.string_attrs["coordinate"] = layout_.coordinate;
  data.centres = xc;
  data.faces = ax.faces();
  if (c_.output.local_solution) {
    const LocalSolution loc = local_solution(m.spec());
    std::vector<double> lw(n);
    for (int i = 0; i < n; ++i) lw[i] = loc.w[i] / ww;
    data.local = {{"w", layout_.w_unit, loc.w}, {"w_norm", "1", lw}, {"g", "1/s", loc.g}, {"mu", "1", loc.mu}};
  }
}

// Why a 1D scene has no flowing steady state. Where the case fixes the stress ratio, linear
// stability tells on the case's grid: the scene's reason when g = 0 is stable, else a flowing
// state exists and the solver lost it. A moving wall keeps the layer sheared.
std::string ColumnScene::no_flow_advice(const std::string& /*fallback*/) const {
  const auto moving = [](const VelocityBC& b) { return b.kind == VelocityBC::velocity && b.value != 0.0; };
  if (moving(layout_.w_lo) || moving(layout_.w_hi))
    return "a wall moving at a prescribed speed keeps the layer sheared, so the collapse towards g = 0 is a failure of "
           "the solve, not an arrest: try a finer or less stretched grid, or initial.kind = \"estimate\"";
  if (!stress_fixed())
    return "the fluidity prescribed at a wall (g > 0) rules g = 0 out as a steady state, so the collapse towards it is "
           "a failure of the solve: try a finer or less stretched grid, or initial.kind = \"estimate\"";
  SceneGrid sg = specify(grid(), Form::dynamic);
  sg.onset_lambda = onset_lambda(grid());
  if (!(sg.onset_lambda > 0.0)) return onset_reason(sg);
  return fmt::format("g = 0 is unstable on this grid (leading growth rate {:.3g}/t0 > 0 of the linearised fluidity "
                     "equation), so a flowing steady state exists and the solve lost it: try a finer or less "
                     "stretched grid, or initial.kind = \"estimate\"",
                     sg.onset_lambda);
}

// The largest stress ratio that the drive fixes, against mu_s.
std::string ColumnScene::onset_reason(const SceneGrid& sg) const {
  const double mu_s = c_.material.mu_s;
  const LocalSolution loc = local_solution(sg.spec);
  const double mu_max = *std::max_element(loc.mu.begin(), loc.mu.end());
  if (mu_max <= mu_s)
    return fmt::format("the stress ratio that the drive fixes is at most {:.6g} <= mu_s = {:.6g} everywhere: below "
                       "yield, g = 0 is the only steady state; drive harder",
                       mu_max, mu_s);
  return fmt::format("the stress ratio that the drive fixes exceeds mu_s = {:.6g} (up to {:.6g}) only where the "
                     "non-local term keeps g = 0 stable: on this grid its leading growth rate is {:.3g}/t0 <= 0, g = 0 "
                     "is the only steady state; drive harder",
                     mu_s, mu_max, sg.onset_lambda);
}

std::optional<double> ColumnScene::onset_factor(const std::function<void(CaseConfig&, double)>& scale) const {
  const auto flows = [&](double k) {
    CaseConfig c = c_;
    scale(c, k);
    const auto scene = Scene::create(c);
    return dynamic_cast<const ColumnScene&>(*scene).onset_lambda(grid()) > 0.0;
  };
  double lo = 1.0, hi = 2.0;
  for (int i = 0; !flows(hi); ++i) {
    if (i == 30) return std::nullopt;
    lo = hi;
    hi *= 2.0;
  }
  while (hi - lo > 1e-10 * hi) {
    const double mid = 0.5 * (lo + hi);
    (flows(mid) ? hi : lo) = mid;
  }
  return hi;
}

std::string ColumnScene::wall_drive_reason(const SceneGrid& sg, const std::string& ratio_name, double ratio,
                                           const std::string& drive_name, double drive, const std::string& unit,
                                           const std::function<void(CaseConfig&, double)>& scale) const {
  const double mu_s = c_.material.mu_s;
  const std::optional<double> k = onset_factor(scale);
  const std::string flows =
      k ? fmt::format("{} = {:.6g} {} and above flows on this grid", drive_name, *k * std::abs(drive), unit)
        : std::string("drive harder");
  const std::string head = fmt::format("{} = {:.6g}", ratio_name, ratio);
  if (ratio < mu_s * (1.0 - 1e-12))
    return fmt::format("{} is below mu_s = {:.6g}: below yield everywhere, g = 0 is the only steady state; {}", head,
                       mu_s, flows);
  if (ratio <= mu_s * (1.0 + 1e-12))
    return fmt::format("{} equals mu_s = {:.6g}: this is the onset of flow, g = 0 is the only steady state (the flowing "
                       "branch starts above: {})",
                       head, mu_s, flows);
  return fmt::format("{} exceeds mu_s = {:.6g} only in a layer too thin for the non-local term: on this grid g = 0 is "
                     "linearly stable (leading growth rate {:.3g}/t0) and the only steady state; {}",
                     head, mu_s, sg.onset_lambda, flows);
}

std::string ColumnScene::describe() const {
  const SceneGrid sg = specify(grid(), c_.form);
  const Axis axis(sg.spec.x_axis);
  const auto& P = sg.spec.P;
  const auto [Pmin, Pmax] = std::minmax_element(P.begin(), P.end());
  std::string t;
  t += fmt::format("# grid: {} cells on [{:.6g}, {:.6g}] m ({}), cell widths {:.4g} to {:.4g} m\n", axis.n(), axis.lo(),
                   axis.hi(), layout_.coordinate, axis.min_width(), axis.max_width());
  t += fmt::format("# pressure at cell centres: {:.6g} to {:.6g} Pa; floor {:.6g} Pa ({})\n", *Pmin, *Pmax, sg.spec.P_min,
                   sg.spec.floor_everywhere ? "in P/g, tau/P and I" : "in I only");
  t += fmt::format("# unknowns: {} (w and ln g per cell), banded Jacobian (bandwidth 3)\n", 2 * axis.n());
  t += fmt::format("# nominal scales: w {:.6g} {}, g {:.6g} 1/s\n", sg.spec.w_scale, layout_.w_unit, sg.g_nominal);
  return t + describe_extra();
}

}  // namespace ngf::detail
