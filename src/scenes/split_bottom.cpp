// Scene recipe of the split-bottom shear cell (see include/ngf/scenes/split_bottom.hpp).
#include "ngf/scenes/split_bottom.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>

#include "ngf/errors.hpp"
#include "ngf/scenes/scene.hpp"

namespace ngf {

namespace {
void require(bool ok, const std::string& msg) {
  if (!ok) throw InputError(msg);
}
}  // namespace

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

SplitBottomSetup build_split_bottom(Case& c) {
  SplitBottomSetup out;
  ModelSpec& s = out.spec;
  s.geometry = Geometry::axisymmetric;
  s.material = scene_material(c);
  const Material& m = s.material;
  s.form = c.str("case.form") == "reduced" ? Form::reduced : Form::dynamic;
  if (s.form == Form::reduced && c.str("case.mode") != "steady")
    throw InputError("case.form = \"reduced\" is a steady form: use case.mode = \"steady\"");
  s.mu_eps = c.number("solver.mu_eps");
  require(s.mu_eps > 0.0 && s.mu_eps < 1e-3, "solver.mu_eps must lie in (0, 1e-3)");
  out.R_S = c.number("geometry.R_S");
  out.R_shaft = c.number("geometry.R_shaft");
  out.R_out = c.number("geometry.R_out");
  out.H = c.number("geometry.H");
  require(std::isfinite(out.R_shaft) && out.R_shaft > 0.0, fmt::format("geometry.R_shaft = {}: must be positive (m)", out.R_shaft));
  require(std::isfinite(out.R_S) && out.R_S > out.R_shaft,
          fmt::format("geometry.R_S = {}: must exceed R_shaft = {} (m)", out.R_S, out.R_shaft));
  require(std::isfinite(out.R_out) && out.R_out > out.R_S, fmt::format("geometry.R_out = {}: must exceed R_S = {} (m)", out.R_out, out.R_S));
  require(std::isfinite(out.H) && out.H > 0.0, fmt::format("geometry.H = {}: must be positive (m)", out.H));
  if (c.is_auto("geometry.split_width")) c.resolve("geometry.split_width", m.d);
  out.split_width = c.number("geometry.split_width");
  require(std::isfinite(out.split_width) && out.split_width >= 0.0 &&
              out.split_width < std::min(out.R_S - out.R_shaft, out.R_out - out.R_S),
          fmt::format("geometry.split_width = {}: must lie in [0, distance from R_S to the nearest wall)", out.split_width));
  out.omega0 = c.number("drive.omega0");
  require(std::isfinite(out.omega0) && out.omega0 != 0.0, fmt::format("drive.omega0 = {}: must be non-zero (rad/s)", out.omega0));
  out.P_top = c.number("pressure.P_top");
  require(std::isfinite(out.P_top) && out.P_top >= 0.0, fmt::format("pressure.P_top = {}: must be >= 0 Pa", out.P_top));
  const double G = c.number("gravity.G");
  require(std::isfinite(G) && G >= 0.0, "gravity.G must be >= 0");
  require(out.P_top > 0.0 || (G > 0.0 && m.drho > 0.0), "pressure is zero everywhere: set pressure.P_top > 0 or gravity");

  const long nr = c.integer("grid.nr"), nz = c.integer("grid.nz");
  require(nr >= 3 && nz >= 3, fmt::format("grid.nr = {}, grid.nz = {}: at least 3 cells per direction are needed", nr, nz));
  // about 5 kB per cell at the factorisation (400 x 200 cells: 416 MB)
  require(nr * nz <= 1000000, fmt::format("grid.nr x grid.nz = {}: at most 1 million cells (about 5 GB)", nr * nz));
  const double rb = c.number("grid.r_beta"), zb = c.number("grid.z_beta");
  require(rb >= 0.0 && rb <= 20.0 && zb >= 0.0 && zb <= 20.0, "grid.r_beta and grid.z_beta must lie in [0, 20]");
  const double wb = c.number("grid.r_wall_beta");
  require(wb >= 0.0 && wb <= 10.0, "grid.r_wall_beta must lie in [0, 10]");
  s.x_axis = {out.R_shaft, out.R_out, static_cast<int>(nr), rb > 0 ? Cluster::interior : (wb > 0 ? Cluster::both : Cluster::none),
              rb > 0 ? rb : wb, out.R_S, wb};
  s.y_axis = AxisSpec{0.0, out.H, static_cast<int>(nz), zb > 0 ? Cluster::low : Cluster::none, zb, 0.0};
  const Axis ax(s.x_axis), ay(*s.y_axis);
  const int n = ax.n() * ay.n();

  s.P.resize(n);
  for (int j = 0; j < ay.n(); ++j)
    for (int i = 0; i < ax.n(); ++i) s.P[i + ax.n() * j] = out.P_top + m.phi * m.drho * G * (out.H - ay.centres()[j]);
  if (c.is_auto("pressure.P_min")) c.resolve("pressure.P_min", 0.5 * m.phi * m.drho * G * m.d);
  s.P_min = c.number("pressure.P_min");
  require(std::isfinite(s.P_min) && s.P_min >= 0.0, "pressure.P_min must be >= 0 Pa");

  s.w_bc.x_lo.assign(ay.n(), {VelocityBC::velocity, out.omega0});  // shaft
  s.w_bc.x_hi.assign(ay.n(), {VelocityBC::velocity, 0.0});         // outer wall
  s.w_bc.y_hi.assign(ax.n(), {VelocityBC::free, 0.0});             // free surface or frictionless plate
  const std::string profile = c.str("geometry.split_profile");
  const bool smooth = profile == "smooth";
  s.w_bc.y_lo.resize(ax.n());
  for (int i = 0; i < ax.n(); ++i)
    s.w_bc.y_lo[i] = {VelocityBC::velocity,
                  bottom_speed(ax.faces()[i], ax.faces()[i + 1], out.R_S, out.split_width, out.omega0, smooth)};
  s.g_bc.x_lo.assign(ay.n(), {});
  s.g_bc.x_hi.assign(ay.n(), {});
  s.g_bc.y_lo.assign(ax.n(), {});
  s.g_bc.y_hi.assign(ax.n(), {});
  s.w_scale = std::abs(out.omega0);

  // Nominal fluidity: a band of a few grains shearing at omega0 R_S over its width, at mu ~ mu_s.
  out.g_nominal = std::abs(out.omega0) * out.R_S / (10.0 * m.d) / m.mu_s;
  // First guess: a vertical band at R_S of width H/4, uniform fluidity.
  if (c.is_auto("initial.g")) c.resolve("initial.g", 1e-3 * out.g_nominal);
  std::string kind = c.str("initial.kind");
  if (kind == "auto") kind = c.str("case.mode") == "steady" ? "estimate" : "uniform";
  const double g_est = 0.3 * out.g_nominal;
  const double g0 = kind == "uniform" ? c.number("initial.g") : g_est;
  require(std::isfinite(g0) && g0 > 0.0, "initial.g must be positive (1/s)");
  const double width = std::max(0.25 * out.H, 2.0 * m.d);
  auto state = [&](double g) {
    std::vector<double> y(2 * n);
    for (int j = 0; j < ay.n(); ++j)
      for (int i = 0; i < ax.n(); ++i) {
        const int cidx = i + ax.n() * j;
        const double r = ax.centres()[i];
        // w is algebraic (IDACalcIC recomputes it), but a start that meets the walls helps its Newton
        y[AntiPlaneModel::iw(cidx)] = out.omega0 * 0.5 * std::erfc((r - out.R_S) / width);
        y[AntiPlaneModel::iu(cidx)] = std::log(g);
      }
    return y;
  };
  out.y_estimate = state(g_est);
  out.y0 = kind == "uniform" ? state(g0) : out.y_estimate;
  out.initial_desc = kind == "uniform" ? fmt::format("uniform g = {:.3g} 1/s", g0) : "estimate";

  const std::vector<double>& pr = c.list("output.probes");
  out.probes = pr.empty() ? std::vector<double>{0.5, 0.5, 0.8, 0.5, 0.8, 0.9, 1.0, 0.5} : pr;
  require(out.probes.size() % 2 == 0, "output.probes: split_bottom takes pairs (r/R_S, z/H)");
  for (std::size_t k = 0; k < out.probes.size(); k += 2) {
    const double r = out.probes[k] * out.R_S, z = out.probes[k + 1] * out.H;
    require(r >= out.R_shaft && r <= out.R_out && z >= 0.0 && z <= out.H,
            fmt::format("output.probes: ({}, {}) lies outside the cell", out.probes[k], out.probes[k + 1]));
  }
  return out;
}

}  // namespace ngf
