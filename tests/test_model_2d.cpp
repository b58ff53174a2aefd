// Verification of the 2D anti-plane NGF discretisation (AntiPlaneModel2D), planar (x, y) and
// axisymmetric (r, z). What is verified:
//
// 1. Jacobian. The analytic sparse Jacobian against central finite differences of the residual
//    (dense comparison with a round-off allowance, as in test_jacobian.cpp), at perturbed,
//    non-steady states on 5 x 4 grids stretched in both directions (Cluster::interior about a
//    point in x, Cluster::low in y), for cj = 0 and cj != 0, in cases covering: velocity BCs of
//    different values on all four sides; the split-bottom set-up (free top, ramped bottom);
//    planar traction; axisymmetric traction on a y face; prescribed g on some faces; an active
//    pressure floor; body_force and g_source; the reduced form with mu on both sides of mu_s.
//    Also: every position the Jacobian adds lies in sparsity(), every non-zero finite-difference
//    entry lies in it too, the rows of the pattern are sorted and unique, and the pattern is
//    structurally symmetric.
//
// 2. Manufactured solutions. Smooth exact fields on [x0, x1] x [y0, y1], s = (x - x0)/Lx,
//    t = (y - y0)/Ly:
//      w = W0 + V (s + cw sin(pi s)) + U (t + ew sin(pi t)) + Lam s t     (|grad w| > 0)
//      g = g0 (1 + a cos(kx pi s + px)) (1 + b cos(ky pi t + py)) (1 + e cos(pi s) cos(pi t))
//      P = P0 (1 + p s) (1 + q (1 - t))
//    Sources written by hand (no finite differences), model.md section 2, metric m = r or 1:
//      momentum  f = -[d/dx(a K w_x) + d/dy(a K w_y)],  K = P/g,  a = r^3 (axisym.) or 1
//      dynamic   S = -[A^2 d^2 lap g - mu_s g + gdot - b I^alpha g]
//      reduced   S = -[A^2 d^2 lap g - (mu_s - mu) g]                   (mu <= mu_s)
//                S = -[A^2 d^2 lap g - alpha (mu - mu_s)(g - g_loc)]     (mu >  mu_s)
//    with gdot = m |grad w|, mu = gdot/g, I = gdot sqrt(rho d^2/P), lap = g_xx + g_yy (+ g_x/r).
//    Dirichlet velocity on all four sides (exact value at each face centre); g Dirichlet (exact
//    face-centre value) on some sides, zero flux on the others, where the exact d g/dn = 0
//    (checked). Solved by kinsol_solve from the perturbed exact fields on 16x12 ... 128x96;
//    asserted: convergence, observed order > 1.8 for both fields on the finest pair, small
//    finest errors, and a falling residual of the exact state (sign conventions of the sources).
//    Cases: axisymmetric dynamic, axisymmetric reduced with mu crossing mu_s, planar dynamic,
//    axisymmetric dynamic on a stretched grid (interior clustering in r, low in z).
//
// 3. Torque balance. A split-bottom-like cell (shaft and disk driven, ramp, still ring and outer
//    wall, free top, no sources) solved to ftol = 1e-12 (steady_solve: Newton fails from the
//    first guess, pseudo-transient continuation gets there; then kinsol_solve): the torques applied through all
//    boundary faces (-2 pi Phi on low faces, +2 pi Phi on high faces) sum to zero relative to
//    the driving torque, each part is non-zero, the free top carries none.
//
// 4. (additional) Columns that do not vary in y, with free, zero-flux y sides: the 2D
//    fluidity rows, fields and wall fluxes equal those of the 1D AntiPlaneModel on the x axis at
//    arbitrary (non-steady) states (momentum rows: same sign, the 2D coefficient sum being larger),
//    and the steady 1D solution replicated over the columns is a steady 2D solution; with traction,
//    prescribed g, floor, sources, both forms and both geometries.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <numbers>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ngf/mesh/grid.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/model/antiplane_model_2d.hpp"
#include "ngf/physics/rheology.hpp"
#include "ngf/solvers/kinsol_driver.hpp"

using namespace ngf;

namespace {

constexpr double pi = std::numbers::pi;
using VB = VelocityBC;
using FB = FluidityBC;

// =============================================================================================
// 1. Jacobian against finite differences
// =============================================================================================

// Dense sink that also records every position the Jacobian adds (even with a zero value).
class DenseSink final : public JacobianSink {
 public:
  explicit DenseSink(long n) : n_(n), a_(n * n, 0.0), touched_(n * n, 0) {}
  void add(long r, long c, double v) override {
    ASSERT_GE(r, 0);
    ASSERT_LT(r, n_);
    ASSERT_GE(c, 0);
    ASSERT_LT(c, n_);
    a_[r * n_ + c] += v;
    touched_[r * n_ + c] = 1;
  }
  double operator()(long r, long c) const { return a_[r * n_ + c]; }
  bool touched(long r, long c) const { return touched_[r * n_ + c] != 0; }

 private:
  long n_;
  std::vector<double> a_;
  std::vector<char> touched_;
};

// The sparsity pattern as a dense boolean matrix, after checking its own structure.
std::vector<char> pattern_of(const AntiPlaneModel2D& m) {
  const long N = m.size();
  std::vector<long> rp, cols;
  m.sparsity(rp, cols);
  EXPECT_EQ(static_cast<long>(rp.size()), N + 1);
  EXPECT_EQ(rp.front(), 0);
  EXPECT_EQ(rp.back(), static_cast<long>(cols.size()));
  std::vector<char> in(N * N, 0);
  for (long r = 0; r < N; ++r) {
    EXPECT_LE(rp[r], rp[r + 1]);
    for (long k = rp[r]; k < rp[r + 1]; ++k) {
      EXPECT_GE(cols[k], 0);
      EXPECT_LT(cols[k], N);
      if (k > rp[r]) {
        EXPECT_LT(cols[k - 1], cols[k]) << "row " << r << ": columns not sorted and unique";
      }
      in[r * N + cols[k]] = 1;
    }
    EXPECT_TRUE(in[r * N + r]) << "diagonal missing from the pattern in row " << r;
  }
  for (long r = 0; r < N; ++r)
    for (long c = 0; c < N; ++c)
      EXPECT_EQ(in[r * N + c], in[c * N + r]) << "pattern not structurally symmetric at " << r << "," << c;
  return in;
}

// Max relative error of the analytic Jacobian against central differences (test_jacobian.cpp),
// plus the pattern checks: analytic positions and non-zero finite differences inside sparsity().
double jacobian_error(const AntiPlaneModel2D& m, std::vector<double> y, double cj) {
  const long N = m.size();
  const std::vector<char> in = pattern_of(m);
  std::vector<double> yp(N, 0.0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& v : yp) v = 0.1 * u(rng);
  DenseSink J(N);
  EXPECT_EQ(m.jacobian(0.0, cj, y.data(), yp.data(), J), 0);
  for (long r = 0; r < N; ++r)
    for (long c = 0; c < N; ++c)
      if (J.touched(r, c)) {
        EXPECT_TRUE(in[r * N + c]) << "Jacobian adds at " << r << "," << c << " outside sparsity()";
      }
  std::vector<double> Fp(N), Fm(N), ypp(N), ypm(N);
  double worst = 0.0;
  std::vector<double> s(N);
  m.unknown_scales(s.data());
  for (long k = 0; k < N; ++k) {
    const double h = 1e-6 * s[k];
    const double y0 = y[k];
    // d/dy + cj d/dyp: perturb y and yp together (yp by cj h)
    y[k] = y0 + h;
    ypp = yp;
    ypp[k] += cj * h;
    EXPECT_EQ(m.residual(0.0, y.data(), ypp.data(), Fp.data()), 0);
    y[k] = y0 - h;
    ypm = yp;
    ypm[k] -= cj * h;
    EXPECT_EQ(m.residual(0.0, y.data(), ypm.data(), Fm.data()), 0);
    y[k] = y0;
    double colmax = 0.0;
    for (long r = 0; r < N; ++r) colmax = std::max(colmax, std::abs((Fp[r] - Fm[r]) / (2 * h)));
    for (long r = 0; r < N; ++r) {
      const double fd = (Fp[r] - Fm[r]) / (2 * h);
      // allowance for round-off in the difference quotient
      const double roundoff = 1e-14 * (std::abs(Fp[r]) + std::abs(Fm[r])) / h;
      const double err = std::abs(fd - J(r, k)) / (std::abs(fd) + 1e-6 * colmax + roundoff + 1e-300);
      EXPECT_LT(err, 1e-4) << "row " << r << " col " << k << " fd " << fd << " analytic " << J(r, k);
      worst = std::max(worst, err);
      if (!in[r * N + k]) {
        EXPECT_EQ(J(r, k), 0.0);
        EXPECT_LE(std::abs(fd), 1e-9 * colmax + roundoff) << "residual depends on " << k << " in row " << r
                                                          << " outside sparsity()";
      }
    }
  }
  return worst;
}

struct JacCase {
  std::string name;
  Geometry geometry = Geometry::axisymmetric;
  Form form = Form::dynamic;
  bool floor = false;    // P_min above P in the top cells
  bool sources = false;  // body_force and g_source
  bool expect_crossing = false;  // mu on both sides of mu_s at the test state (asserted)
  std::function<void(AntiPlane2DSpec&)> bcs;  // boundary conditions on top of the defaults
};

// 5 x 4 cells, stretched in both directions; P varies in both directions.
AntiPlane2DSpec jac_spec(const JacCase& jc) {
  AntiPlane2DSpec s;
  const bool axi = jc.geometry == Geometry::axisymmetric;
  s.geometry = jc.geometry;
  s.form = jc.form;
  s.x_axis = axi ? AxisSpec{0.01, 0.07, 5, Cluster::interior, 2.0, 0.045} : AxisSpec{0.0, 0.04, 5, Cluster::interior, 2.0, 0.015};
  s.y_axis = AxisSpec{0.0, axi ? 0.03 : 0.02, 4, Cluster::low, 1.5, 0.0};
  const Axis ax(s.x_axis), ay(s.y_axis);
  const int nx = ax.n(), ny = ay.n();
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double sx = (ax.centres()[i] - ax.lo()) / (ax.hi() - ax.lo());
      const double ty = (ay.centres()[j] - ay.lo()) / (ay.hi() - ay.lo());
      s.P.push_back(4.0 + 30.0 * (1.0 - ty) + 5.0 * sx);
    }
  s.P_min = jc.floor ? 12.0 : 0.0;
  if (jc.sources) {
    for (int c = 0; c < nx * ny; ++c) {
      s.body_force.push_back((axi ? 2e-3 : 3.0) * (1.0 + 0.5 * std::sin(c)));
      s.g_source.push_back(1e-2 * (1.0 + 0.5 * std::cos(c)));
    }
  }
  s.w_scale = axi ? 0.02 : 1e-3;
  s.w_xlo.assign(ny, {VB::velocity, s.w_scale});
  s.w_xhi.assign(ny, {VB::velocity, 0.0});
  s.w_ylo.assign(nx, {VB::velocity, 0.0});
  s.w_yhi.assign(nx, {VB::velocity, 0.0});
  s.g_xlo.assign(ny, {});
  s.g_xhi.assign(ny, {});
  s.g_ylo.assign(nx, {});
  s.g_yhi.assign(nx, {});
  if (jc.bcs) jc.bcs(s);
  return s;
}

// A perturbed, non-steady state: a smooth shear band plus noise in w, noisy ln g.
std::vector<double> jac_state(const AntiPlaneModel2D& m) {
  const auto& sp = m.spec();
  const bool axi = sp.geometry == Geometry::axisymmetric;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> y(m.size());
  const double g0 = axi ? 0.5 : 0.7;
  const Axis& ax = m.x_axis();
  const Axis& ay = m.y_axis();
  for (int j = 0; j < m.ny(); ++j)
    for (int i = 0; i < m.nx(); ++i) {
      const int c = m.cell(i, j);
      const double sx = (ax.centres()[i] - ax.lo()) / (ax.hi() - ax.lo());
      const double ty = (ay.centres()[j] - ay.lo()) / (ay.hi() - ay.lo());
      y[AntiPlaneModel2D::iw(c)] = sp.w_scale * (0.5 * std::erfc(3.0 * (sx - 0.5)) * (1.0 - 0.3 * ty) + 0.2 * u(rng));
      y[AntiPlaneModel2D::iu(c)] = std::log(g0) + 0.5 * u(rng);
    }
  return y;
}

std::ostream& operator<<(std::ostream& os, const JacCase& c) { return os << c.name; }

JacCase named(std::string name) {
  JacCase c;
  c.name = std::move(name);
  return c;
}

std::vector<JacCase> jac_cases() {
  std::vector<JacCase> v;
  const double w0 = 0.02;  // axisymmetric drive (rad/s)
  auto split_bottom = [w0](AntiPlane2DSpec& s) {
    const int nx = static_cast<int>(s.w_ylo.size());
    s.w_xlo.assign(s.w_xlo.size(), {VB::velocity, w0});
    s.w_xhi.assign(s.w_xhi.size(), {VB::velocity, 0.0});
    s.w_yhi.assign(nx, {VB::free, 0.0});
    const double ramp[5] = {1.0, 1.0, 0.6, 0.1, 0.0};
    for (int i = 0; i < nx; ++i) s.w_ylo[i] = {VB::velocity, w0 * ramp[std::min(i, 4)]};
  };
  {
    JacCase c = named("axi_velocity_four_sides");
    c.bcs = [w0](AntiPlane2DSpec& s) {
      for (std::size_t j = 0; j < s.w_xlo.size(); ++j) s.w_xlo[j] = {VB::velocity, w0 * (1.0 + 0.05 * j)};
      for (std::size_t j = 0; j < s.w_xhi.size(); ++j) s.w_xhi[j] = {VB::velocity, -0.2 * w0 + 0.01 * w0 * j};
      for (std::size_t i = 0; i < s.w_ylo.size(); ++i) s.w_ylo[i] = {VB::velocity, w0 * (0.5 - 0.1 * i)};
      for (std::size_t i = 0; i < s.w_yhi.size(); ++i) s.w_yhi[i] = {VB::velocity, 0.7 * w0 + 0.02 * w0 * i};
    };
    v.push_back(c);
  }
  {
    JacCase c = named("axi_split_bottom");
    c.bcs = split_bottom;
    v.push_back(c);
  }
  {
    JacCase c = named("planar_traction_xlo");
    c.geometry = Geometry::planar;
    c.bcs = [](AntiPlane2DSpec& s) {
      for (std::size_t j = 0; j < s.w_xlo.size(); ++j) s.w_xlo[j] = {VB::traction, -2.0 - 0.3 * j};
      s.w_ylo.assign(s.w_ylo.size(), {VB::velocity, 1e-3});
      s.w_yhi.assign(s.w_yhi.size(), {VB::free, 0.0});
    };
    v.push_back(c);
  }
  {
    JacCase c = named("axi_traction_top_g_dirichlet");
    c.bcs = [split_bottom](AntiPlane2DSpec& s) {
      split_bottom(s);
      for (std::size_t i = 0; i < s.w_yhi.size(); ++i) s.w_yhi[i] = {VB::traction, 0.5 + 0.1 * i};
      for (std::size_t i = 0; i < s.g_ylo.size(); ++i) s.g_ylo[i] = {FB::dirichlet, 0.2 + 0.1 * i};
      for (std::size_t j = 0; j < s.g_xhi.size(); ++j) s.g_xhi[j] = {FB::dirichlet, 0.05 * (1.0 + j)};
      s.g_yhi[2] = {FB::dirichlet, 1.0};
    };
    v.push_back(c);
  }
  {
    JacCase c = named("axi_split_bottom_floor_sources");
    c.floor = true;
    c.sources = true;
    c.bcs = split_bottom;
    v.push_back(c);
  }
  {
    JacCase c = named("planar_floor_sources_g_dirichlet");
    c.geometry = Geometry::planar;
    c.floor = true;
    c.sources = true;
    c.bcs = [](AntiPlane2DSpec& s) {
      for (std::size_t j = 0; j < s.g_xlo.size(); ++j) s.g_xlo[j] = {FB::dirichlet, 0.3 + 0.2 * j};
      s.g_yhi[1] = {FB::dirichlet, 0.0};  // g = 0 on one face (rough wall)
    };
    v.push_back(c);
  }
  {
    JacCase c = named("axi_reduced_split_bottom_floor_g_dirichlet");
    c.form = Form::reduced;
    c.floor = true;
    c.expect_crossing = true;
    c.bcs = [split_bottom](AntiPlane2DSpec& s) {
      split_bottom(s);
      for (std::size_t j = 0; j < s.g_xhi.size(); ++j) s.g_xhi[j] = {FB::dirichlet, 0.1};
    };
    v.push_back(c);
  }
  {
    JacCase c = named("planar_reduced_traction_sources");
    c.geometry = Geometry::planar;
    c.form = Form::reduced;
    c.sources = true;
    c.expect_crossing = true;
    c.bcs = [](AntiPlane2DSpec& s) {
      for (std::size_t j = 0; j < s.w_xhi.size(); ++j) s.w_xhi[j] = {VB::traction, 1.5 + 0.2 * j};
      s.w_yhi.assign(s.w_yhi.size(), {VB::free, 0.0});
      s.g_ylo.assign(s.g_ylo.size(), {FB::dirichlet, 0.4});
    };
    v.push_back(c);
  }
  return v;
}

class Jacobian2D : public ::testing::TestWithParam<JacCase> {};

TEST_P(Jacobian2D, MatchesFiniteDifferencesInsidePattern) {
  const JacCase& jc = GetParam();
  const AntiPlaneModel2D m(jac_spec(jc));
  ASSERT_EQ(m.nx(), 5);
  ASSERT_EQ(m.ny(), 4);
  const std::vector<double> y = jac_state(m);
  const Fields f = m.fields(y.data());
  const double mu_s = m.spec().material.mu_s;
  const double mu_min = *std::min_element(f.mu.begin(), f.mu.end());
  const double mu_max = *std::max_element(f.mu.begin(), f.mu.end());
  if (jc.expect_crossing) {
    ASSERT_LT(mu_min, mu_s) << "test state must have mu below mu_s somewhere";
    ASSERT_GT(mu_max, mu_s) << "test state must have mu above mu_s somewhere";
    for (double mu : f.mu) ASSERT_GT(std::abs(mu - mu_s), 1e-4) << "too close to the kink for differences";
  }
  if (jc.floor) {
    const auto& P = m.spec().P;
    ASSERT_LT(*std::min_element(P.begin(), P.end()), m.spec().P_min) << "floor must be active somewhere";
    ASSERT_GT(*std::max_element(P.begin(), P.end()), m.spec().P_min);
  }
  for (double cj : {0.0, 2.5}) {
    SCOPED_TRACE("cj = " + std::to_string(cj));
    EXPECT_LT(jacobian_error(m, y, cj), 1e-4) << jc.name << " cj = " << cj;
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, Jacobian2D, ::testing::ValuesIn(jac_cases()),
                         [](const ::testing::TestParamInfo<JacCase>& info) { return info.param.name; });

// Stencil of the pattern: each row holds exactly the two unknowns of the cell and of each
// neighbour that exists (5-point stencil of 2x2 blocks).
TEST(Jacobian2DPattern, FivePointStencilOfBlocks) {
  JacCase jc = named("pattern");
  const AntiPlaneModel2D m(jac_spec(jc));
  std::vector<long> rp, cols;
  m.sparsity(rp, cols);
  for (int j = 0; j < m.ny(); ++j)
    for (int i = 0; i < m.nx(); ++i) {
      const int c = m.cell(i, j);
      std::set<long> want;
      auto add_cell = [&](int ii, int jj) {
        if (ii < 0 || jj < 0 || ii >= m.nx() || jj >= m.ny()) return;
        want.insert(AntiPlaneModel2D::iw(m.cell(ii, jj)));
        want.insert(AntiPlaneModel2D::iu(m.cell(ii, jj)));
      };
      add_cell(i, j);
      add_cell(i - 1, j);
      add_cell(i + 1, j);
      add_cell(i, j - 1);
      add_cell(i, j + 1);
      for (long row : {AntiPlaneModel2D::iw(c), AntiPlaneModel2D::iu(c)}) {
        const std::set<long> got(cols.begin() + rp[row], cols.begin() + rp[row + 1]);
        EXPECT_EQ(got, want) << "row " << row;
      }
    }
}

// =============================================================================================
// 2. Manufactured solutions
// =============================================================================================

struct MmsCase {
  std::string name;
  Geometry geometry = Geometry::axisymmetric;
  Form form = Form::dynamic;
  double x0 = 0.02, x1 = 0.05, y0 = 0.0, y1 = 0.02;  // domain (m)
  // w = W0 + V (s + cw sin(pi s)) + U (t + ew sin(pi t)) + Lam s t
  double W0 = 0.2, V = -0.15, cw = 0.2, U = 0.03, ew = 0.2, Lam = 0.01;
  // g = g0 (1 + a cos(kx pi s + px)) (1 + b cos(ky pi t + py)) (1 + e cos(pi s) cos(pi t))
  double g0 = 1.2, a = 0.2, kx = 0.75, px = 0.0, b = 0.2, ky = 0.5, py = 0.0, e = 0.1;
  // P = P0 (1 + p s) (1 + q (1 - t))
  double P0 = 40.0, p = 0.5, q = 0.5;
  FB::Kind g_xlo = FB::zero_flux, g_xhi = FB::dirichlet, g_ylo = FB::zero_flux, g_yhi = FB::dirichlet;
  bool stretched = false;
  bool crossing = false;  // mu must lie on both sides of mu_s (asserted)
  std::vector<int> levels{16, 32, 64, 128};  // nx; ny = 3 nx / 4
};

std::ostream& operator<<(std::ostream& os, const MmsCase& c) { return os << c.name; }

bool axi(const MmsCase& c) { return c.geometry == Geometry::axisymmetric; }

struct Exact {
  double w, wx, wy, wxx, wyy;
  double g, gx, gy, gxx, gyy;
  double P, Px, Py;
};

Exact exact(const MmsCase& c, double x, double y) {
  const double Lx = c.x1 - c.x0, Ly = c.y1 - c.y0;
  const double s = (x - c.x0) / Lx, t = (y - c.y0) / Ly;
  Exact E{};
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
  E.P = c.P0 * (1.0 + c.p * s) * (1.0 + c.q * (1.0 - t));
  E.Px = c.P0 * c.p * (1.0 + c.q * (1.0 - t)) / Lx;
  E.Py = -c.P0 * (1.0 + c.p * s) * c.q / Ly;
  return E;
}

struct Derived {
  double gdot, mu, I, lap, g_loc;
};

Derived derived(const MmsCase& c, const Material& m, double x, const Exact& E) {
  Derived D{};
  const double metric = axi(c) ? x : 1.0;
  D.gdot = metric * std::hypot(E.wx, E.wy);
  D.mu = D.gdot / E.g;
  D.I = D.gdot * std::sqrt(m.rho * m.d * m.d / E.P);
  D.lap = E.gxx + E.gyy + (axi(c) ? E.gx / x : 0.0);
  // g_loc written out from model.md (independent of ngf::rheology)
  D.g_loc = D.mu > m.mu_s ? std::sqrt(E.P / (m.rho * m.d * m.d)) / D.mu * std::pow((D.mu - m.mu_s) / m.b, 1.0 / m.alpha)
                          : 0.0;
  return D;
}

// f = -[d/dx(a K w_x) + d/dy(a K w_y)], K = P/g, a = a(x).
double momentum_source(const MmsCase& c, double x, const Exact& E) {
  const double a = axi(c) ? x * x * x : 1.0;
  const double ax = axi(c) ? 3.0 * x * x : 0.0;
  const double K = E.P / E.g;
  const double Kx = E.Px / E.g - E.P * E.gx / (E.g * E.g);
  const double Ky = E.Py / E.g - E.P * E.gy / (E.g * E.g);
  return -(ax * K * E.wx + a * Kx * E.wx + a * K * E.wxx + a * Ky * E.wy + a * K * E.wyy);
}

double fluidity_source(const MmsCase& c, const Material& m, double x, const Exact& E) {
  const Derived D = derived(c, m, x, E);
  const double A2d2 = m.A * m.A * m.d * m.d;
  if (c.form == Form::dynamic) return -(A2d2 * D.lap - m.mu_s * E.g + D.gdot - m.b * std::pow(D.I, m.alpha) * E.g);
  if (D.mu <= m.mu_s) return -(A2d2 * D.lap - (m.mu_s - D.mu) * E.g);
  return -(A2d2 * D.lap - m.alpha * (D.mu - m.mu_s) * (E.g - D.g_loc));
}

AntiPlane2DSpec mms_spec(const MmsCase& c, int nx) {
  AntiPlane2DSpec s;
  s.geometry = c.geometry;
  s.form = c.form;
  s.material = Material{};
  const int ny = 3 * nx / 4;
  s.x_axis = {c.x0, c.x1, nx};
  s.y_axis = {c.y0, c.y1, ny};
  if (c.stretched) {
    s.x_axis.cluster = Cluster::interior;
    s.x_axis.beta = 2.5;
    s.x_axis.center = c.x0 + 0.4 * (c.x1 - c.x0);
    s.y_axis.cluster = Cluster::low;
    s.y_axis.beta = 1.5;
  }
  s.P_min = 0.0;
  s.mu_eps = 1e-12;
  s.w_scale = std::abs(c.V);
  const Axis ax(s.x_axis), ay(s.y_axis);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = ax.centres()[i], y = ay.centres()[j];
      const Exact E = exact(c, x, y);
      s.P.push_back(E.P);
      s.body_force.push_back(momentum_source(c, x, E));
      s.g_source.push_back(fluidity_source(c, s.material, x, E));
    }
  auto gbc = [](FB::Kind k, double g) { return FB{k, k == FB::dirichlet ? g : 0.0}; };
  for (int j = 0; j < ny; ++j) {
    const double y = ay.centres()[j];
    const Exact lo = exact(c, c.x0, y), hi = exact(c, c.x1, y);
    s.w_xlo.push_back({VB::velocity, lo.w});
    s.w_xhi.push_back({VB::velocity, hi.w});
    s.g_xlo.push_back(gbc(c.g_xlo, lo.g));
    s.g_xhi.push_back(gbc(c.g_xhi, hi.g));
  }
  for (int i = 0; i < nx; ++i) {
    const double x = ax.centres()[i];
    const Exact lo = exact(c, x, c.y0), hi = exact(c, x, c.y1);
    s.w_ylo.push_back({VB::velocity, lo.w});
    s.w_yhi.push_back({VB::velocity, hi.w});
    s.g_ylo.push_back(gbc(c.g_ylo, lo.g));
    s.g_yhi.push_back(gbc(c.g_yhi, hi.g));
  }
  return s;
}

// Exact state at the centres; `perturb` adds w (1 + 0.001 sin) and ln g + 0.01 sin.
std::vector<double> exact_state(const MmsCase& c, const AntiPlaneModel2D& m, bool perturb) {
  std::vector<double> y(m.size());
  for (int j = 0; j < m.ny(); ++j)
    for (int i = 0; i < m.nx(); ++i) {
      const double x = m.x_axis().centres()[i], yy = m.y_axis().centres()[j];
      const Exact E = exact(c, x, yy);
      const double t = perturb ? std::sin(2.0 * pi * (x - c.x0) / (c.x1 - c.x0) + 0.3) *
                                     std::cos(pi * (yy - c.y0) / (c.y1 - c.y0) + 0.2)
                               : 0.0;
      const int cc = m.cell(i, j);
      y[AntiPlaneModel2D::iw(cc)] = E.w * (1.0 + 0.001 * t);
      y[AntiPlaneModel2D::iu(cc)] = std::log(E.g) + 0.01 * t;
    }
  return y;
}

struct Level {
  int nx = 0, ny = 0;
  double err_w = 0.0, err_g = 0.0;
  double res_w = 0.0, res_g = 0.0;  // residual of the exact state (interior cells for g)
  long newton = 0;
  bool converged = false;
  double seconds = 0.0;
};

Level solve_level(const MmsCase& c, int nx) {
  const AntiPlaneModel2D m(mms_spec(c, nx));
  Level L;
  L.nx = m.nx();
  L.ny = m.ny();
  {
    const std::vector<double> y = exact_state(c, m, false);
    std::vector<double> F(m.size());
    EXPECT_EQ(m.residual(0.0, y.data(), nullptr, F.data()), 0);
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i) {
        const int cc = m.cell(i, j);
        L.res_w = std::max(L.res_w, std::abs(F[AntiPlaneModel2D::iw(cc)]) / std::abs(c.V));
        if (i > 0 && j > 0 && i + 1 < m.nx() && j + 1 < m.ny())
          L.res_g = std::max(L.res_g, std::abs(F[AntiPlaneModel2D::iu(cc)]));
      }
  }
  KinsolOptions opt;
  const KinsolResult res = kinsol_solve(m, exact_state(c, m, true), opt);
  L.converged = res.converged;
  L.newton = res.stats.newton_iters;
  L.seconds = res.stats.wall_seconds;
  const Fields f = m.fields(res.y.data());
  double wmax = 0.0, gmax = 0.0;
  for (int j = 0; j < m.ny(); ++j)
    for (int i = 0; i < m.nx(); ++i) {
      const int cc = m.cell(i, j);
      const Exact E = exact(c, m.x_axis().centres()[i], m.y_axis().centres()[j]);
      wmax = std::max(wmax, std::abs(E.w));
      gmax = std::max(gmax, E.g);
      L.err_w = std::max(L.err_w, std::abs(f.w[cc] - E.w));
      L.err_g = std::max(L.err_g, std::abs(f.g[cc] - E.g));
    }
  L.err_w /= wmax;
  L.err_g /= gmax;
  return L;
}

double order(const Level& coarse, const Level& fine, double e_coarse, double e_fine) {
  return std::log(e_coarse / e_fine) / std::log(static_cast<double>(fine.nx) / coarse.nx);
}

std::vector<MmsCase> mms_cases() {
  std::vector<MmsCase> v;
  {  // axisymmetric dynamic: g zero flux at r = R_i and z = 0, Dirichlet at R_o and at the top
    MmsCase c;
    c.name = "axi_dynamic";
    c.crossing = true;
    v.push_back(c);
  }
  {  // axisymmetric reduced, mu crossing mu_s; Dirichlet g at R_i and the bottom instead
    MmsCase c;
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
    MmsCase c;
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
    MmsCase c;
    c.name = "axi_dynamic_stretched";
    c.stretched = true;
    c.crossing = true;
    v.push_back(c);
  }
  return v;
}

class Mms2D : public ::testing::TestWithParam<MmsCase> {};

TEST_P(Mms2D, SecondOrderInBothFields) {
  const MmsCase& c = GetParam();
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
  }
  double mu_min = 1e300, mu_max = 0.0, grad_min = 1e300, grad_max = 0.0;
  for (int k = 0; k <= K; ++k)
    for (int l = 0; l <= K; ++l) {
      const double x = c.x0 + (c.x1 - c.x0) * k / K, y = c.y0 + (c.y1 - c.y0) * l / K;
      const Exact E = exact(c, x, y);
      ASSERT_GT(E.g, 0.0);
      ASSERT_GT(E.P, 0.0);
      const Derived D = derived(c, m, x, E);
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

  std::vector<Level> levels;
  for (int nx : c.levels) levels.push_back(solve_level(c, nx));

  std::ostringstream table;
  char buf[256];
  std::snprintf(buf, sizeof buf, "MMS 2D %s: mu in [%.3f, %.3f], mu_s = %.2f\n", c.name.c_str(), mu_min, mu_max, m.mu_s);
  table << buf;
  table << "     nx x ny   newton   err_w       p_w     err_g       p_g     res_w(exact) res_g(exact)  time(s)\n";
  for (std::size_t l = 0; l < levels.size(); ++l) {
    const Level& L = levels[l];
    if (l == 0) {
      std::snprintf(buf, sizeof buf, "  %4d x %-4d   %4ld    %.3e    -      %.3e    -      %.3e    %.3e     %.3f\n", L.nx,
                    L.ny, L.newton, L.err_w, L.err_g, L.res_w, L.res_g, L.seconds);
    } else {
      const Level& C = levels[l - 1];
      std::snprintf(buf, sizeof buf, "  %4d x %-4d   %4ld    %.3e  %5.2f    %.3e  %5.2f    %.3e    %.3e     %.3f\n", L.nx,
                    L.ny, L.newton, L.err_w, order(C, L, C.err_w, L.err_w), L.err_g, order(C, L, C.err_g, L.err_g),
                    L.res_w, L.res_g, L.seconds);
    }
    table << buf;
  }
  std::cout << table.str() << std::flush;

  const std::size_t last = levels.size() - 1;
  const double pw = order(levels[last - 1], levels[last], levels[last - 1].err_w, levels[last].err_w);
  const double pg = order(levels[last - 1], levels[last], levels[last - 1].err_g, levels[last].err_g);
  RecordProperty("order_w", std::to_string(pw));
  RecordProperty("order_g", std::to_string(pg));
  RecordProperty("err_w_finest", std::to_string(levels[last].err_w));
  RecordProperty("err_g_finest", std::to_string(levels[last].err_g));

  for (const Level& L : levels) EXPECT_TRUE(L.converged) << "nx = " << L.nx;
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
                         [](const ::testing::TestParamInfo<MmsCase>& info) { return info.param.name; });

// =============================================================================================
// 4. y-uniform columns reduce to the 1D model
// =============================================================================================

TEST(Reduces1D, UniformColumnsMatchTheOneDimensionalModel) {
  struct C {
    const char* name;
    Geometry geo;
    Form form;
    VB lo, hi;
    FB glo, ghi;
    bool floor, sources;
  };
  const C cases[] = {
      {"planar_traction_lo", Geometry::planar, Form::dynamic, {VB::traction, 2.0}, {VB::velocity, 0.0}, {}, {}, false, false},
      {"axi_traction_lo_g_hi", Geometry::axisymmetric, Form::dynamic, {VB::traction, 5.0}, {VB::velocity, 0.0}, {},
       {FB::dirichlet, 0.1}, true, false},
      {"axi_velocity_sources_g_both", Geometry::axisymmetric, Form::dynamic, {VB::velocity, 0.02}, {VB::velocity, -0.003},
       {FB::dirichlet, 0.4}, {FB::dirichlet, 0.05}, true, true},
      {"planar_reduced_sources", Geometry::planar, Form::reduced, {VB::velocity, 1e-3}, {VB::traction, -1.0},
       {FB::dirichlet, 0.3}, {}, false, true},
  };
  for (const C& c : cases) {
    SCOPED_TRACE(c.name);
    const bool axi = c.geo == Geometry::axisymmetric;
    AntiPlaneSpec s1;
    s1.geometry = c.geo;
    s1.form = c.form;
    s1.axis = axi ? AxisSpec{0.02, 0.06, 7, Cluster::both, 1.5} : AxisSpec{0.0, 0.03, 7, Cluster::interior, 2.0, 0.01};
    const Axis ax(s1.axis);
    const int nx = ax.n();
    for (int i = 0; i < nx; ++i) s1.P.push_back(8.0 + 600.0 * (ax.hi() - ax.centres()[i]));
    s1.P_min = c.floor ? 12.0 : 0.0;
    if (c.sources)
      for (int i = 0; i < nx; ++i) {
        s1.body_force.push_back((axi ? 2e-3 : 3.0) * (1.0 + 0.5 * std::sin(i)));
        s1.g_source.push_back(1e-2 * (1.0 + 0.5 * std::cos(i)));
      }
    s1.w_lo = c.lo;
    s1.w_hi = c.hi;
    s1.g_lo = c.glo;
    s1.g_hi = c.ghi;
    s1.w_scale = axi ? 0.02 : 1e-3;
    const AntiPlaneModel m1(s1);

    AntiPlane2DSpec s2;
    s2.geometry = c.geo;
    s2.form = c.form;
    s2.x_axis = s1.axis;
    s2.y_axis = {0.0, 0.02, 4, Cluster::low, 1.5, 0.0};
    const int ny = s2.y_axis.n;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        s2.P.push_back(s1.P[i]);
        if (c.sources) {
          s2.body_force.push_back(s1.body_force[i]);
          s2.g_source.push_back(s1.g_source[i]);
        }
      }
    s2.P_min = s1.P_min;
    s2.w_xlo.assign(ny, c.lo);
    s2.w_xhi.assign(ny, c.hi);
    s2.g_xlo.assign(ny, c.glo);
    s2.g_xhi.assign(ny, c.ghi);
    s2.w_ylo.assign(nx, {VB::free, 0.0});
    s2.w_yhi.assign(nx, {VB::free, 0.0});
    s2.g_ylo.assign(nx, {});
    s2.g_yhi.assign(nx, {});
    s2.w_scale = s1.w_scale;
    if (c.lo.kind != VB::velocity && c.hi.kind != VB::velocity) FAIL() << "case needs a velocity wall";
    const AntiPlaneModel2D m2(s2);

    // an arbitrary state of the 1D model, replicated over the columns
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<double> y1(m1.size()), yp1(m1.size());
    for (int i = 0; i < nx; ++i) {
      y1[AntiPlaneModel::iw(i)] = s1.w_scale * (1.0 - static_cast<double>(i) / nx + 0.2 * u(rng));
      y1[AntiPlaneModel::iu(i)] = std::log(0.5) + 0.5 * u(rng);
      yp1[AntiPlaneModel::iu(i)] = 0.1 * u(rng);
    }
    std::vector<double> y2(m2.size()), yp2(m2.size(), 0.0);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int cc = m2.cell(i, j);
        y2[AntiPlaneModel2D::iw(cc)] = y1[AntiPlaneModel::iw(i)];
        y2[AntiPlaneModel2D::iu(cc)] = y1[AntiPlaneModel::iu(i)];
        yp2[AntiPlaneModel2D::iu(cc)] = yp1[AntiPlaneModel::iu(i)];
      }
    std::vector<double> F1(m1.size()), F2(m2.size()), sc1(m1.size()), sc2(m2.size());
    ASSERT_EQ(m1.residual(0.0, y1.data(), yp1.data(), F1.data()), 0);
    ASSERT_EQ(m2.residual(0.0, y2.data(), yp2.data(), F2.data()), 0);
    m1.residual_scales(sc1.data());
    m2.residual_scales(sc2.data());
    const Fields f1 = m1.fields(y1.data()), f2 = m2.fields(y2.data());
    const auto b = m2.boundary_fluxes(y2.data());
    const Axis ay(s2.y_axis);
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const int cc = m2.cell(i, j);
        // fluidity rows: identical (the y terms vanish); momentum rows: the same flux sum, divided
        // in 2D by a larger coefficient sum (the interior y faces count), so the same sign and zeros
        const long r1 = AntiPlaneModel::iu(i), r2 = AntiPlaneModel2D::iu(cc);
        EXPECT_NEAR(F2[r2], F1[r1], 1e-11 * (std::abs(F1[r1]) + sc1[r1])) << "fluidity row, cell " << i << "," << j;
        const double m1r = F1[AntiPlaneModel::iw(i)], m2r = F2[AntiPlaneModel2D::iw(cc)];
        EXPECT_GT(m1r * m2r, 0.0) << "momentum row, cell " << i << "," << j;
        EXPECT_LE(std::abs(m2r), std::abs(m1r) * (1.0 + 1e-12)) << "momentum row, cell " << i << "," << j;
        EXPECT_NEAR(f2.mu[cc], f1.mu[i], 1e-12 * f1.mu[i]);
        EXPECT_NEAR(f2.I[cc], f1.I[i], 1e-12 * f1.I[i]);
        EXPECT_NEAR(f2.g_loc[cc], f1.g_loc[i], 1e-12 * (f1.g_loc[i] + 1e-300));
      }
      const double dy = ay.width(j);
      EXPECT_NEAR(b.x_lo[j], m1.wall_flux(y1.data(), 0) * dy, 1e-12 * std::abs(m1.wall_flux(y1.data(), 0) * dy));
      EXPECT_NEAR(b.x_hi[j], m1.wall_flux(y1.data(), 1) * dy, 1e-12 * std::abs(m1.wall_flux(y1.data(), 1) * dy));
    }
    for (double phi : b.y_lo) EXPECT_EQ(phi, 0.0);
    for (double phi : b.y_hi) EXPECT_EQ(phi, 0.0);

    // the steady 1D solution, replicated, is a steady 2D solution
    KinsolOptions opt;
    opt.ftol = 1e-12;
    std::vector<double> guess = y1;
    const KinsolResult r1 = steady_solve(m1, guess, opt, s1.material.t0);
    ASSERT_TRUE(r1.converged);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int cc = m2.cell(i, j);
        y2[AntiPlaneModel2D::iw(cc)] = r1.y[AntiPlaneModel::iw(i)];
        y2[AntiPlaneModel2D::iu(cc)] = r1.y[AntiPlaneModel::iu(i)];
      }
    EXPECT_LT(steady_residual_norm(m2, y2), 1e-11) << "1D residual " << r1.residual_norm;
  }
}

// =============================================================================================
// 3. Torque balance of the split-bottom-like cell
// =============================================================================================

TEST(TorqueBalance2D, BoundaryTorquesSumToZero) {
  const Material mat{};
  const double R_shaft = 0.005, R_S = 0.0475, R_out = 0.07, H = 0.02, omega0 = 0.02, width = mat.d;
  const double P_top = 5.0, G = 9.81;
  AntiPlane2DSpec s;
  s.geometry = Geometry::axisymmetric;
  s.material = mat;
  s.x_axis = {R_shaft, R_out, 40, Cluster::interior, 2.0, R_S};
  s.y_axis = {0.0, H, 16, Cluster::low, 1.0, 0.0};
  const Axis ax(s.x_axis), ay(s.y_axis);
  const int nx = ax.n(), ny = ay.n();
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) s.P.push_back(P_top + mat.phi * mat.drho * G * (H - ay.centres()[j]));
  s.P_min = 0.5 * mat.phi * mat.drho * G * mat.d;
  s.w_scale = omega0;
  s.w_xlo.assign(ny, {VB::velocity, omega0});
  s.w_xhi.assign(ny, {VB::velocity, 0.0});
  s.w_yhi.assign(nx, {VB::free, 0.0});
  // bottom: the mean over each face of omega0 inside, a linear ramp over [R_S - w/2, R_S + w/2], 0 outside
  auto F = [&](double x) {
    const double r1 = R_S - 0.5 * width, r2 = R_S + 0.5 * width;
    if (x <= r1) return omega0 * x;
    if (x >= r2) return omega0 * (r1 + 0.5 * width);
    const double d = x - r1;
    return omega0 * (r1 + d - 0.5 * d * d / width);
  };
  int ramp_faces = 0;
  for (int i = 0; i < nx; ++i) {
    const double a = ax.faces()[i], b = ax.faces()[i + 1];
    const double v = (F(b) - F(a)) / (b - a);
    s.w_ylo.push_back({VB::velocity, v});
    if (v > 0.0 && v < omega0) ++ramp_faces;
  }
  ASSERT_GE(ramp_faces, 1);
  s.g_xlo.assign(ny, {});
  s.g_xhi.assign(ny, {});
  s.g_ylo.assign(nx, {});
  s.g_yhi.assign(nx, {});
  const AntiPlaneModel2D m(s);

  // first guess: a vertical band at R_S, uniform fluidity of the band's order
  const double g_guess = 0.3 * omega0 * R_S / (10.0 * mat.d) / mat.mu_s;
  std::vector<double> y0(m.size());
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int c = m.cell(i, j);
      y0[AntiPlaneModel2D::iw(c)] = omega0 * 0.5 * std::erfc((ax.centres()[i] - R_S) / (0.25 * H));
      y0[AntiPlaneModel2D::iu(c)] = std::log(g_guess);
    }
  KinsolOptions opt;
  opt.ftol = 1e-12;
  opt.max_iters = 200;
  // Newton alone does not reach the steady state from this guess: steady_solve adds
  // pseudo-transient continuation; the final kinsol_solve polishes at the tight tolerance.
  std::string path;
  const KinsolResult pre = steady_solve(m, y0, opt, mat.t0, &path);
  ASSERT_TRUE(pre.converged) << path;
  const KinsolResult r = kinsol_solve(m, pre.y, opt);
  ASSERT_TRUE(r.converged) << "flag " << r.flag << " residual " << r.residual_norm;
  std::printf("Torque balance: steady_solve path: %s\n", path.c_str());

  const auto b = m.boundary_fluxes(r.y.data());
  ASSERT_EQ(static_cast<int>(b.x_lo.size()), ny);
  ASSERT_EQ(static_cast<int>(b.x_hi.size()), ny);
  ASSERT_EQ(static_cast<int>(b.y_lo.size()), nx);
  ASSERT_EQ(static_cast<int>(b.y_hi.size()), nx);
  // torque applied to the material through each face
  double shaft = 0, outer = 0, bottom_driven = 0, bottom_still = 0, top = 0, scale = 0;
  for (double phi : b.x_lo) shaft += -2.0 * pi * phi;
  for (double phi : b.x_hi) outer += 2.0 * pi * phi;
  for (int i = 0; i < nx; ++i) (s.w_ylo[i].value != 0.0 ? bottom_driven : bottom_still) += -2.0 * pi * b.y_lo[i];
  for (double phi : b.y_hi) top += 2.0 * pi * phi;
  for (double phi : b.x_lo) scale += 2.0 * pi * std::abs(phi);
  for (double phi : b.x_hi) scale += 2.0 * pi * std::abs(phi);
  for (double phi : b.y_lo) scale += 2.0 * pi * std::abs(phi);
  const double driving = shaft + bottom_driven;  // through the boundaries whose speed is non-zero
  const double resisting = outer + bottom_still;
  const double total = driving + resisting + top;
  std::printf("Torque balance (N m): shaft %.6e  disk+ramp %.6e  still ring %.6e  outer wall %.6e  top %.1e\n"
              "  driving %.6e  resisting %.6e  sum %.3e  relative %.3e  (residual %.2e, %ld Newton)\n",
              shaft, bottom_driven, bottom_still, outer, top, driving, resisting, total, total / driving,
              r.residual_norm, r.stats.newton_iters);
  EXPECT_EQ(top, 0.0) << "a free surface carries no torque";
  EXPECT_GT(shaft, 0.0);
  EXPECT_GT(bottom_driven, 0.0);
  EXPECT_LT(bottom_still, 0.0);
  EXPECT_LT(outer, 0.0);
  EXPECT_GT(driving, 0.0);
  for (double part : {shaft, bottom_driven, bottom_still, outer}) EXPECT_GT(std::abs(part), 1e-8 * driving);
  EXPECT_LT(std::abs(total), 1e-9 * driving);
  EXPECT_LT(std::abs(total), 1e-9 * scale);
}

}  // namespace
