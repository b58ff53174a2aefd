// Scene recipes for the 1D scenes (see include/ngf/scenes/scene.hpp and model.md section 5).
//   planar_shear: y in [0, L], wall y = 0 at rest, wall y = L driven by speed or stress;
//                 P = P_top (+ phi drho G (L - y) with pressure.gravity).
//   annular:      r in [R_i, R_o], inner wall driven by speed or torque, outer wall at rest,
//                 P = P_top uniform (no gravity).
//   chute:        y in [0, H] normal to a rough base tilted by theta; base at rest with g = 0
//                 (default), free surface traction-free with zero fluidity flux;
//                 body force phi drho G sin(theta), P = P_top + phi drho G cos(theta) (H - y).
#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <numbers>

#include "ngf/errors.hpp"
#include "ngf/scenes/scene.hpp"

namespace ngf {

namespace {

void require(bool ok, const std::string& msg) {
  if (!ok) throw InputError(msg);
}


FluidityBC fluidity_bc(Case& c, const char* kind_key, const char* value_key) {
  FluidityBC bc;
  if (c.str(kind_key) == "value") {
    bc.kind = FluidityBC::dirichlet;
    bc.value = c.number(value_key);
    require(std::isfinite(bc.value) && bc.value >= 0.0, fmt::format("{} = {}: must be >= 0 (1/s)", value_key, bc.value));
  } else {
    require(c.number(value_key) == 0.0, fmt::format("{} is set but {} is not \"value\"", value_key, kind_key));
  }
  return bc;
}

// First guess of the fluidity for a steady solve: the local solution where it flows, and in
// still zones (mu <= mu_s) the non-local creep that decays from the nearest flowing cell as
// exp(-int dx / xi(mu)), started at a tenth of the nominal fluidity. Without any flowing cell
// (a sub-yield drive) the guess is uniform, a thousandth of the nominal fluidity.
std::vector<double> creep_estimate(const ModelSpec& s, const LocalSolution& loc, double g_nominal) {
  const Axis axis(s.x_axis);
  const int n = axis.n();
  const auto& x = axis.centres();
  std::vector<double> decay(n, INFINITY);  // int dx / xi from the nearest flowing cell
  for (int dir : {+1, -1}) {
    double acc = INFINITY;
    for (int k = 0; k < n; ++k) {
      const int i = dir > 0 ? k : n - 1 - k;
      if (loc.mu[i] > s.material.mu_s) {
        acc = 0.0;
      } else if (std::isfinite(acc)) {
        const int j = i - dir;  // previous cell along the sweep
        acc += std::abs(x[i] - x[j]) / rheology::xi(s.material, std::min(loc.mu[i], s.material.mu_s * (1.0 - 1e-9)));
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

}  // namespace

Material scene_material(Case& c) {
  Material m;
  if (!Material::preset(c.str("material.preset"), m)) throw InputError("material.preset: unknown preset");
  struct Item {
    const char* key;
    double* field;
  };
  const Item items[] = {{"material.mu_s", &m.mu_s}, {"material.A", &m.A},       {"material.b", &m.b},
                        {"material.alpha", &m.alpha}, {"material.d", &m.d},     {"material.rho", &m.rho},
                        {"material.drho", &m.drho}, {"material.phi", &m.phi}};
  for (const auto& it : items) {
    if (c.is_auto(it.key)) c.resolve(it.key, *it.field);
    *it.field = c.number(it.key);
  }
  m.t0 = c.number("material.t0");
  auto pos = [](const char* key, double v, const char* why) {
    require(std::isfinite(v) && v > 0.0, fmt::format("{} = {}: must be positive ({})", key, v, why));
  };
  pos("material.mu_s", m.mu_s, "the static yield stress ratio");
  pos("material.b", m.b, "the local rheology coefficient");
  pos("material.alpha", m.alpha, "the rate exponent");
  pos("material.d", m.d, "the particle diameter in m");
  pos("material.rho", m.rho, "the particle density in kg/m^3");
  pos("material.phi", m.phi, "the solid fraction");
  pos("material.t0", m.t0, "the fluidity time scale in s");
  require(m.phi <= 1.0, fmt::format("material.phi = {}: a solid fraction cannot exceed 1", m.phi));
  require(std::isfinite(m.A) && m.A > 0.0,
          fmt::format("material.A = {}: must be positive; A = 0 is the local limit, which this solver "
                      "does not integrate (use output.local_solution = true for the local profile)", m.A));
  require(std::isfinite(m.drho) && m.drho >= 0.0, fmt::format("material.drho = {}: must be >= 0", m.drho));
  return m;
}

SceneSetup build_scene(Case& c) {
  SceneSetup out;
  out.scene = c.scene();
  ModelSpec& s = out.spec;
  // a 1D grid (no y axis) has one boundary face at each end
  s.w_bc.x_lo.resize(1);
  s.w_bc.x_hi.resize(1);
  s.g_bc.x_lo.resize(1);
  s.g_bc.x_hi.resize(1);
  VelocityBC &w_lo = s.w_bc.x_lo[0], &w_hi = s.w_bc.x_hi[0];
  s.material = scene_material(c);
  const Material& m = s.material;
  const std::string form = c.str("case.form");
  s.form = form == "reduced" ? Form::reduced : Form::dynamic;
  if (s.form == Form::reduced && c.str("case.mode") != "steady")
    throw InputError("case.form = \"reduced\" is a steady form: use case.mode = \"steady\"");
  s.mu_eps = c.number("solver.mu_eps");
  require(s.mu_eps > 0.0 && s.mu_eps < 1e-3, "solver.mu_eps must lie in (0, 1e-3)");

  // grid
  const long n = c.integer("grid.n");
  require(n >= 3, fmt::format("grid.n = {}: at least 3 cells are needed", n));
  require(n <= 1000000, fmt::format("grid.n = {}: too many cells for a 1D scene", n));
  s.x_axis.n = static_cast<int>(n);
  const std::string cl = c.str("grid.cluster");
  s.x_axis.cluster = cl == "low" ? Cluster::low : cl == "high" ? Cluster::high : cl == "both" ? Cluster::both : Cluster::none;
  s.x_axis.beta = c.number("grid.beta");
  require(s.x_axis.beta >= 0.0 && s.x_axis.beta <= 20.0, fmt::format("grid.beta = {}: must lie in [0, 20]", s.x_axis.beta));

  const double P_top = c.number("pressure.P_top");
  require(std::isfinite(P_top) && P_top >= 0.0, fmt::format("pressure.P_top = {}: must be >= 0 Pa", P_top));
  double G_n = 0.0;  // gravity normal to the layer (0 when the weight does not load P)
  double body = 0.0;
  const std::string drive = out.scene == "chute" ? "" : c.str("drive.kind");

  if (out.scene == "planar_shear") {
    const double L = c.number("geometry.L");
    require(std::isfinite(L) && L > 0.0, fmt::format("geometry.L = {}: must be positive (m)", L));
    s.geometry = Geometry::planar;
    s.x_axis.lo = 0.0;
    s.x_axis.hi = L;
    out.coordinate = "y";
    out.w_name = "v_x";
    out.w_unit = "m/s";
    if (c.flag("pressure.gravity")) G_n = c.number("gravity.G");
    w_lo = {VelocityBC::velocity, 0.0};
    out.drive_side = 1;
    if (drive == "speed") {
      const double V = c.number("drive.wall_speed");
      require(std::isfinite(V) && V != 0.0, fmt::format("drive.wall_speed = {}: must be non-zero (m/s)", V));
      require(std::isnan(c.number("drive.wall_stress")), "drive.wall_stress is set but drive.kind = \"speed\"");
      w_hi = {VelocityBC::velocity, V};
    } else {
      const double tau = c.number("drive.wall_stress");
      require(std::isfinite(tau) && tau != 0.0,
              fmt::format("drive.wall_stress = {}: set a non-zero wall stress in Pa for drive.kind = \"stress\"", tau));
      require(!c.user_set("drive.wall_speed") || std::isnan(c.number("drive.wall_speed")),
              "drive.wall_speed is set but drive.kind = \"stress\" (remove it or set it to nan)");
      w_hi = {VelocityBC::traction, tau};
    }
  } else if (out.scene == "annular") {
    const double Ri = c.number("geometry.R_i"), Ro = c.number("geometry.R_o");
    require(std::isfinite(Ri) && Ri > 0.0, fmt::format("geometry.R_i = {}: must be positive (m)", Ri));
    require(std::isfinite(Ro) && Ro > Ri, fmt::format("geometry.R_o = {}: must exceed R_i = {} (m)", Ro, Ri));
    s.geometry = Geometry::axisymmetric;
    s.x_axis.lo = Ri;
    s.x_axis.hi = Ro;
    out.coordinate = "r";
    out.w_name = "omega";
    out.w_unit = "rad/s";
    w_hi = {VelocityBC::velocity, 0.0};
    out.drive_side = 0;
    if (drive == "speed") {
      const double w = c.number("drive.inner_speed");
      require(std::isfinite(w) && w != 0.0, fmt::format("drive.inner_speed = {}: must be non-zero (rad/s)", w));
      require(std::isnan(c.number("drive.inner_torque")), "drive.inner_torque is set but drive.kind = \"speed\"");
      w_lo = {VelocityBC::velocity, w};
    } else {
      const double T = c.number("drive.inner_torque");
      require(std::isfinite(T) && T != 0.0,
              fmt::format("drive.inner_torque = {}: set a non-zero torque per unit height in N m/m for drive.kind = \"torque\"", T));
      require(!c.user_set("drive.inner_speed") || std::isnan(c.number("drive.inner_speed")),
              "drive.inner_speed is set but drive.kind = \"torque\" (remove it or set it to nan)");
      w_lo = {VelocityBC::traction, T / (2.0 * std::numbers::pi * Ri * Ri)};
    }
  } else if (out.scene == "chute") {
    const double H = c.number("geometry.H"), th = c.number("geometry.theta_deg");
    require(std::isfinite(H) && H > 0.0, fmt::format("geometry.H = {}: must be positive (m)", H));
    require(std::isfinite(th) && th > 0.0 && th < 90.0, fmt::format("geometry.theta_deg = {}: must lie in (0, 90)", th));
    const double theta = th * std::numbers::pi / 180.0;
    const double G = c.number("gravity.G");
    require(std::isfinite(G) && G > 0.0, fmt::format("gravity.G = {}: a chute needs gravity > 0", G));
    require(m.drho > 0.0, "material.drho = 0: a chute flows under its weight, which needs drho > 0");
    s.geometry = Geometry::planar;
    s.x_axis.lo = 0.0;
    s.x_axis.hi = H;
    out.coordinate = "y";
    out.w_name = "v_x";
    out.w_unit = "m/s";
    G_n = G * std::cos(theta);
    body = m.phi * m.drho * G * std::sin(theta);
    w_lo = {VelocityBC::velocity, 0.0};
    w_hi = {VelocityBC::free, 0.0};
    out.drive_side = 0;
  } else {
    throw InputError("case.scene = \"" + out.scene + "\": unknown scene");
  }
  s.g_bc.x_lo[0] = fluidity_bc(c, "fluidity.bc_lo", "fluidity.g_lo");
  s.g_bc.x_hi[0] = fluidity_bc(c, "fluidity.bc_hi", "fluidity.g_hi");

  // pressure and body force at the cell centres; depth is measured from the high end
  const Axis axis(s.x_axis);
  s.P.resize(n);
  for (int i = 0; i < n; ++i) s.P[i] = P_top + m.phi * m.drho * G_n * (s.x_axis.hi - axis.centres()[i]);
  if (body != 0.0) s.body_force.assign(n, body);
  if (c.is_auto("pressure.P_min")) c.resolve("pressure.P_min", 0.5 * m.phi * m.drho * G_n * m.d);
  s.P_min = c.number("pressure.P_min");
  require(std::isfinite(s.P_min) && s.P_min >= 0.0, fmt::format("pressure.P_min = {}: must be >= 0 Pa", s.P_min));
  require(P_top > 0.0 || G_n > 0.0,
          "pressure is zero everywhere: set pressure.P_top > 0 (or pressure.gravity = true with drho > 0)");
  out.P_drive_wall = out.drive_side == 1 ? P_top : P_top + m.phi * m.drho * G_n * (s.x_axis.hi - s.x_axis.lo);

  // scales from the local solution
  LocalSolution loc = local_solution(s);
  double gmax = 0.0, wmax = 0.0;
  for (int i = 0; i < n; ++i) {
    gmax = std::max(gmax, loc.g[i]);
    wmax = std::max(wmax, std::abs(loc.w[i]));
  }
  double Pmax = 0.0;
  for (double P : s.P) Pmax = std::max(Pmax, P);
  if (!(gmax > 0.0)) gmax = rheology::g_loc(m, 1.5 * m.mu_s, std::max(Pmax, s.P_min));  // sub-yield drive
  out.g_nominal = gmax;
  const double width = s.x_axis.hi - s.x_axis.lo;
  double w_drive = w_lo.kind == VelocityBC::velocity && w_lo.value != 0.0 ? std::abs(w_lo.value)
                   : w_hi.kind == VelocityBC::velocity && w_hi.value != 0.0 ? std::abs(w_hi.value)
                                                                                 : 0.0;
  if (w_drive == 0.0) w_drive = wmax > 0.0 ? wmax : gmax * m.mu_s * width * (s.geometry == Geometry::axisymmetric ? 1.0 / s.x_axis.lo : 1.0);
  out.w_wall_nominal = w_drive;
  s.w_scale = w_drive;

  // initial state
  std::string kind = c.str("initial.kind");
  if (kind == "auto") kind = c.str("case.mode") == "steady" ? "estimate" : "uniform";
  if (c.is_auto("initial.g")) c.resolve("initial.g", 1e-3 * out.g_nominal);
  const double g_init = c.number("initial.g");
  require(std::isfinite(g_init) && g_init > 0.0, fmt::format("initial.g = {}: must be positive (1/s)", g_init));
  // velocities consistent with the fluidity, so that mu = tau/P from the start
  const AntiPlaneModel model(s);
  auto state = [&](const std::vector<double>& g) {
    std::vector<double> y(2 * n);
    for (int i = 0; i < n; ++i) y[AntiPlaneModel::iu(i)] = std::log(g[i]);
    model.solve_momentum(y.data());
    return y;
  };
  out.y_estimate = state(creep_estimate(s, loc, out.g_nominal));
  out.y0 = kind == "uniform" ? state(std::vector<double>(n, g_init)) : out.y_estimate;
  out.initial_desc = kind == "uniform" ? fmt::format("uniform g = {:.3g} 1/s", g_init) : "estimate";

  // probes
  out.probes = c.list("output.probes");
  if (out.probes.empty()) out.probes = {s.x_axis.lo + 0.25 * width, s.x_axis.lo + 0.5 * width, s.x_axis.lo + 0.75 * width};
  for (double x : out.probes)
    require(x >= s.x_axis.lo && x <= s.x_axis.hi,
            fmt::format("output.probes: {} m lies outside the domain [{}, {}] m", x, s.x_axis.lo, s.x_axis.hi));
  return out;
}

}  // namespace ngf
