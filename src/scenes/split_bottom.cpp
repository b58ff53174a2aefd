// The split-bottom shear cell (see include/ngf/scenes/split_bottom.hpp): grid, bottom speed
// profile, first guess, and the cell's diagnostics (torques of the driving and still parts and
// their balance, probes with a Richardson estimate, the mid-plane erf fit, the dome height).
#include "ngf/scenes/split_bottom.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <limits>
#include <numbers>

#include "factories.hpp"
#include "ngf/errors.hpp"
#include "ngf/discretization/interpolation.hpp"
#include "ngf/scenes/band_fit.hpp"

namespace ngf {

double bottom_speed(double a, double b, double R_S, double w, double omega0, bool smooth) {
  // integral of the profile from 0 to x; over the split the speed is omega0 (1 - S(s)),
  // s = (r - R_S + w/2)/w, with S(s) = s (linear) or 3 s^2 - 2 s^3 (smooth: C1 at both ends)
  auto F = [&](double x) {
    if (w <= 0.0) return omega0 * std::min(x, R_S);
    const double r1 = R_S - 0.5 * w;
    const double s = std::clamp((x - r1) / w, 0.0, 1.0);
    const double intS = smooth ? s * s * s - 0.5 * s * s * s * s : 0.5 * s * s;  // int_0^s S
    return omega0 * (std::min(x, r1) + w * (s - intS));
  };
  // exact on the plateaus (the difference quotient would be off by rounding)
  if (b <= R_S - 0.5 * w && (w > 0.0 || b <= R_S)) return omega0;
  if (a >= R_S + 0.5 * w) return 0.0;
  return (F(b) - F(a)) / (b - a);
}

double extrapolate_h2_log_h(double t0, double t1, double t2) { return t0 + (7.0 * (t0 - t1) - (t1 - t2)) / 9.0; }

namespace {

constexpr int kPinBaseR = 20, kPinBaseZ = 10;  // the base grid of the kept faces

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

class SplitBottom final : public Scene {
 public:
  explicit SplitBottom(const CaseConfig& c) : Scene(c) {}

  GridSize grid() const override { return {c_.grid.nr, c_.grid.nz}; }
  // Sequencing: half the cells per direction, down to 16 x 8 cells.
  std::optional<GridSize> coarser(const GridSize& g) const override {
    if (!c_.solver.sequencing || g.nx < 32 || g.ny < 16) return std::nullopt;
    return GridSize{g.nx / 2, g.ny / 2};
  }
  SceneGrid specify(const GridSize& g, Form form) const override;
  void set_loads(ModelSpec& s) const override;
  void add_first_guess(SceneGrid& s) const override;
  std::string w_name() const override { return "omega"; }
  std::string w_unit() const override { return "rad/s"; }
  double w_wall(const AntiPlaneModel&, const std::vector<double>&) const override { return c_.drive.omega0; }
  // the shaft and the disk rotate at the drive's omega0 of the moment
  double drive_velocity(const AntiPlaneModel& m, const double*) const override { return m.spec().w_bc.x_lo[0].value; }
  std::vector<NamedScalar> series_scalars(const AntiPlaneModel& m, const double* y) const override;
  void report(const AntiPlaneModel& m, const std::vector<double>& y, const ReportContext& ctx, nlohmann::json& s,
              ResultData& data) const override;
  std::string describe() const override;

 private:
  struct Diag {
    double torque_drive = 0, torque_still = 0, imbalance = 0, max_g = 0;
    ErfFit fit;
    double dome_05 = NAN, dome_08 = NAN;
  };
  Diag diagnose(const AntiPlaneModel& m, const double* y, bool band) const;
  std::vector<double> probes() const {
    return c_.output.probes.empty() ? std::vector<double>{0.5, 0.5, 0.8, 0.5, 0.8, 0.9, 1.0, 0.5} : c_.output.probes;
  }
  std::vector<double> probe_values(const AntiPlaneModel& m, const std::vector<double>& y) const;
  nlohmann::json torque_extrapolation(const AntiPlaneModel& m, double torque, const ReportContext& ctx) const;
};

SceneGrid SplitBottom::specify(const GridSize& g, Form form) const {
  const auto& geo = c_.geometry;
  const Material& m = c_.material;
  const double omega0 = c_.drive.omega0;
  SceneGrid out;
  out.size = g;
  ModelSpec& s = out.spec;
  s.geometry = Geometry::axisymmetric;
  s.material = m;
  s.form = form;
  s.mu_eps = c_.solver.mu_eps;
  const double rb = c_.grid.r_beta, zb = c_.grid.z_beta, wb = c_.grid.r_wall_beta;
  s.x_axis = {geo.R_shaft, geo.R_out, g.nx, rb > 0 ? Cluster::interior : (wb > 0 ? Cluster::both : Cluster::none),
              rb > 0 ? rb : wb, geo.R_S, wb};
  // Faces on the kinks of the data: the ends of the split ramp (R_S for a sharp split) and the depth
  // where the pressure reaches its floor P_min (a kink of I in z). Each is placed on a fixed base
  // grid of 20 x 10 cells and carried to the grid by its multiple, so every grid whose sizes are
  // multiples of 20 x 10 has the same map and its error falls regularly with h (docs/model.md section 6).
  s.x_axis.pins = geo.split_width > 0.0 ? std::vector<double>{geo.R_S - 0.5 * geo.split_width, geo.R_S + 0.5 * geo.split_width}
                                        : std::vector<double>{geo.R_S};
  s.x_axis.pin_base = kPinBaseR;
  s.y_axis = AxisSpec{0.0, geo.H, g.ny, zb > 0 ? Cluster::low : Cluster::none, zb, 0.0};
  const double weight = m.phi * m.drho * c_.G;
  const double floor_depth = weight > 0.0 ? (c_.pressure.P_min - c_.pressure.P_top) / weight : 0.0;
  if (floor_depth > 0.0 && floor_depth < geo.H) {
    s.y_axis->pins = {geo.H - floor_depth};
    s.y_axis->pin_base = kPinBaseZ;
  }
  const Axis ax(s.x_axis), ay(*s.y_axis);
  const int nx = ax.n(), ny = ay.n();
  // the product in 64 bits: two unknowns per cell are indexed in int (config bounds the cells)
  if (static_cast<long long>(nx) * ny > std::numeric_limits<int>::max() / 2)
    throw InputError(fmt::format("grid.nr x grid.nz = {} x {}: too many cells to index", nx, ny));
  s.P_min = c_.pressure.P_min;
  s.floor_everywhere = c_.pressure.floor == PressureFloor::full;
  set_loads(s);
  s.g_bc.x_lo.assign(ny, {});
  s.g_bc.x_hi.assign(ny, {});
  s.g_bc.y_lo.assign(nx, {});
  s.g_bc.y_hi.assign(nx, {});
  s.w_scale = std::abs(omega0);

  // Nominal fluidity: a band of a few grains shearing at omega0 R_S over its width, at mu ~ mu_s.
  out.g_nominal = std::abs(omega0) * geo.R_S / (10.0 * m.d) / m.mu_s;
  return out;
}

// The wall speeds (shaft and disk at omega0, the ring and the outer wall still, a free or
// frictionless top) and the pressure P_top + phi drho G (H - z) on the axes of `s`.
void SplitBottom::set_loads(ModelSpec& s) const {
  const auto& geo = c_.geometry;
  const Material& m = c_.material;
  const double omega0 = c_.drive.omega0;
  const Axis ax(s.x_axis), ay(*s.y_axis);
  const int nx = ax.n(), ny = ay.n();
  s.P.resize(static_cast<std::size_t>(nx) * ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) s.P[i + nx * j] = c_.pressure.P_top + m.phi * m.drho * c_.G * (geo.H - ay.centres()[j]);
  s.w_bc.x_lo.assign(ny, {VelocityBC::velocity, omega0});  // shaft
  s.w_bc.x_hi.assign(ny, {VelocityBC::velocity, 0.0});     // outer wall
  s.w_bc.y_hi.assign(nx, {VelocityBC::free, 0.0});         // free surface or frictionless plate
  const bool smooth = geo.split_profile == SplitProfile::smooth;
  s.w_bc.y_lo.resize(nx);
  for (int i = 0; i < nx; ++i)
    s.w_bc.y_lo[i] = {VelocityBC::velocity,
                      bottom_speed(ax.faces()[i], ax.faces()[i + 1], geo.R_S, geo.split_width, omega0, smooth)};
}

void SplitBottom::add_first_guess(SceneGrid& out) const {
  const auto& geo = c_.geometry;
  const double omega0 = c_.drive.omega0;
  const Axis ax(out.spec.x_axis), ay(*out.spec.y_axis);
  const int nx = ax.n(), ny = ay.n(), n = nx * ny;
  // First guess: a vertical band at R_S of width H/4, uniform fluidity.
  const double width = std::max(0.25 * geo.H, 2.0 * c_.material.d);
  auto state = [&](double gv) {
    std::vector<double> y(2L * n);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int c = i + nx * j;
        // w is algebraic (IDACalcIC recomputes it), but a start that meets the walls helps its Newton
        y[AntiPlaneModel::iw(c)] = omega0 * 0.5 * std::erfc((ax.centres()[i] - geo.R_S) / width);
        y[AntiPlaneModel::iu(c)] = std::log(gv);
      }
    return y;
  };
  out.y_estimate = state(0.3 * out.g_nominal);
  set_initial(out, state);
}

SplitBottom::Diag SplitBottom::diagnose(const AntiPlaneModel& m, const double* y, bool band) const {
  Diag d;
  const auto b = m.boundary_fluxes(y);
  const double two_pi = 2.0 * std::numbers::pi;
  // torque applied on the material through a face: -2 pi Phi on low faces, +2 pi Phi on high faces
  for (double phi : b.x_lo) d.torque_drive += -two_pi * phi;  // shaft (rotating)
  for (double phi : b.x_hi) d.torque_still += two_pi * phi;   // outer wall
  for (double phi : b.y_hi) d.torque_still += two_pi * phi;   // free top (zero)
  // Bottom faces: the driving part is r < R_S + w/2 (disk and ramp), the still ring beyond. A face
  // that straddles that radius is apportioned by length, so that the split of the torque varies
  // continuously with the grid instead of jumping when a face end crosses the ramp end
  // (docs/model.md section 6).
  const double r_end = c_.geometry.R_S + 0.5 * c_.geometry.split_width;
  const auto& rf = m.x_axis().faces();
  for (int i = 0; i < m.nx(); ++i) {
    const double t = -two_pi * b.y_lo[i];
    const double f = std::clamp((r_end - rf[i]) / (rf[i + 1] - rf[i]), 0.0, 1.0);
    d.torque_drive += f * t;
    d.torque_still += (1.0 - f) * t;
  }
  // (a cell at rest, a schedule's pause: no torque at all, and no imbalance either)
  const double scale = std::max(std::abs(d.torque_drive), std::abs(d.torque_still));
  d.imbalance = scale > 0.0 ? (d.torque_drive + d.torque_still) / std::abs(d.torque_drive) : 0.0;
  for (int c = 0; c < m.cells(); ++c) d.max_g = std::max(d.max_g, std::exp(y[AntiPlaneModel::iu(c)]));
  if (!band) return d;
  const auto& rc = m.x_axis().centres();
  const auto& zc = m.y_axis().centres();
  const double H = c_.geometry.H;
  std::vector<double> v(m.cells());
  for (int c = 0; c < m.cells(); ++c) v[c] = y[AntiPlaneModel::iw(c)] / c_.drive.omega0;
  std::vector<double> mid(rc.size());
  for (std::size_t i = 0; i < rc.size(); ++i) mid[i] = bilinear(rc, zc, v, rc[i], 0.5 * H, false);
  d.fit = fit_erf_band(rc, mid);
  auto dome = [&](double r) {
    std::vector<double> prof(zc.size());
    for (std::size_t j = 0; j < zc.size(); ++j) prof[j] = bilinear(rc, zc, v, r, zc[j], false);
    return crossing_height(zc, prof, 0.5);
  };
  d.dome_05 = dome(0.5 * c_.geometry.R_S);
  d.dome_08 = dome(0.8 * c_.geometry.R_S);
  return d;
}

std::vector<NamedScalar> SplitBottom::series_scalars(const AntiPlaneModel& m, const double* y) const {
  const Diag d = diagnose(m, y, true);
  // a profile that cannot be fitted (e.g. at the start) is recorded as 0, not NaN
  const double R_c = d.fit.ok && std::isfinite(d.fit.R_c) ? d.fit.R_c : 0.0;
  const double delta = d.fit.ok && std::isfinite(d.fit.delta) ? d.fit.delta : 0.0;
  return {{"torque_drive", "N m", d.torque_drive}, {"torque_still", "N m", d.torque_still},
          {"max_g", "1/s", d.max_g},               {"R_c", "m", R_c},
          {"delta", "m", delta}};
}

// omega/omega0 at the probe points of a state
std::vector<double> SplitBottom::probe_values(const AntiPlaneModel& m, const std::vector<double>& y) const {
  std::vector<double> v(m.cells());
  for (int c = 0; c < m.cells(); ++c) v[c] = y[AntiPlaneModel::iw(c)] / c_.drive.omega0;
  const auto pr = probes();
  std::vector<double> out;
  for (std::size_t k = 0; k < pr.size(); k += 2)
    out.push_back(bicubic(m.x_axis().centres(), m.y_axis().centres(), v, pr[k] * c_.geometry.R_S,
                          pr[k + 1] * c_.geometry.H));
  return out;
}

// The driving torque extrapolated from the grid (h) and its two coarser sequencing levels (2h, 4h)
// with the error expansion the split profile's regularity gives (docs/model.md section 7):
// - smooth (C1, S'' jumps at the ends of the fall): T = T* + a h^2 ln h + b h^2, solved exactly from
//   the three torques: T* = T0 + (7 (T0 - T1) - (T1 - T2)) / 9 (with a = 0 it is the order-2 Richardson
//   value T0 + (T0 - T1)/3). A fitted power drifts here (1.2 to 1.56 over 160 x 80 ... 480 x 240),
//   the h^2 ln h fit of four grid triples agrees to 4e-6.
// - linear (kinks): T* = T0 + (T0 - T1) / (2^p - 1), p = log2((T1 - T2) / (T0 - T1)), the order the
//   three grids show (about 1.45, steady over 40 x 20 ... 640 x 320).
// Only where the three grids halve exactly and share one map (multiples of 20 x 10: the grid a
// multiple of 80 x 40), and the changes shrink with one sign; never for the sharp split, whose
// torque grows like ln(1/h); otherwise only the reason (no value).
nlohmann::json SplitBottom::torque_extrapolation(const AntiPlaneModel& m, double t0, const ReportContext& ctx) const {
  const auto reason = [](const std::string& why) { return nlohmann::json{{"reason", why}}; };
  if (c_.geometry.split_width <= 0.0)
    return reason("the sharp split (geometry.split_width = 0): the torque grows like ln(1/h) and has no grid limit");
  if (!ctx.levels || ctx.levels->size() < 2) return reason("fewer than two coarser sequencing levels");
  const AntiPlaneModel& m1 = *ctx.levels->back().model;
  const AntiPlaneModel& m2 = *(*ctx.levels)[ctx.levels->size() - 2].model;
  const GridSize g0{m.nx(), m.ny()}, g1{m1.nx(), m1.ny()}, g2{m2.nx(), m2.ny()};
  const auto same_map = [](const GridSize& g) { return g.nx % kPinBaseR == 0 && g.ny % kPinBaseZ == 0; };
  if (!(g1.nx * 2 == g0.nx && g1.ny * 2 == g0.ny && g2.nx * 2 == g1.nx && g2.ny * 2 == g1.ny))
    return reason("the coarser levels do not halve the grid exactly");
  if (!(same_map(g0) && same_map(g1) && same_map(g2)))
    return reason(fmt::format("the grids {}, {}, {} are not all multiples of {} x {} (grid.nr, grid.nz multiples of "
                              "{} x {} are)",
                              g0.name(), g1.name(), g2.name(), kPinBaseR, kPinBaseZ, 4 * kPinBaseR, 4 * kPinBaseZ));
  const double t1 = diagnose(m1, ctx.levels->back().y.data(), false).torque_drive;
  const double t2 = diagnose(m2, (*ctx.levels)[ctx.levels->size() - 2].y.data(), false).torque_drive;
  const double d0 = t0 - t1, d1 = t1 - t2;
  if (!(d0 * d1 > 0.0 && std::abs(d0) < std::abs(d1))) return reason("the changes do not shrink with one sign");
  const double p = std::log2(d1 / d0);  // the order the three grids show (both profiles: reported)
  const bool smooth = c_.geometry.split_profile == SplitProfile::smooth;
  const double t_star = smooth ? extrapolate_h2_log_h(t0, t1, t2) : t0 + d0 / (std::pow(2.0, p) - 1.0);
  return {{"torque_drive_Nm", t_star},
          {"expansion", smooth ? "T* + a h^2 ln h + b h^2" : "T* + a h^p, p observed"},
          {"observed_order", p},
          {"relative_change", std::abs(t_star - t0) / std::abs(t0)},
          {"grids", {g0.name(), g1.name(), g2.name()}},
          {"torques_Nm", {t0, t1, t2}}};
}

void SplitBottom::report(const AntiPlaneModel& m, const std::vector<double>& y, const ReportContext& ctx,
                         nlohmann::json& s, ResultData& data) const {
  const auto& geo = c_.geometry;
  const Diag d = diagnose(m, y.data(), true);
  s["w_wall"] = c_.drive.omega0;
  s["H_m"] = geo.H;
  s["R_S_m"] = geo.R_S;
  s["P_top_Pa"] = c_.pressure.P_top;
  s["torque_drive_Nm"] = d.torque_drive;
  s["torque_still_Nm"] = d.torque_still;
  s["torque_imbalance"] = d.imbalance;
  s["max_g_per_s"] = d.max_g;
  // A fit that did not converge has no meaningful parameters: reported as null (with the flags).
  auto fitted = [&](double v) { return d.fit.ok ? number_or_null(v) : nlohmann::json(nullptr); };
  s["band_fit"] = {{"R_c_m", fitted(d.fit.R_c)}, {"delta_m", fitted(d.fit.delta)}, {"A0", fitted(d.fit.A0)},
                   {"rms", fitted(d.fit.rms)},   {"ok", d.fit.ok},                  {"ill_conditioned", d.fit.ill_conditioned}};
  s["dome_height_m"] = {{"r_0.5R_S", number_or_null(d.dome_05)}, {"r_0.8R_S", number_or_null(d.dome_08)}};
  s["grid"] = {{"nr", m.nx()}, {"nz", m.ny()}, {"min_dr_m", m.x_axis().min_width()}, {"min_dz_m", m.y_axis().min_width()}};

  Fields own;
  const Fields& f = ctx.fields ? *ctx.fields : (own = m.fields(y.data()));
  const auto& rc = m.x_axis().centres();
  const auto& zc = m.y_axis().centres();
  const int nc = m.cells();
  std::vector<double> w_norm(nc), ln_g(nc);
  for (int k = 0; k < nc; ++k) {
    w_norm[k] = f.w[k] / c_.drive.omega0;
    ln_g[k] = std::log(f.g[k]);
  }
  const auto pr = probes();
  nlohmann::json probes = nlohmann::json::array();
  for (std::size_t k = 0; k < pr.size(); k += 2) {
    const double r = pr[k] * geo.R_S, z = pr[k + 1] * geo.H;
    probes.push_back({{"r_over_R_S", pr[k]},
                      {"z_over_H", pr[k + 1]},
                      {"w_norm", bicubic(rc, zc, w_norm, r, z)},
                      {"g_per_s", std::exp(bicubic(rc, zc, ln_g, r, z))},
                      {"mu", bicubic(rc, zc, f.mu, r, z)}});
  }
  // Richardson extrapolation of the probe values from the last two sequencing levels (grids
  // refined by 2 with the same mapping, second order): q + (q - q_coarse)/3, and the size of the
  // correction as an error estimate of the fine-grid value. Only for an exact ratio of 2.
  if (const SolvedLevel* c = ctx.coarse(); c && 2 * c->model->nx() == m.nx() && 2 * c->model->ny() == m.ny()) {
    const std::vector<double> qc = probe_values(*c->model, c->y);
    for (std::size_t k = 0; k < probes.size() && k < qc.size(); ++k) {
      const double q = probes[k]["w_norm"].get<double>();
      probes[k]["w_norm_richardson"] = q + (q - qc[k]) / 3.0;
      probes[k]["w_norm_error_estimate"] = std::abs(q - qc[k]) / 3.0;
    }
  }
  s["probes"] = probes;
  s["torque_extrapolation"] = torque_extrapolation(m, d.torque_drive, ctx);

  data.string_attrs["geometry"] = "axisymmetric";
  data.string_attrs["coordinate"] = "r,z";
  data.string_attrs["top"] = c_.pressure.P_top > 0.0 ? "plate" : "free";
  data.double_attrs["R_S"] = geo.R_S;
  data.double_attrs["R_shaft"] = geo.R_shaft;
  data.double_attrs["R_out"] = geo.R_out;
  data.double_attrs["H"] = geo.H;
  data.double_attrs["split_width"] = geo.split_width;
  data.double_attrs["P_top"] = c_.pressure.P_top;
  data.grid = {{"r_centres", "m", rc}, {"z_centres", "m", zc}, {"r_faces", "m", m.x_axis().faces()},
               {"z_faces", "m", m.y_axis().faces()}};
  data.field_shape = {static_cast<std::size_t>(m.ny()), static_cast<std::size_t>(m.nx())};
}

std::string SplitBottom::describe() const {
  const SceneGrid sg = specify(grid(), c_.form);
  const Axis ax(sg.spec.x_axis), ay(*sg.spec.y_axis);
  const auto& geo = c_.geometry;
  std::string t;
  t += fmt::format("# grid: {} x {} cells (r x z) on [{:.6g}, {:.6g}] x [0, {:.6g}] m; dr {:.4g} to {:.4g} m, "
                   "dz {:.4g} to {:.4g} m\n",
                   ax.n(), ay.n(), ax.lo(), ax.hi(), ay.hi(), ax.min_width(), ax.max_width(), ay.min_width(),
                   ay.max_width());
  t += fmt::format("# unknowns: {} (omega and ln g per cell), sparse Jacobian (KLU, AMD ordering)\n", 2L * ax.n() * ay.n());
  t += fmt::format("# pressure: {:.6g} Pa at the top to {:.6g} Pa at the bottom; floor {:.6g} Pa ({})\n",
                   c_.pressure.P_top, sg.spec.P.front(), sg.spec.P_min,
                   sg.spec.floor_everywhere ? "in P/g, tau/P and I" : "in I only");
  t += fmt::format("# top: {}; split: width {:.4g} m about R_S = {:.4g} m\n",
                   c_.pressure.P_top > 0 ? "plate (P_top, no shear traction)" : "free surface", geo.split_width, geo.R_S);
  return t;
}

}  // namespace

std::unique_ptr<Scene> make_split_bottom(const CaseConfig& c) { return std::make_unique<SplitBottom>(c); }

}  // namespace ngf
