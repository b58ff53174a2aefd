// Method of manufactured solutions for the anti-plane NGF discretisation (AntiPlaneModel):
// observed second-order convergence of BOTH fields, velocity w and fluidity g, in 1D (a row of
// cells) and 2D, planar and axisymmetric, for the dynamic steady system and the reduced one.
// Sources, spec and the measurement of a level come from tests/support/mms.hpp; equations of
// docs/model.md section 2, metric m = 1 (planar) or r (axisymmetric).
//
// 1D. With s = (x - lo)/L in [0, 1], L = hi - lo (x = y planar, x = r axisym.):
//   w(x) = V (s + c sin(pi s))                       (planar: velocity; V > 0)
//   w(x) = -V + V (s + c sin(pi s))                  (axisym.: angular velocity omega; V < 0, so
//                                                     omega(R_i) = -V > 0 and omega(R_o) = 0)
//          monotone because |c| pi < 1, so |dw/dx| > 0 has no kink
//   g(x) = g0 (1 + a cos(k pi s + phi)) exp(e s)     (> 0: |a| < 1)
//   P(x) = P0 (1 + p s)                              (P_min = 0: the floor is inactive)
// Dirichlet velocity with the exact wall values at both ends (or a free surface at hi, below);
// for g either the exact wall value
// or zero flux where g'(wall) = 0 (the cases use both kinds, on both sides). Each case is solved
// on n = 40, 80, 160, 320 cells from the exact fields, slightly perturbed; asserted: convergence,
// observed order p > 1.8 for both fields on the two finest pairs, finest errors < 1e-3 (so a
// solver landing on another state fails), and, as a check of the sign conventions of the
// sources, that the residual of the exact state falls with the grid.
// The crossing cases have mu > mu_s in part of the domain and mu < mu_s in the rest. In the
// reduced form the local term has a kink (a jump of d/dmu) at mu = mu_s; the kink sits at a
// point where the fields are smooth and the local term is Lipschitz in mu, so it does not
// limit the order here (see the printed tables).
//
// 2D. Smooth exact fields on [x0, x1] x [y0, y1], s = (x - x0)/Lx, t = (y - y0)/Ly:
//   w = W0 + V (s + cw sin(pi s)) + U (t + ew sin(pi t)) + Lam s t     (|grad w| > 0)
//   g = g0 (1 + a cos(kx pi s + px)) (1 + b cos(ky pi t + py)) (1 + e cos(pi s) cos(pi t))
//   P = P0 (1 + p s) (1 + q (1 - t))
// Dirichlet velocity on all four sides (exact value at each face centre); g Dirichlet (exact
// face-centre value) on some sides, zero flux on the others, where the exact d g/dn = 0
// (checked). Solved on 16x12 ... 128x96; asserted: convergence, observed order > 1.8 for both
// fields on the finest pair, small finest errors, and a falling residual of the exact state.
// Cases: axisymmetric dynamic, axisymmetric reduced with mu crossing mu_s, planar dynamic,
// axisymmetric dynamic on a stretched grid (interior clustering in r, low in z), axisymmetric
// dynamic with a free top where P = P0 (1 + p s)(1 - t)(1 + q t) vanishes.
//
// Free surfaces (1D and 2D): a traction-free side where P vanishes, so that the exact flux
// (P/g) w' vanishes there while w' does not (a chute's or a split-bottom cell's free surface).
// 1D: P = P0 (1 - s), linear (the hydrostatic profile), g zero flux there; 2D: P curved in z.
// The errors are max norms over all cells, the cells below the surface included. (Not asserted:
// a 1D P that vanishes with curvature, P0 (1 - s)(1 + 0.8 s), gives g at observed orders 1.4 to
// 1.7 (reduced form, above yield) or 1.97 (dynamic, crossing), the same with exact face
// pressures: the stress ratio at a centre, the mean of its two face fluxes over P_cell, is off by
// tau'' h^2 / (8 P_cell), O(h/k) in the k-th cell below the surface where tau is curved there. No
// scene has such a profile: in the chute tau/P is uniform and P linear, and mu is exact.)
//
// The chute (at the end): the top-cell velocity converges at second order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "ngf/config/config.hpp"
#include "ngf/discretization/interpolation.hpp"
#include "ngf/mesh/grid.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/physics/rheology.hpp"
#include "ngf/sim/simulation.hpp"
#include "support/mms.hpp"

using namespace ngf;
using namespace ngf::test;

namespace {

constexpr double pi = std::numbers::pi;
using FB = FluidityBC;

// =============================================================================================
// 1D
// =============================================================================================

// One manufactured problem.
struct MmsCase {
  std::string name;
  Geometry geometry = Geometry::planar;
  Form form = Form::dynamic;
  double alpha = 0.37;
  double lo = 0.0, hi = 0.02;               // domain (m)
  double V = 1e-3, c = 0.25;                // w = W0 + V (s + c sin(pi s))
  double g0 = 1.0, a = 0.5, k = 1.0, phi = 0.0, e = 0.0;  // g = g0 (1 + a cos(k pi s + phi)) e^(e s)
  double P0 = 50.0, p = 0.5;                // P = P0 (1 + p s), or P0 (1 - s)(1 + p s) with free_hi
  bool free_hi = false;                     // a free surface at hi: traction-free, P = 0 there
  FluidityBC::Kind g_lo = FluidityBC::zero_flux, g_hi = FluidityBC::zero_flux;
  bool stretched = false;                   // Cluster::both, beta = 2
  enum Regime { crossing, above } regime = crossing;  // where mu lies relative to mu_s
};

std::ostream& operator<<(std::ostream& os, const MmsCase& c) { return os << c.name; }

bool axi(const MmsCase& c) { return c.geometry == Geometry::axisymmetric; }

MmsExact exact(const MmsCase& c, double x) {
  const double L = c.hi - c.lo;
  const double s = (x - c.lo) / L;
  MmsExact E;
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
  if (c.free_hi) {
    E.P = c.P0 * (1.0 - s) * (1.0 + c.p * s);
    E.Px = c.P0 * (c.p * (1.0 - s) - (1.0 + c.p * s)) / L;
  } else {
    E.P = c.P0 * (1.0 + c.p * s);
    E.Px = c.P0 * c.p / L;
  }
  return E;
}

Material material(const MmsCase& c) {
  Material m;  // hydrogel defaults
  m.alpha = c.alpha;
  return m;
}

MmsProblem problem(const MmsCase& c, int n) {
  MmsProblem p;
  p.geometry = c.geometry;
  p.form = c.form;
  p.material = material(c);
  p.x_axis = {c.lo, c.hi, n};
  if (c.stretched) {
    p.x_axis.cluster = Cluster::both;
    p.x_axis.beta = 2.0;
  }
  p.exact = [c](double x, double) { return exact(c, x); };
  p.g_kind = {c.g_lo, c.g_hi, FB::zero_flux, FB::zero_flux};
  if (c.free_hi) p.w_kind[static_cast<int>(Boundary::x_hi)] = VelocityBC::free;
  p.V = c.V;
  return p;
}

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

// A free surface at hi: traction-free, g zero flux (g' = 0 there), P vanishing there, linearly
// for p = 0 (the hydrostatic profile of every scene).
MmsCase free_surface(MmsCase c, double p) {
  c.free_hi = true;
  c.p = p;
  c.g_hi = FluidityBC::zero_flux;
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
  {  // planar dynamic, crossing, free surface with P linear in depth (a chute's profile)
    MmsCase c = free_surface(planar_crossing(Form::dynamic), 0.0);
    c.name = "planar_dynamic_crossing_free_linear_P";
    v.push_back(c);
    v.push_back(stretched(c));
  }
  {  // planar reduced, above yield, Dirichlet g at lo, free surface with P linear in depth
    MmsCase c;
    c.name = "planar_reduced_above_free_linear_P";
    c.geometry = Geometry::planar;
    c.form = Form::reduced;
    c.V = 3e-3;  // mu in [0.13, 0.17]
    c.c = 0.1;
    c.g0 = 1.0;
    c.a = 0.2;
    c.k = 1.0;  // g' = 0 at both ends
    c.P0 = 50.0;
    c.g_lo = FluidityBC::dirichlet;
    c.regime = MmsCase::above;
    v.push_back(free_surface(c, 0.0));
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
    const MmsExact E = exact(c, x);
    if (kind == FluidityBC::zero_flux) {
      ASSERT_LT(std::abs(E.gx) * (c.hi - c.lo), 1e-12 * E.g) << "zero-flux wall with g' != 0";
    }
  }
  // a free surface: the exact flux (P/g) w' vanishes there because P does
  if (c.free_hi) {
    ASSERT_LT(std::abs(exact(c, c.hi).P), 1e-12 * c.P0) << "free surface with P != 0";
  }
  double mu_min = 1e300, mu_max = 0.0, wx_min = 1e300;
  for (int j = 0; j <= 2000; ++j) {
    const double x = c.lo + (c.hi - c.lo) * j / 2000.0;
    const MmsExact E = exact(c, x);
    ASSERT_GT(E.g, 0.0);
    if (!(c.free_hi && j == 2000)) {
      ASSERT_GT(E.P, 0.0);
    }
    const MmsDerived D = mms_derived(c.geometry, m, x, E);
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

  std::vector<MmsLevel> levels;
  for (int n : {40, 80, 160, 320}) {
    levels.push_back(mms_level(problem(c, n)));
    EXPECT_EQ(levels.back().ny, 1);
  }
  char title[256];
  std::snprintf(title, sizeof title, "MMS %s: mu in [%.3f, %.3f], mu_s = %.2f, alpha = %.2f", c.name.c_str(), mu_min,
                mu_max, m.mu_s, m.alpha);
  std::cout << mms_table(title, levels) << std::flush;

  const std::size_t last = levels.size() - 1;
  auto p_w = [&](std::size_t l) { return mms_order(levels[l - 1], levels[l], levels[l - 1].err_w, levels[l].err_w); };
  auto p_g = [&](std::size_t l) { return mms_order(levels[l - 1], levels[l], levels[l - 1].err_g, levels[l].err_g); };
  RecordProperty("order_w", std::to_string(p_w(last)));
  RecordProperty("order_g", std::to_string(p_g(last)));
  RecordProperty("err_w_finest", std::to_string(levels[last].err_w));
  RecordProperty("err_g_finest", std::to_string(levels[last].err_g));

  for (const MmsLevel& L : levels) EXPECT_TRUE(L.converged) << "n = " << L.nx;
  // Sign conventions of the sources: the residual of the exact state must fall with the grid.
  for (std::size_t l = 1; l < levels.size(); ++l) {
    EXPECT_LT(levels[l].res_w, 0.5 * levels[l - 1].res_w) << "n = " << levels[l].nx;
    EXPECT_LT(levels[l].res_g, 0.5 * levels[l - 1].res_g) << "n = " << levels[l].nx;
  }
  // Observed order on the two finest pairs, both fields.
  for (std::size_t l = last - 1; l <= last; ++l) {
    EXPECT_GT(p_w(l), 1.8) << "w, n = " << levels[l].nx;
    EXPECT_GT(p_g(l), 1.8) << "g, n = " << levels[l].nx;
  }
  // The finest errors themselves: a solver converging to another state fails here.
  EXPECT_LT(levels[last].err_w, 1e-3);
  EXPECT_LT(levels[last].err_g, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Cases, Mms, ::testing::ValuesIn(all_cases()),
                         [](const ::testing::TestParamInfo<MmsCase>& info) { return info.param.name; });

// =============================================================================================
// 2D
// =============================================================================================

struct MmsCase2D {
  std::string name;
  Geometry geometry = Geometry::axisymmetric;
  Form form = Form::dynamic;
  double x0 = 0.02, x1 = 0.05, y0 = 0.0, y1 = 0.02;  // domain (m)
  // w = W0 + V (s + cw sin(pi s)) + U (t + ew sin(pi t)) + Lam s t
  double W0 = 0.2, V = -0.15, cw = 0.2, U = 0.03, ew = 0.2, Lam = 0.01;
  // g = g0 (1 + a cos(kx pi s + px)) (1 + b cos(ky pi t + py)) (1 + e cos(pi s) cos(pi t))
  double g0 = 1.2, a = 0.2, kx = 0.75, px = 0.0, b = 0.2, ky = 0.5, py = 0.0, e = 0.1;
  // P = P0 (1 + p s) (1 + q (1 - t)), or P0 (1 + p s) (1 - t) (1 + q t) with a free top
  double P0 = 40.0, p = 0.5, q = 0.5;
  bool free_top = false;  // y_hi traction-free, P = 0 there (the split-bottom cell's free surface)
  FB::Kind g_xlo = FB::zero_flux, g_xhi = FB::dirichlet, g_ylo = FB::zero_flux, g_yhi = FB::dirichlet;
  bool stretched = false;
  bool crossing = false;  // mu must lie on both sides of mu_s (asserted)
  std::vector<int> levels{16, 32, 64, 128};  // nx; ny = 3 nx / 4
};

std::ostream& operator<<(std::ostream& os, const MmsCase2D& c) { return os << c.name; }

MmsExact exact(const MmsCase2D& c, double x, double y) {
  const double Lx = c.x1 - c.x0, Ly = c.y1 - c.y0;
  const double s = (x - c.x0) / Lx, t = (y - c.y0) / Ly;
  MmsExact E;
  // velocity
  E.w = c.W0 + c.V * (s + c.cw * std::sin(pi * s)) + c.U * (t + c.ew * std::sin(pi * t)) + c.Lam * s * t;
  const double ws = c.V * (1.0 + c.cw * pi * std::cos(pi * s)) + c.Lam * t;
  const double wt = c.U * (1.0 + c.ew * pi * std::cos(pi * t)) + c.Lam * s;
  const double wss = -c.V * c.cw * pi * pi * std::sin(pi * s);
  const double wtt = -c.U * c.ew * pi * pi * std::sin(pi * t);
  E.wx = ws / Lx;
  E.wy = wt / Ly;
  E.wxx = wss / (Lx * Lx);
  E.wyy = wtt / (Ly * Ly);
  // fluidity g = g0 A(s) B(t) C(s, t)
  const double thx = c.kx * pi * s + c.px, thy = c.ky * pi * t + c.py;
  const double A = 1.0 + c.a * std::cos(thx);
  const double As = -c.a * c.kx * pi * std::sin(thx);
  const double Ass = -c.a * (c.kx * pi) * (c.kx * pi) * std::cos(thx);
  const double B = 1.0 + c.b * std::cos(thy);
  const double Bt = -c.b * c.ky * pi * std::sin(thy);
  const double Btt = -c.b * (c.ky * pi) * (c.ky * pi) * std::cos(thy);
  const double cs = std::cos(pi * s), ss = std::sin(pi * s), ct = std::cos(pi * t), st = std::sin(pi * t);
  const double C = 1.0 + c.e * cs * ct;
  const double Cs = -c.e * pi * ss * ct;
  const double Ct = -c.e * pi * cs * st;
  const double Css = -c.e * pi * pi * cs * ct;
  const double Ctt = Css;
  E.g = c.g0 * A * B * C;
  E.gx = c.g0 * B * (As * C + A * Cs) / Lx;
  E.gy = c.g0 * A * (Bt * C + B * Ct) / Ly;
  E.gxx = c.g0 * B * (Ass * C + 2.0 * As * Cs + A * Css) / (Lx * Lx);
  E.gyy = c.g0 * A * (Btt * C + 2.0 * Bt * Ct + B * Ctt) / (Ly * Ly);
  // pressure
  const double T = c.free_top ? (1.0 - t) * (1.0 + c.q * t) : 1.0 + c.q * (1.0 - t);
  const double Tt = c.free_top ? c.q * (1.0 - t) - (1.0 + c.q * t) : -c.q;
  E.P = c.P0 * (1.0 + c.p * s) * T;
  E.Px = c.P0 * c.p * T / Lx;
  E.Py = c.P0 * (1.0 + c.p * s) * Tt / Ly;
  return E;
}

MmsProblem problem(const MmsCase2D& c, int nx) {
  MmsProblem p;
  p.geometry = c.geometry;
  p.form = c.form;
  p.material = Material{};
  p.x_axis = {c.x0, c.x1, nx};
  p.y_axis = AxisSpec{c.y0, c.y1, 3 * nx / 4};
  if (c.stretched) {
    p.x_axis.cluster = Cluster::interior;
    p.x_axis.beta = 2.5;
    p.x_axis.center = c.x0 + 0.4 * (c.x1 - c.x0);
    p.y_axis->cluster = Cluster::low;
    p.y_axis->beta = 1.5;
  }
  p.exact = [c](double x, double y) { return exact(c, x, y); };
  p.g_kind = {c.g_xlo, c.g_xhi, c.g_ylo, c.g_yhi};
  if (c.free_top) p.w_kind[static_cast<int>(Boundary::y_hi)] = VelocityBC::free;
  p.V = c.V;
  return p;
}

std::vector<MmsCase2D> mms_cases() {
  std::vector<MmsCase2D> v;
  {  // axisymmetric dynamic: g zero flux at r = R_i and z = 0, Dirichlet at R_o and at the top
    MmsCase2D c;
    c.name = "axi_dynamic";
    c.crossing = true;
    v.push_back(c);
  }
  {  // axisymmetric reduced, mu crossing mu_s; Dirichlet g at R_i and the bottom instead
    MmsCase2D c;
    c.name = "axi_reduced_crossing";
    c.form = Form::reduced;
    c.px = -0.75 * pi;  // (1 + a cos(0.75 pi (s - 1))): g_s = 0 at s = 1 only
    c.py = -0.5 * pi;   // (1 + b cos(0.5 pi (t - 1))): g_t = 0 at t = 1 only
    c.g_xlo = FB::dirichlet;
    c.g_xhi = FB::zero_flux;
    c.g_ylo = FB::dirichlet;
    c.g_yhi = FB::zero_flux;
    c.crossing = true;
    v.push_back(c);
  }
  {  // planar dynamic, x in [0, 0.02], y in [0, 0.015]; zero flux on three sides
    MmsCase2D c;
    c.name = "planar_dynamic";
    c.geometry = Geometry::planar;
    c.x0 = 0.0;
    c.x1 = 0.02;
    c.y0 = 0.0;
    c.y1 = 0.015;
    c.W0 = 0.0;
    c.V = 6e-4;
    c.U = 3e-4;
    c.Lam = 1e-4;
    c.g0 = 0.45;
    c.a = 0.4;
    c.kx = 1.0;  // g_s = 0 at both x ends
    c.b = 0.3;
    c.ky = 0.5;
    c.g_xlo = FB::zero_flux;
    c.g_xhi = FB::zero_flux;
    c.g_ylo = FB::zero_flux;
    c.g_yhi = FB::dirichlet;
    c.P0 = 50.0;
    c.crossing = true;
    v.push_back(c);
  }
  {  // axisymmetric dynamic on a stretched grid (interior clustering in r, low in z)
    MmsCase2D c;
    c.name = "axi_dynamic_stretched";
    c.stretched = true;
    c.crossing = true;
    v.push_back(c);
  }
  {  // axisymmetric dynamic with a free top where P vanishes (curved in z), g zero flux there
    MmsCase2D c;
    c.name = "axi_dynamic_free_top";
    c.free_top = true;
    c.py = -0.5 * pi;  // (1 + b cos(0.5 pi (t - 1))): g_t = 0 at t = 1 only
    c.g_ylo = FB::dirichlet;
    c.g_yhi = FB::zero_flux;
    c.crossing = true;
    v.push_back(c);
  }
  return v;
}

class Mms2D : public ::testing::TestWithParam<MmsCase2D> {};

TEST_P(Mms2D, SecondOrderInBothFields) {
  const MmsCase2D& c = GetParam();
  const Material m{};

  // The case must be what it claims: zero flux only where d g/dn = 0; |grad w| > 0; g, P > 0.
  const int K = 200;
  for (int k = 0; k <= K; ++k) {
    const double x = c.x0 + (c.x1 - c.x0) * k / K, y = c.y0 + (c.y1 - c.y0) * k / K;
    const double tol = 1e-12;
    if (c.g_xlo == FB::zero_flux) {
      ASSERT_LT(std::abs(exact(c, c.x0, y).gx) * (c.x1 - c.x0), tol) << "g_x != 0 on x_lo";
    }
    if (c.g_xhi == FB::zero_flux) {
      ASSERT_LT(std::abs(exact(c, c.x1, y).gx) * (c.x1 - c.x0), tol) << "g_x != 0 on x_hi";
    }
    if (c.g_ylo == FB::zero_flux) {
      ASSERT_LT(std::abs(exact(c, x, c.y0).gy) * (c.y1 - c.y0), tol) << "g_y != 0 on y_lo";
    }
    if (c.g_yhi == FB::zero_flux) {
      ASSERT_LT(std::abs(exact(c, x, c.y1).gy) * (c.y1 - c.y0), tol) << "g_y != 0 on y_hi";
    }
    if (c.free_top) {
      ASSERT_LT(std::abs(exact(c, x, c.y1).P), tol * c.P0) << "free top with P != 0";
    }
  }
  double mu_min = 1e300, mu_max = 0.0, grad_min = 1e300, grad_max = 0.0;
  for (int k = 0; k <= K; ++k)
    for (int l = 0; l <= K; ++l) {
      const double x = c.x0 + (c.x1 - c.x0) * k / K, y = c.y0 + (c.y1 - c.y0) * l / K;
      const MmsExact E = exact(c, x, y);
      ASSERT_GT(E.g, 0.0);
      if (!(c.free_top && l == K)) {
        ASSERT_GT(E.P, 0.0);
      }
      const MmsDerived D = mms_derived(c.geometry, m, x, E);
      mu_min = std::min(mu_min, D.mu);
      mu_max = std::max(mu_max, D.mu);
      grad_min = std::min(grad_min, std::hypot(E.wx, E.wy));
      grad_max = std::max(grad_max, std::hypot(E.wx, E.wy));
    }
  ASSERT_GT(grad_min, 0.1 * grad_max) << "|grad w| must stay away from 0";
  if (c.crossing) {
    ASSERT_LT(mu_min, m.mu_s - 0.01);
    ASSERT_GT(mu_max, m.mu_s + 0.01);
  }

  std::vector<MmsLevel> levels;
  for (int nx : c.levels) levels.push_back(mms_level(problem(c, nx)));
  char title[256];
  std::snprintf(title, sizeof title, "MMS 2D %s: mu in [%.3f, %.3f], mu_s = %.2f", c.name.c_str(), mu_min, mu_max, m.mu_s);
  std::cout << mms_table(title, levels) << std::flush;

  const std::size_t last = levels.size() - 1;
  const double pw = mms_order(levels[last - 1], levels[last], levels[last - 1].err_w, levels[last].err_w);
  const double pg = mms_order(levels[last - 1], levels[last], levels[last - 1].err_g, levels[last].err_g);
  RecordProperty("order_w", std::to_string(pw));
  RecordProperty("order_g", std::to_string(pg));
  RecordProperty("err_w_finest", std::to_string(levels[last].err_w));
  RecordProperty("err_g_finest", std::to_string(levels[last].err_g));

  for (const MmsLevel& L : levels) EXPECT_TRUE(L.converged) << "nx = " << L.nx;
  // Sign conventions of the sources: the residual of the exact state falls with the grid.
  for (std::size_t l = 1; l < levels.size(); ++l) {
    EXPECT_LT(levels[l].res_w, 0.7 * levels[l - 1].res_w) << "nx = " << levels[l].nx;
    EXPECT_LT(levels[l].res_g, 0.5 * levels[l - 1].res_g) << "nx = " << levels[l].nx;
  }
  EXPECT_GT(pw, 1.8) << "w, finest pair";
  EXPECT_GT(pg, 1.8) << "g, finest pair";
  // The finest errors themselves: a solver converging to another state fails here.
  EXPECT_LT(levels[last].err_w, 1e-3);
  EXPECT_LT(levels[last].err_g, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Cases, Mms2D, ::testing::ValuesIn(mms_cases()),
                         [](const ::testing::TestParamInfo<MmsCase2D>& info) { return info.param.name; });

}  // namespace

// =============================================================================================
// The chute's free surface
// =============================================================================================

// cases/chute.toml (P_top = 0): P and tau vanish at the free surface, mu = tan(theta) in every
// cell. The velocity of the top cell (and the max norm over all cells) against a reference
// extrapolated (Richardson, order 2) from 12800 and 25600 cells, interpolated linearly to the
// coarse centres (each top centre is a face of both reference grids), relative to the surface
// speed. With centre pressures in the face coefficients this converged at first order (the top
// interior face had 3/4 of its coefficient on every grid); asserted: order >= 1.8 on every pair
// of 400, 800, 1600, 3200 cells, for the top cell and the max norm.
namespace {

struct Profile {
  std::vector<double> y, w;
};

Profile chute_profile(int n) {
  Simulation sim(load_case_file("cases/chute.toml", {fmt::format("grid.n={}", n), "solver.ftol=1e-13"}));
  const RunResult r = sim.run();
  EXPECT_EQ(r.state, EndState::steady) << "n = " << n;
  Profile p;
  p.y = sim.model().x_axis().centres();
  for (int i = 0; i < sim.model().cells(); ++i) p.w.push_back(r.y[AntiPlaneModel::iw(i)]);
  return p;
}

}  // namespace

TEST(ChuteFreeSurface, TopCellVelocityConvergesAtSecondOrder) {
  const Profile r1 = chute_profile(12800), r2 = chute_profile(25600);
  auto reference = [&](double y) { return (4.0 * interpolate(r2.y, r2.w, y) - interpolate(r1.y, r1.w, y)) / 3.0; };
  const double w_surface = reference(r2.y.back());
  ASSERT_GT(w_surface, 0.0);
  std::vector<double> e_top, e_max;
  std::printf("Chute top-cell velocity error (of the surface speed %.6e m/s):\n      n   top cell    order   max norm    order\n",
              w_surface);
  for (int n : {400, 800, 1600, 3200}) {
    const Profile p = chute_profile(n);
    double em = 0.0;
    for (std::size_t i = 0; i < p.y.size(); ++i) em = std::max(em, std::abs(p.w[i] - reference(p.y[i])));
    e_top.push_back(std::abs(p.w.back() - reference(p.y.back())) / w_surface);
    e_max.push_back(em / w_surface);
    const std::size_t l = e_top.size() - 1;
    if (l == 0)
      std::printf("  %5d   %.3e     -      %.3e     -\n", n, e_top[l], e_max[l]);
    else
      std::printf("  %5d   %.3e   %5.2f    %.3e   %5.2f\n", n, e_top[l], std::log2(e_top[l - 1] / e_top[l]), e_max[l],
                  std::log2(e_max[l - 1] / e_max[l]));
  }
  for (std::size_t l = 1; l < e_top.size(); ++l) {
    EXPECT_GE(std::log2(e_top[l - 1] / e_top[l]), 1.8) << "top cell, pair " << l;
    EXPECT_GE(std::log2(e_max[l - 1] / e_max[l]), 1.8) << "max norm, pair " << l;
  }
}
