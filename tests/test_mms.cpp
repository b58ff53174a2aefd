// Method of manufactured solutions for the anti-plane NGF discretisation (AntiPlaneModel):
// observed second-order convergence of BOTH fields, velocity w and fluidity g, in planar and
// axisymmetric geometry, for the dynamic steady system and for the reduced one.
//
// Manufactured fields, with s = (x - lo)/L in [0, 1], L = hi - lo (x = y planar, x = r axisym.):
//   w(x) = V (s + c sin(pi s))                       (planar: velocity; V > 0)
//   w(x) = -V + V (s + c sin(pi s))                  (axisym.: angular velocity omega; V < 0, so
//                                                     omega(R_i) = -V > 0 and omega(R_o) = 0)
//          monotone because |c| pi < 1, so |dw/dx| > 0 has no kink
//   g(x) = g0 (1 + a cos(k pi s + phi)) exp(e s)     (> 0: |a| < 1)
//   P(x) = P0 (1 + p s)                              (P_min = 0: the floor is inactive)
// Derivatives are written by hand (no finite differences for the sources).
//
// Equations (model.md section 2), metric m = 1 (planar) or r (axisym.), gdot = m |w'|,
// mu = gdot/g, I = gdot sqrt(rho d^2 / P):
//   momentum:  d/dx( a(x) (P/g) w' ) + f = 0,  a = 1 (planar) or r^3 (axisym., plain d/dr)
//   dynamic:   0 = A^2 d^2 lap(g) - mu_s g + gdot - b I^alpha g + S
//   reduced:   0 = A^2 d^2 lap(g) - (mu_s - mu) g + S                 mu <= mu_s
//              0 = A^2 d^2 lap(g) - alpha (mu - mu_s)(g - g_loc) + S  mu >  mu_s
//   lap(g) = g'' (planar) or g'' + g'/r (axisym.),
//   g_loc = sqrt(P/(rho d^2)) (1/mu) ((mu - mu_s)/b)^(1/alpha).
// f goes into spec.body_force (the discrete momentum row is [sum of face fluxes + f dx] / sum of
// coefficients) and S into spec.g_source (the code subtracts S/g from the fluidity row, whose
// steady part is -A^2 d^2 lap(g)/g + local terms, i.e. the equations above divided by -g).
//
// Boundary conditions: Dirichlet velocity with the exact wall values at both ends; for g either
// the exact wall value (FluidityBC::dirichlet) or zero flux where g'(wall) = 0 (the cases use
// both kinds, on both sides).
//
// Each case is solved on n = 40, 80, 160, 320 cells by kinsol_solve from the exact fields
// sampled at the centres, slightly perturbed. Errors are max-norms over the cell centres,
// relative to max |w_ex| and max g_ex. Asserted: convergence, observed order p > 1.8 for both
// fields on the two finest pairs, finest errors < 1e-3 (so a solver landing on another state
// fails), and, as a check of the sign conventions of the sources, that the residual of the
// exact state falls with the grid.
//
// The crossing cases have mu > mu_s in part of the domain and mu < mu_s in the rest. In the
// reduced form the local term has a kink (a jump of d/dmu) at mu = mu_s; the kink sits at a
// point where the fields are smooth and the local term is Lipschitz in mu, so it does not
// limit the order here (see the printed tables).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "ngf/mesh/grid.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/physics/rheology.hpp"
#include "ngf/solvers/kinsol_driver.hpp"

using namespace ngf;

namespace {

constexpr double pi = std::numbers::pi;

// One manufactured problem.
struct MmsCase {
  std::string name;
  Geometry geometry = Geometry::planar;
  Form form = Form::dynamic;
  double alpha = 0.37;
  double lo = 0.0, hi = 0.02;               // domain (m)
  double V = 1e-3, c = 0.25;                // w = W0 + V (s + c sin(pi s))
  double g0 = 1.0, a = 0.5, k = 1.0, phi = 0.0, e = 0.0;  // g = g0 (1 + a cos(k pi s + phi)) e^(e s)
  double P0 = 50.0, p = 0.5;                // P = P0 (1 + p s)
  FluidityBC::Kind g_lo = FluidityBC::zero_flux, g_hi = FluidityBC::zero_flux;
  bool stretched = false;                   // Cluster::both, beta = 2
  enum Regime { crossing, above } regime = crossing;  // where mu lies relative to mu_s
};

std::ostream& operator<<(std::ostream& os, const MmsCase& c) { return os << c.name; }

bool axi(const MmsCase& c) { return c.geometry == Geometry::axisymmetric; }

// Exact fields and their derivatives with respect to x at one point.
struct Exact {
  double w, wx, wxx;
  double g, gx, gxx;
  double P, Px;
};

Exact exact(const MmsCase& c, double x) {
  const double L = c.hi - c.lo;
  const double s = (x - c.lo) / L;
  Exact E{};
  const double W0 = axi(c) ? -c.V : 0.0;  // axisym.: w(R_i) = -V > 0, w(R_o) = 0
  E.w = W0 + c.V * (s + c.c * std::sin(pi * s));
  E.wx = c.V / L * (1.0 + c.c * pi * std::cos(pi * s));
  E.wxx = -c.V * c.c * pi * pi / (L * L) * std::sin(pi * s);
  const double th = c.k * pi * s + c.phi;
  const double C = 1.0 + c.a * std::cos(th);
  const double Cs = -c.a * c.k * pi * std::sin(th);
  const double Css = -c.a * (c.k * pi) * (c.k * pi) * std::cos(th);
  const double X = std::exp(c.e * s);
  E.g = c.g0 * C * X;
  E.gx = c.g0 * X * (Cs + c.e * C) / L;
  E.gxx = c.g0 * X * (Css + 2.0 * c.e * Cs + c.e * c.e * C) / (L * L);
  E.P = c.P0 * (1.0 + c.p * s);
  E.Px = c.P0 * c.p / L;
  return E;
}

Material material(const MmsCase& c) {
  Material m;  // hydrogel defaults
  m.alpha = c.alpha;
  return m;
}

// Pointwise derived quantities of the exact fields.
struct Derived {
  double gdot, mu, I, lap, g_loc;
};

Derived derived(const MmsCase& c, const Material& m, double x, const Exact& E) {
  Derived D{};
  const double metric = axi(c) ? x : 1.0;
  D.gdot = metric * std::abs(E.wx);
  D.mu = D.gdot / E.g;
  D.I = D.gdot * std::sqrt(m.rho * m.d * m.d / E.P);
  D.lap = E.gxx + (axi(c) ? E.gx / x : 0.0);
  // g_loc written out from model.md (independent of ngf::rheology)
  D.g_loc = D.mu > m.mu_s ? std::sqrt(E.P / (m.rho * m.d * m.d)) / D.mu *
                                std::pow((D.mu - m.mu_s) / m.b, 1.0 / m.alpha)
                          : 0.0;
  return D;
}

// Momentum source f = -d/dx( a (P/g) w' ).
double momentum_source(const MmsCase& c, double x, const Exact& E) {
  const double a = axi(c) ? x * x * x : 1.0;
  const double ax = axi(c) ? 3.0 * x * x : 0.0;
  const double K = E.P / E.g;
  const double Kx = E.Px / E.g - E.P * E.gx / (E.g * E.g);
  return -(ax * K * E.wx + a * Kx * E.wx + a * K * E.wxx);
}

// Fluidity source S (1/s) such that the exact fields satisfy the steady equation.
double fluidity_source(const MmsCase& c, const Material& m, double x, const Exact& E) {
  const Derived D = derived(c, m, x, E);
  const double A2d2 = m.A * m.A * m.d * m.d;
  if (c.form == Form::dynamic)
    return -(A2d2 * D.lap - m.mu_s * E.g + D.gdot - m.b * std::pow(D.I, m.alpha) * E.g);
  if (D.mu <= m.mu_s) return -(A2d2 * D.lap - (m.mu_s - D.mu) * E.g);
  return -(A2d2 * D.lap - m.alpha * (D.mu - m.mu_s) * (E.g - D.g_loc));
}

AxisSpec axis_spec(const MmsCase& c, int n) {
  AxisSpec a;
  a.lo = c.lo;
  a.hi = c.hi;
  a.n = n;
  if (c.stretched) {
    a.cluster = Cluster::both;
    a.beta = 2.0;
  }
  return a;
}

AntiPlaneSpec make_spec(const MmsCase& c, int n) {
  AntiPlaneSpec spec;
  spec.geometry = c.geometry;
  spec.axis = axis_spec(c, n);
  spec.material = material(c);
  spec.form = c.form;
  spec.P_min = 0.0;
  spec.mu_eps = 1e-12;
  spec.w_scale = std::abs(c.V);
  const Axis axis(spec.axis);
  for (double x : axis.centres()) {
    const Exact E = exact(c, x);
    spec.P.push_back(E.P);
    spec.body_force.push_back(momentum_source(c, x, E));
    spec.g_source.push_back(fluidity_source(c, spec.material, x, E));
  }
  const Exact Elo = exact(c, c.lo), Ehi = exact(c, c.hi);
  spec.w_lo = {VelocityBC::velocity, Elo.w};
  spec.w_hi = {VelocityBC::velocity, Ehi.w};
  spec.g_lo = {c.g_lo, c.g_lo == FluidityBC::dirichlet ? Elo.g : 0.0};
  spec.g_hi = {c.g_hi, c.g_hi == FluidityBC::dirichlet ? Ehi.g : 0.0};
  return spec;
}

// Exact state at the centres; `perturb` adds w (1 + 0.001 sin) and ln g + 0.01 sin.
std::vector<double> exact_state(const MmsCase& c, const AntiPlaneModel& model, bool perturb) {
  const auto& xc = model.axis().centres();
  std::vector<double> y(model.size());
  for (int i = 0; i < model.n(); ++i) {
    const Exact E = exact(c, xc[i]);
    const double t = perturb ? std::sin(2.0 * pi * (xc[i] - c.lo) / (c.hi - c.lo) + 0.3) : 0.0;
    y[AntiPlaneModel::iw(i)] = E.w * (1.0 + 0.001 * t);
    y[AntiPlaneModel::iu(i)] = std::log(E.g) + 0.01 * t;
  }
  return y;
}

// Max-norms of the residual of the exact state over the momentum rows and over the fluidity
// rows of the interior cells (the boundary cells of a cell-centred scheme carry an O(h) or O(1)
// truncation error that does not spoil the global second order).
struct ExactResidual {
  double w = 0.0, g = 0.0;
};

ExactResidual exact_residual(const MmsCase& c, const AntiPlaneModel& model) {
  const std::vector<double> y = exact_state(c, model, false);
  std::vector<double> F(model.size());
  EXPECT_EQ(model.residual(0.0, y.data(), nullptr, F.data()), 0);
  ExactResidual r;
  for (int i = 0; i < model.n(); ++i) {
    r.w = std::max(r.w, std::abs(F[AntiPlaneModel::iw(i)]) / std::abs(c.V));
    if (i > 0 && i + 1 < model.n()) r.g = std::max(r.g, std::abs(F[AntiPlaneModel::iu(i)]));
  }
  return r;
}

struct Level {
  int n = 0;
  double err_w = 0.0, err_g = 0.0;
  double res_w = 0.0, res_g = 0.0;  // residual of the exact state
  long newton = 0;
  bool converged = false;
};

Level solve_level(const MmsCase& c, int n) {
  const AntiPlaneModel model(make_spec(c, n));
  Level L;
  L.n = n;
  const ExactResidual r = exact_residual(c, model);
  L.res_w = r.w;
  L.res_g = r.g;
  KinsolOptions opt;
  const KinsolResult res = kinsol_solve(model, exact_state(c, model, true), opt);
  L.converged = res.converged;
  L.newton = res.stats.newton_iters;
  const Fields f = model.fields(res.y.data());
  const auto& xc = model.axis().centres();
  double wmax = 0.0, gmax = 0.0;
  for (int i = 0; i < n; ++i) {
    const Exact E = exact(c, xc[i]);
    wmax = std::max(wmax, std::abs(E.w));
    gmax = std::max(gmax, E.g);
    L.err_w = std::max(L.err_w, std::abs(f.w[i] - E.w));
    L.err_g = std::max(L.err_g, std::abs(f.g[i] - E.g));
  }
  L.err_w /= wmax;
  L.err_g /= gmax;
  return L;
}

double order(double coarse, double fine) { return std::log2(coarse / fine); }

// ---------------------------------------------------------------------------------------------
// The cases. Parameters give g ~ 0.1 to 3 1/s, P ~ 30 to 75 Pa, A d ~ 1e-3 m against domains of
// 0.02 m (planar) and 0.04 m (annulus), and keep g within about a decade of g_loc where mu > mu_s,
// so that the non-local, yield, rate and source terms are all of comparable size.

MmsCase planar_crossing(Form form) {
  MmsCase c;
  c.geometry = Geometry::planar;
  c.form = form;
  c.lo = 0.0;
  c.hi = 0.02;
  c.V = 6e-4;  // mu in [0.064, 0.18]
  c.c = 0.25;
  c.g0 = 0.2;
  c.a = 0.5;
  c.k = 1.0;  // g' = 0 at both walls: zero flux
  c.P0 = 50.0;
  c.p = 0.5;
  c.g_lo = c.g_hi = FluidityBC::zero_flux;
  c.regime = MmsCase::crossing;
  return c;
}

MmsCase axi_crossing(Form form) {
  MmsCase c;
  c.geometry = Geometry::axisymmetric;
  c.form = form;
  c.lo = 0.02;
  c.hi = 0.06;
  c.V = -0.2;  // omega from 0.2 rad/s to 0; mu in [0.074, 0.20]
  c.c = 0.25;
  c.g0 = 1.0;
  c.a = 0.2;
  c.k = 0.75;  // g' = 0 at R_i only; g'' != 0 at R_o (stresses the Dirichlet wall treatment)
  c.P0 = 50.0;
  c.p = 0.5;
  c.g_lo = FluidityBC::zero_flux;
  c.g_hi = FluidityBC::dirichlet;
  c.regime = MmsCase::crossing;
  return c;
}

MmsCase stretched(MmsCase c) {
  c.name += "_stretched";
  c.stretched = true;
  return c;
}

std::vector<MmsCase> all_cases() {
  std::vector<MmsCase> v;
  {  // planar dynamic, crossing, zero flux on both walls
    MmsCase c = planar_crossing(Form::dynamic);
    c.name = "planar_dynamic_crossing_zeroflux";
    v.push_back(c);
    v.push_back(stretched(c));
  }
  {  // planar dynamic, alpha = 1, crossing, Dirichlet g on both walls
    MmsCase c;
    c.name = "planar_dynamic_alpha1_crossing_dirichlet";
    c.geometry = Geometry::planar;
    c.form = Form::dynamic;
    c.alpha = 1.0;
    c.lo = 0.0;
    c.hi = 0.02;
    c.V = 2.5e-3;  // mu in [0.063, 0.13]
    c.c = 0.2;
    c.g0 = 2.0;
    c.a = 0.3;
    c.k = 1.5;
    c.e = -1.0;
    c.P0 = 30.0;
    c.p = 1.0;
    c.g_lo = c.g_hi = FluidityBC::dirichlet;
    c.regime = MmsCase::crossing;
    v.push_back(c);
  }
  {  // axisymmetric dynamic, crossing, zero flux at R_i, Dirichlet at R_o
    MmsCase c = axi_crossing(Form::dynamic);
    c.name = "axi_dynamic_crossing_zeroflux_dirichlet";
    v.push_back(c);
    v.push_back(stretched(c));
  }
  {  // axisymmetric dynamic, above yield, Dirichlet at R_i, zero flux at R_o
    MmsCase c;
    c.name = "axi_dynamic_above_dirichlet_zeroflux";
    c.geometry = Geometry::axisymmetric;
    c.form = Form::dynamic;
    c.lo = 0.02;
    c.hi = 0.06;
    c.V = -0.2;
    c.c = 0.16;  // r |omega'| nearly uniform: mu in [0.11, 0.18]
    c.g0 = 1.0;
    c.a = 0.2;
    c.k = 0.75;
    c.phi = -0.75 * pi;  // g = g0 (1 + a cos(0.75 pi (s - 1))): g' = 0 at R_o only, g''(R_i) != 0
    c.P0 = 50.0;
    c.p = 0.5;
    c.g_lo = FluidityBC::dirichlet;
    c.g_hi = FluidityBC::zero_flux;
    c.regime = MmsCase::above;
    v.push_back(c);
  }
  {  // planar reduced, above yield everywhere, Dirichlet g on both walls
    MmsCase c;
    c.name = "planar_reduced_above_dirichlet";
    c.geometry = Geometry::planar;
    c.form = Form::reduced;
    c.lo = 0.0;
    c.hi = 0.02;
    c.V = 3e-3;  // mu in [0.13, 0.17]
    c.c = 0.1;
    c.g0 = 1.0;
    c.a = 0.2;
    c.k = 1.0;
    c.e = -0.3;
    c.P0 = 50.0;
    c.p = 0.5;
    c.g_lo = c.g_hi = FluidityBC::dirichlet;
    c.regime = MmsCase::above;
    v.push_back(c);
    v.push_back(stretched(c));
  }
  {  // planar reduced, crossing mu_s (kink of the reduced local term), zero flux
    MmsCase c = planar_crossing(Form::reduced);
    c.name = "planar_reduced_crossing_zeroflux";
    v.push_back(c);
  }
  {  // axisymmetric reduced, above yield, zero flux at R_i, Dirichlet at R_o
    MmsCase c;
    c.name = "axi_reduced_above_zeroflux_dirichlet";
    c.geometry = Geometry::axisymmetric;
    c.form = Form::reduced;
    c.lo = 0.02;
    c.hi = 0.06;
    c.V = -0.2;
    c.c = 0.16;  // mu in [0.125, 0.18]
    c.g0 = 1.0;
    c.a = 0.2;
    c.k = 0.5;
    c.P0 = 50.0;
    c.p = 0.5;
    c.g_lo = FluidityBC::zero_flux;
    c.g_hi = FluidityBC::dirichlet;
    c.regime = MmsCase::above;
    v.push_back(c);
    v.push_back(stretched(c));
  }
  {  // axisymmetric reduced, crossing mu_s
    MmsCase c = axi_crossing(Form::reduced);
    c.name = "axi_reduced_crossing_zeroflux_dirichlet";
    v.push_back(c);
  }
  return v;
}

class Mms : public ::testing::TestWithParam<MmsCase> {};

TEST_P(Mms, SecondOrderInBothFields) {
  const MmsCase& c = GetParam();
  const Material m = material(c);

  // The case must be what it claims: zero flux only where g' = 0, and mu on the stated sides
  // of mu_s (sampled densely over the domain).
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? c.lo : c.hi;
    const FluidityBC::Kind kind = side == 0 ? c.g_lo : c.g_hi;
    const Exact E = exact(c, x);
    if (kind == FluidityBC::zero_flux) {
      ASSERT_LT(std::abs(E.gx) * (c.hi - c.lo), 1e-12 * E.g) << "zero-flux wall with g' != 0";
    }
  }
  double mu_min = 1e300, mu_max = 0.0, wx_min = 1e300;
  for (int j = 0; j <= 2000; ++j) {
    const double x = c.lo + (c.hi - c.lo) * j / 2000.0;
    const Exact E = exact(c, x);
    ASSERT_GT(E.g, 0.0);
    ASSERT_GT(E.P, 0.0);
    const Derived D = derived(c, m, x, E);
    mu_min = std::min(mu_min, D.mu);
    mu_max = std::max(mu_max, D.mu);
    wx_min = std::min(wx_min, std::abs(E.wx));
  }
  ASSERT_GT(wx_min, 0.0) << "w must be strictly monotone";
  if (c.regime == MmsCase::crossing) {
    ASSERT_LT(mu_min, m.mu_s - 0.02);
    ASSERT_GT(mu_max, m.mu_s + 0.02);
  } else {
    ASSERT_GT(mu_min, m.mu_s + 0.01);
  }

  std::vector<Level> levels;
  for (int n : {40, 80, 160, 320}) levels.push_back(solve_level(c, n));

  std::ostringstream table;
  char buf[256];
  std::snprintf(buf, sizeof buf, "MMS %s: mu in [%.3f, %.3f], mu_s = %.2f, alpha = %.2f\n",
                c.name.c_str(), mu_min, mu_max, m.mu_s, m.alpha);
  table << buf;
  table << "     n   newton   err_w        p_w     err_g        p_g     res_w(exact) res_g(exact)\n";
  for (std::size_t l = 0; l < levels.size(); ++l) {
    const Level& L = levels[l];
    if (l == 0) {
      std::snprintf(buf, sizeof buf, "  %4d   %4ld     %.3e    -      %.3e    -       %.3e    %.3e\n",
                    L.n, L.newton, L.err_w, L.err_g, L.res_w, L.res_g);
    } else {
      const Level& C = levels[l - 1];
      std::snprintf(buf, sizeof buf, "  %4d   %4ld     %.3e  %5.2f    %.3e  %5.2f     %.3e    %.3e\n",
                    L.n, L.newton, L.err_w, order(C.err_w, L.err_w), L.err_g, order(C.err_g, L.err_g),
                    L.res_w, L.res_g);
    }
    table << buf;
  }
  std::cout << table.str() << std::flush;

  const std::size_t last = levels.size() - 1;
  RecordProperty("order_w", std::to_string(order(levels[last - 1].err_w, levels[last].err_w)));
  RecordProperty("order_g", std::to_string(order(levels[last - 1].err_g, levels[last].err_g)));
  RecordProperty("err_w_finest", std::to_string(levels[last].err_w));
  RecordProperty("err_g_finest", std::to_string(levels[last].err_g));

  for (const Level& L : levels) EXPECT_TRUE(L.converged) << "n = " << L.n;
  // Sign conventions of the sources: the residual of the exact state must fall with the grid.
  for (std::size_t l = 1; l < levels.size(); ++l) {
    EXPECT_LT(levels[l].res_w, 0.5 * levels[l - 1].res_w) << "n = " << levels[l].n;
    EXPECT_LT(levels[l].res_g, 0.5 * levels[l - 1].res_g) << "n = " << levels[l].n;
  }
  // Observed order on the two finest pairs, both fields.
  for (std::size_t l = last - 1; l <= last; ++l) {
    EXPECT_GT(order(levels[l - 1].err_w, levels[l].err_w), 1.8) << "w, n = " << levels[l].n;
    EXPECT_GT(order(levels[l - 1].err_g, levels[l].err_g), 1.8) << "g, n = " << levels[l].n;
  }
  // The finest errors themselves: a solver converging to another state fails here.
  EXPECT_LT(levels[last].err_w, 1e-3);
  EXPECT_LT(levels[last].err_g, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Cases, Mms, ::testing::ValuesIn(all_cases()),
                         [](const ::testing::TestParamInfo<MmsCase>& info) { return info.param.name; });

}  // namespace
