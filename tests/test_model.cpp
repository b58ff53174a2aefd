// Unit tests of the one anti-plane model (AntiPlaneModel) that are not Jacobian or convergence
// checks (those are tests/test_jacobian.cpp and tests/test_mms.cpp):
//  - the grid a spec makes: a 1D spec (no y axis) is one row of cells of unit depth with no
//    faces along y and a band of 3; a 2D one is sparse;
//  - y-uniform columns of a 2D spec with free, zero-flux y sides reduce to the same physical
//    problem set up as a 1D spec: fluidity rows, fields and wall fluxes are equal at arbitrary
//    (non-steady) states (momentum rows: same sign, the 2D coefficient sum being larger), and the
//    steady 1D solution replicated over the columns is a steady 2D solution; with traction,
//    prescribed g, floor, sources, both forms and both geometries;
//  - solve_momentum makes the momentum rows vanish (1D and 2D); prolong reproduces fields that
//    are linear in x and y (extrapolation at the walls included);
//  - the face pressures: face_values is exact for linear fields at every face (walls included);
//    a free-surface column (P linear to 0 at the surface, uniform g) is solved exactly on a
//    stretched grid; a moving wall where P vanishes keeps a positive coefficient (the guard);
//  - the torque balance of a split-bottom-like cell: a split-bottom-like cell (shaft and disk
//    driven, ramp, still ring and outer wall, free top, no sources) solved to ftol = 1e-12: the
//    torques applied through all boundary faces (-2 pi Phi on low faces, +2 pi Phi on high faces)
//    sum to zero relative to the driving torque, each part is non-zero, the free top carries none;
//  - a spec with boundary data of the wrong size is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "ngf/mesh/grid.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/solvers/kinsol_driver.hpp"

using namespace ngf;

namespace {

constexpr double pi = std::numbers::pi;
using VB = VelocityBC;
using FB = FluidityBC;

// A planar spec: 1D (no y axis) with velocity walls at both ends, or 2D with velocity walls at
// x_lo, traction at x_hi, free y_lo and a moving y_hi; P varies with x (and y); a body force.
ModelSpec small_spec(bool two_d, Geometry geo = Geometry::planar) {
  ModelSpec s;
  s.geometry = geo;
  s.x_axis = geo == Geometry::axisymmetric ? AxisSpec{0.01, 0.05, 6, Cluster::both, 1.0} : AxisSpec{0.0, 0.03, 6, Cluster::both, 1.0};
  if (two_d) s.y_axis = AxisSpec{0.0, 0.02, 5, Cluster::low, 1.0};
  const Axis ax(s.x_axis), ay(two_d ? Axis(*s.y_axis) : Axis::unit_depth());
  for (double y : ay.centres())
    for (double x : ax.centres()) {
      s.P.push_back(10.0 + 300.0 * (ax.hi() - x) + (two_d ? 100.0 * y : 0.0));
      s.body_force.push_back(2.0 + 50.0 * x);
    }
  s.w_scale = 1e-3;
  s.w_bc.x_lo.assign(ay.n(), {VB::velocity, 1e-3});
  s.g_bc.x_lo.assign(ay.n(), {});
  s.g_bc.x_hi.assign(ay.n(), {});
  if (!two_d) {
    s.w_bc.x_hi = {{VB::velocity, -2e-4}};
    return s;
  }
  s.w_bc.x_hi.assign(ay.n(), {VB::traction, 0.7});
  s.w_bc.y_lo.assign(ax.n(), {VB::free, 0.0});
  s.w_bc.y_hi.assign(ax.n(), {VB::velocity, 4e-4});
  s.g_bc.y_lo.assign(ax.n(), {FB::dirichlet, 0.3});
  s.g_bc.y_hi.assign(ax.n(), {});
  return s;
}

// ln g varying in x and y, w anything (solve_momentum overwrites it)
std::vector<double> fluidity_state(const AntiPlaneModel& m) {
  std::vector<double> y(m.size(), 0.0);
  for (int j = 0; j < m.ny(); ++j)
    for (int i = 0; i < m.nx(); ++i)
      y[AntiPlaneModel::iu(m.cell(i, j))] = std::log(0.2) + 0.8 * std::sin(1.3 * i + 0.7 * j);
  return y;
}

TEST(ModelGrid, OneDimensionalSpecIsOneRowOfUnitDepthWithABand) {
  const AntiPlaneModel m(small_spec(false));
  EXPECT_TRUE(m.one_dimensional());
  EXPECT_EQ(m.lower_bandwidth(), 3);
  EXPECT_EQ(m.upper_bandwidth(), 3);
  EXPECT_EQ(m.nx(), 6);
  EXPECT_EQ(m.ny(), 1);
  EXPECT_EQ(m.cells(), 6);
  EXPECT_EQ(m.size(), 12);
  ASSERT_EQ(m.y_axis().n(), 1);
  EXPECT_EQ(m.y_axis().lo(), 0.0);
  EXPECT_EQ(m.y_axis().hi(), 1.0);
  // no faces along y: the W and E faces of every cell only
  EXPECT_EQ(m.grid().faces().size(), 7u);
  EXPECT_EQ(m.grid().faces_per_cell(), 2);
  for (const Face& F : m.grid().faces()) EXPECT_EQ(F.dir, 0);
  for (int c = 0; c < m.cells(); ++c) {
    EXPECT_EQ(m.grid().cell_faces(c)[2], -1);
    EXPECT_EQ(m.grid().cell_faces(c)[3], -1);
  }
  EXPECT_EQ(m.grid().boundary_size(Boundary::y_lo), 0);
  EXPECT_EQ(m.grid().boundary_size(Boundary::x_hi), 1);
}

TEST(ModelGrid, TwoDimensionalSpecIsSparse) {
  const AntiPlaneModel m(small_spec(true));
  EXPECT_FALSE(m.one_dimensional());
  EXPECT_EQ(m.lower_bandwidth(), -1);
  EXPECT_EQ(m.upper_bandwidth(), -1);
  EXPECT_EQ(m.nx(), 6);
  EXPECT_EQ(m.ny(), 5);
  EXPECT_EQ(m.grid().faces().size(), static_cast<std::size_t>(7 * 5 + 6 * 6));
  std::vector<long> rp, cols;
  m.sparsity(rp, cols);
  EXPECT_EQ(static_cast<long>(rp.size()), m.size() + 1);
  // 2x2 blocks of the 5-point stencil: 2 (5 nx ny - 2 nx - 2 ny) entries per unknown pair
  EXPECT_EQ(static_cast<long>(cols.size()), 4L * (5 * 6 * 5 - 2 * 6 - 2 * 5));
}

TEST(ModelSpecCheck, BoundaryDataOfTheWrongSizeIsRefused) {
  ModelSpec s1 = small_spec(false);
  s1.w_bc.y_lo = {{VB::free, 0.0}};  // a 1D grid has no y boundary
  EXPECT_THROW(AntiPlaneModel{s1}, std::invalid_argument);
  ModelSpec s2 = small_spec(true);
  s2.g_bc.x_hi.pop_back();
  EXPECT_THROW(AntiPlaneModel{s2}, std::invalid_argument);
  ModelSpec s3 = small_spec(true);
  s3.P.pop_back();
  EXPECT_THROW(AntiPlaneModel{s3}, std::invalid_argument);
}

TEST(SolveMomentum, MomentumRowsVanishInOneAndTwoDimensions) {
  for (bool two_d : {false, true})
    for (Geometry geo : {Geometry::planar, Geometry::axisymmetric}) {
      SCOPED_TRACE(std::string(two_d ? "2D " : "1D ") + to_string(geo));
      const AntiPlaneModel m(small_spec(two_d, geo));
      std::vector<double> y = fluidity_state(m);
      m.solve_momentum(y.data());
      std::vector<double> F(m.size());
      ASSERT_EQ(m.residual(0.0, y.data(), nullptr, F.data()), 0);
      for (int c = 0; c < m.cells(); ++c) EXPECT_LT(std::abs(F[AntiPlaneModel::iw(c)]), 1e-12 * m.spec().w_scale) << "cell " << c;
    }
}

TEST(Prolong, ReproducesLinearFieldsIncludingTheWalls) {
  for (bool two_d : {false, true}) {
    SCOPED_TRACE(two_d ? "2D" : "1D");
    ModelSpec sc = small_spec(two_d), sf = small_spec(two_d);
    sf.x_axis.n = 13;
    sf.x_axis.cluster = Cluster::none;
    if (two_d) sf.y_axis->n = 9;
    const Axis fx(sf.x_axis), fy(two_d ? Axis(*sf.y_axis) : Axis::unit_depth());
    sf.P.assign(fx.n() * fy.n(), 50.0);
    sf.body_force.clear();
    sf.w_bc.x_lo.assign(fy.n(), {VB::velocity, 0.0});
    sf.w_bc.x_hi.assign(fy.n(), sc.w_bc.x_hi[0]);
    sf.g_bc.x_lo.assign(fy.n(), {});
    sf.g_bc.x_hi.assign(fy.n(), {});
    if (two_d) {
      sf.w_bc.y_lo.assign(fx.n(), {VB::free, 0.0});
      sf.w_bc.y_hi.assign(fx.n(), {VB::free, 0.0});
      sf.g_bc.y_lo.assign(fx.n(), {});
      sf.g_bc.y_hi.assign(fx.n(), {});
    }
    const AntiPlaneModel coarse(sc), fine(sf);
    auto w = [&](double x, double y) { return 0.3 + 2.0 * x - (two_d ? 5.0 * y : 0.0); };
    auto u = [&](double x, double y) { return -1.0 + 40.0 * x + (two_d ? 30.0 * y : 0.0); };
    std::vector<double> yc(coarse.size());
    for (int j = 0; j < coarse.ny(); ++j)
      for (int i = 0; i < coarse.nx(); ++i) {
        const double x = coarse.x_axis().centres()[i], yy = coarse.y_axis().centres()[j];
        yc[AntiPlaneModel::iw(coarse.cell(i, j))] = w(x, yy);
        yc[AntiPlaneModel::iu(coarse.cell(i, j))] = u(x, yy);
      }
    const std::vector<double> yf = prolong(coarse, yc, fine);
    ASSERT_EQ(static_cast<long>(yf.size()), fine.size());
    for (int j = 0; j < fine.ny(); ++j)
      for (int i = 0; i < fine.nx(); ++i) {
        const double x = fine.x_axis().centres()[i], yy = fine.y_axis().centres()[j];
        EXPECT_NEAR(yf[AntiPlaneModel::iw(fine.cell(i, j))], w(x, yy), 1e-13);
        EXPECT_NEAR(yf[AntiPlaneModel::iu(fine.cell(i, j))], u(x, yy), 1e-12);
      }
  }
}

// face_values: exact for a field linear in x and y at every face centre of a grid stretched in
// both directions, interior faces by interpolation, boundary faces by extrapolation.
TEST(FaceValues, ExactForLinearFieldsAtInteriorAndBoundaryFaces) {
  const FaceGrid grid(Geometry::axisymmetric, AxisSpec{0.01, 0.05, 6, Cluster::both, 1.5},
                      AxisSpec{0.0, 0.02, 5, Cluster::low, 1.5, 0.0});
  const Axis &ax = grid.x_axis(), &ay = grid.y_axis();
  auto P = [](double x, double y) { return 3.0 + 200.0 * x - 150.0 * y; };
  std::vector<double> cells(grid.cells());
  for (int j = 0; j < ay.n(); ++j)
    for (int i = 0; i < ax.n(); ++i) cells[grid.cell(i, j)] = P(ax.centres()[i], ay.centres()[j]);
  const std::vector<double> f = face_values(grid, cells);
  ASSERT_EQ(f.size(), grid.faces().size());
  int boundary = 0;
  for (const Face& F : grid.faces()) {
    const int c = F.L >= 0 ? F.L : F.R, i = c % ax.n(), j = c / ax.n();
    // the face centre: on an x face x_f at the row's centre, on a y face y_f at the column's centre
    const double x = F.dir == 0 ? (F.L >= 0 ? ax.faces()[i + 1] : ax.faces()[i]) : ax.centres()[i];
    const double y = F.dir == 1 ? (F.L >= 0 ? ay.faces()[j + 1] : ay.faces()[j]) : ay.centres()[j];
    EXPECT_NEAR(f[F.id], P(x, y), 1e-12) << "face " << F.id;
    boundary += !F.interior();
  }
  EXPECT_EQ(boundary, 2 * (ax.n() + ay.n()));
}

// The chute's momentum balance with a uniform fluidity: tau = f (H - y) and P = k (H - y), so
// w' = (f/k) g and w is linear, w = (f/k) g y. The face pressures are exact for the linear P, so
// solve_momentum reproduces it to round-off on a stretched grid, the top cell (whose upper
// interior face had 3/4 of its coefficient with centre pressures) included; mu = f/k everywhere.
TEST(SolveMomentum, FreeSurfaceColumnIsExactOnAnyGrid) {
  const double H = 0.048, f = 2.4, k = 12.3, g = 0.7;
  ModelSpec s;
  s.x_axis = {0.0, H, 9, Cluster::high, 2.0};
  const Axis ax(s.x_axis);
  for (double y : ax.centres()) s.P.push_back(k * (H - y));
  s.body_force.assign(ax.n(), f);
  s.w_bc.x_lo = {{VB::velocity, 0.0}};
  s.w_bc.x_hi = {{VB::free, 0.0}};
  s.g_bc.x_lo = {{FB::dirichlet, 0.0}};
  s.g_bc.x_hi = {{}};
  const AntiPlaneModel m(s);
  std::vector<double> y(m.size(), std::log(g));
  m.solve_momentum(y.data());
  const Fields fl = m.fields(y.data());
  for (int i = 0; i < ax.n(); ++i) {
    EXPECT_NEAR(y[AntiPlaneModel::iw(i)], f / k * g * ax.centres()[i], 1e-13 * f / k * g * H) << "cell " << i;
    EXPECT_NEAR(fl.mu[i], f / k, 1e-12 * f / k) << "cell " << i;
  }
}

// A moving wall where P vanishes (planar shear under gravity with P_top = 0): the extrapolated
// wall pressure is 0, the guard keeps half the cell pressure, so the wall still drives the layer.
TEST(SolveMomentum, MovingWallWherePressureVanishesStillDrives) {
  const double L = 0.03, k = 12.0, V = 1e-3;
  ModelSpec s;
  s.x_axis = {0.0, L, 8};
  const Axis ax(s.x_axis);
  for (double y : ax.centres()) s.P.push_back(k * (L - y));
  s.w_bc.x_lo = {{VB::velocity, 0.0}};
  s.w_bc.x_hi = {{VB::velocity, V}};
  s.g_bc.x_lo = {{}};
  s.g_bc.x_hi = {{}};
  s.w_scale = V;
  const AntiPlaneModel m(s);
  std::vector<double> y(m.size(), std::log(0.1));
  m.solve_momentum(y.data());
  const double tau = m.boundary_shear_stress(y.data(), Boundary::x_hi, 0);
  // the wall coefficient with P_f = P_top cell / 2 = k h / 4 over the half cell
  const double h = L / 8, c_wall = 0.5 * s.P.back() / (0.1 * 0.5 * h);
  EXPECT_NEAR(tau, c_wall * (V - y[AntiPlaneModel::iw(7)]), 1e-12 * std::abs(tau));
  EXPECT_GT(tau, 0.0);
  for (int i = 0; i < 8; ++i) {
    EXPECT_GT(y[AntiPlaneModel::iw(i)], 0.0);
    EXPECT_LT(y[AntiPlaneModel::iw(i)], V);
  }
}

// The wall stress a traction wall reports is the traction it applies (tau = +t on a high wall).
TEST(BoundaryShearStress, TractionWallReportsItsTraction) {
  for (Geometry geo : {Geometry::planar, Geometry::axisymmetric}) {
    ModelSpec s = small_spec(true, geo);
    const AntiPlaneModel m(s);
    std::vector<double> y = fluidity_state(m);
    m.solve_momentum(y.data());
    for (int j = 0; j < m.ny(); ++j) EXPECT_NEAR(m.boundary_shear_stress(y.data(), Boundary::x_hi, j), 0.7, 1e-14);
    for (int i = 0; i < m.nx(); ++i) EXPECT_EQ(m.boundary_shear_stress(y.data(), Boundary::y_lo, i), 0.0);
  }
}

// The 1D spec s1 on ny rows of cells (a y axis of ny stretched cells): the same pressure,
// sources and x walls in every row, free zero-flux y sides.
ModelSpec columns_of(const ModelSpec& s1, int ny) {
  ModelSpec s2 = s1;
  s2.y_axis = AxisSpec{0.0, 0.02, ny, Cluster::low, 1.5, 0.0};
  const int nx = s1.x_axis.n;
  s2.P.clear();
  s2.body_force.clear();
  s2.g_source.clear();
  for (int j = 0; j < ny; ++j) {
    s2.P.insert(s2.P.end(), s1.P.begin(), s1.P.end());
    s2.body_force.insert(s2.body_force.end(), s1.body_force.begin(), s1.body_force.end());
    s2.g_source.insert(s2.g_source.end(), s1.g_source.begin(), s1.g_source.end());
  }
  s2.w_bc.x_lo.assign(ny, s1.w_bc.x_lo[0]);
  s2.w_bc.x_hi.assign(ny, s1.w_bc.x_hi[0]);
  s2.g_bc.x_lo.assign(ny, s1.g_bc.x_lo[0]);
  s2.g_bc.x_hi.assign(ny, s1.g_bc.x_hi[0]);
  s2.w_bc.y_lo.assign(nx, {VB::free, 0.0});
  s2.w_bc.y_hi.assign(nx, {VB::free, 0.0});
  s2.g_bc.y_lo.assign(nx, {});
  s2.g_bc.y_hi.assign(nx, {});
  return s2;
}

// A 1D state (or its derivative) replicated over the rows of m2.
std::vector<double> over_columns(const AntiPlaneModel& m2, const std::vector<double>& y1) {
  std::vector<double> y2(m2.size());
  for (int j = 0; j < m2.ny(); ++j)
    for (int i = 0; i < m2.nx(); ++i) {
      y2[AntiPlaneModel::iw(m2.cell(i, j))] = y1[AntiPlaneModel::iw(i)];
      y2[AntiPlaneModel::iu(m2.cell(i, j))] = y1[AntiPlaneModel::iu(i)];
    }
  return y2;
}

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
    ModelSpec s1;
    s1.geometry = c.geo;
    s1.form = c.form;
    s1.x_axis = axi ? AxisSpec{0.02, 0.06, 7, Cluster::both, 1.5} : AxisSpec{0.0, 0.03, 7, Cluster::interior, 2.0, 0.01};
    const Axis ax(s1.x_axis);
    const int nx = ax.n();
    for (int i = 0; i < nx; ++i) s1.P.push_back(8.0 + 600.0 * (ax.hi() - ax.centres()[i]));
    s1.P_min = c.floor ? 12.0 : 0.0;
    if (c.sources)
      for (int i = 0; i < nx; ++i) {
        s1.body_force.push_back((axi ? 2e-3 : 3.0) * (1.0 + 0.5 * std::sin(i)));
        s1.g_source.push_back(1e-2 * (1.0 + 0.5 * std::cos(i)));
      }
    s1.w_bc.x_lo = {c.lo};
    s1.w_bc.x_hi = {c.hi};
    s1.g_bc.x_lo = {c.glo};
    s1.g_bc.x_hi = {c.ghi};
    s1.w_scale = axi ? 0.02 : 1e-3;
    const AntiPlaneModel m1(s1);

    if (c.lo.kind != VB::velocity && c.hi.kind != VB::velocity) FAIL() << "case needs a velocity wall";
    const ModelSpec s2 = columns_of(s1, 4);
    const int ny = s2.y_axis->n;
    const AntiPlaneModel m2(s2);

    // an arbitrary state of the 1D model, replicated over the columns
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<double> y1(m1.size()), yp1(m1.size());
    for (int i = 0; i < nx; ++i) {
      y1[AntiPlaneModel::iw(i)] = s1.w_scale * (1.0 - static_cast<double>(i) / nx + 0.2 * u(rng));
      y1[AntiPlaneModel::iu(i)] = std::log(0.5) + 0.5 * u(rng);
      yp1[AntiPlaneModel::iu(i)] = 0.1 * u(rng);
    }
    std::vector<double> y2 = over_columns(m2, y1);
    const std::vector<double> yp2 = over_columns(m2, yp1);
    std::vector<double> F1(m1.size()), F2(m2.size()), sc1(m1.size()), sc2(m2.size());
    ASSERT_EQ(m1.residual(0.0, y1.data(), yp1.data(), F1.data()), 0);
    ASSERT_EQ(m2.residual(0.0, y2.data(), yp2.data(), F2.data()), 0);
    m1.residual_scales(sc1.data());
    m2.residual_scales(sc2.data());
    const Fields f1 = m1.fields(y1.data()), f2 = m2.fields(y2.data());
    // boundary fluxes: in 1D they are carried by the momentum balance from the best-determined
    // face, which equals the wall face's flux where the balance holds: compare at the state with
    // the velocities of momentum balance
    std::vector<double> y1m = y1;
    m1.solve_momentum(y1m.data());
    y2 = over_columns(m2, y1m);
    const auto b = m2.boundary_fluxes(y2.data());
    const auto b1 = m1.boundary_fluxes(y1m.data());
    ASSERT_EQ(b1.x_lo.size(), 1u);
    ASSERT_EQ(b1.x_hi.size(), 1u);
    EXPECT_TRUE(b1.y_lo.empty() && b1.y_hi.empty());
    const Axis ay(*s2.y_axis);
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const int cc = m2.cell(i, j);
        // fluidity rows: identical (the y terms vanish); momentum rows: the same flux sum, divided
        // in 2D by a larger coefficient sum (the interior y faces count), so the same sign and zeros
        const long r1 = AntiPlaneModel::iu(i), r2 = AntiPlaneModel::iu(cc);
        EXPECT_NEAR(F2[r2], F1[r1], 1e-11 * (std::abs(F1[r1]) + sc1[r1])) << "fluidity row, cell " << i << "," << j;
        const double m1r = F1[AntiPlaneModel::iw(i)], m2r = F2[AntiPlaneModel::iw(cc)];
        EXPECT_GT(m1r * m2r, 0.0) << "momentum row, cell " << i << "," << j;
        EXPECT_LE(std::abs(m2r), std::abs(m1r) * (1.0 + 1e-12)) << "momentum row, cell " << i << "," << j;
        EXPECT_NEAR(f2.mu[cc], f1.mu[i], 1e-12 * f1.mu[i]);
        EXPECT_NEAR(f2.I[cc], f1.I[i], 1e-12 * f1.I[i]);
        EXPECT_NEAR(f2.g_loc[cc], f1.g_loc[i], 1e-12 * (f1.g_loc[i] + 1e-300));
      }
      const double dy = ay.width(j);
      EXPECT_NEAR(b.x_lo[j], b1.x_lo[0] * dy, 1e-12 * std::abs(b1.x_lo[0] * dy));
      EXPECT_NEAR(b.x_hi[j], b1.x_hi[0] * dy, 1e-12 * std::abs(b1.x_hi[0] * dy));
      // the stress on a wall face does not depend on its extent
      EXPECT_NEAR(m2.boundary_shear_stress(y2.data(), Boundary::x_lo, j), m1.boundary_shear_stress(y1m.data(), Boundary::x_lo, 0),
                  1e-12 * std::abs(m1.boundary_shear_stress(y1m.data(), Boundary::x_lo, 0)));
    }
    for (double phi : b.y_lo) EXPECT_EQ(phi, 0.0);
    for (double phi : b.y_hi) EXPECT_EQ(phi, 0.0);

    // the steady 1D solution, replicated, is a steady 2D solution
    KinsolOptions opt;
    opt.ftol = 1e-12;
    std::vector<double> guess = y1;
    const KinsolResult r1 = steady_solve(m1, guess, opt, s1.material.t0);
    ASSERT_TRUE(r1.converged);
    EXPECT_LT(steady_residual_norm(m2, over_columns(m2, r1.y)), 1e-11) << "1D residual " << r1.residual_norm;
  }
}

TEST(TorqueBalance2D, BoundaryTorquesSumToZero) {
  const Material mat{};
  const double R_shaft = 0.005, R_S = 0.0475, R_out = 0.07, H = 0.02, omega0 = 0.02, width = mat.d;
  const double P_top = 5.0, G = 9.81;
  ModelSpec s;
  s.geometry = Geometry::axisymmetric;
  s.material = mat;
  s.x_axis = {R_shaft, R_out, 40, Cluster::interior, 2.0, R_S};
  s.y_axis = AxisSpec{0.0, H, 16, Cluster::low, 1.0, 0.0};
  const Axis ax(s.x_axis), ay(*s.y_axis);
  const int nx = ax.n(), ny = ay.n();
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) s.P.push_back(P_top + mat.phi * mat.drho * G * (H - ay.centres()[j]));
  s.P_min = 0.5 * mat.phi * mat.drho * G * mat.d;
  s.w_scale = omega0;
  s.w_bc.x_lo.assign(ny, {VB::velocity, omega0});
  s.w_bc.x_hi.assign(ny, {VB::velocity, 0.0});
  s.w_bc.y_hi.assign(nx, {VB::free, 0.0});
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
    s.w_bc.y_lo.push_back({VB::velocity, v});
    if (v > 0.0 && v < omega0) ++ramp_faces;
  }
  ASSERT_GE(ramp_faces, 1);
  s.g_bc.x_lo.assign(ny, {});
  s.g_bc.x_hi.assign(ny, {});
  s.g_bc.y_lo.assign(nx, {});
  s.g_bc.y_hi.assign(nx, {});
  const AntiPlaneModel m(s);

  // first guess: a vertical band at R_S, uniform fluidity of the band's order
  const double g_guess = 0.3 * omega0 * R_S / (10.0 * mat.d) / mat.mu_s;
  std::vector<double> y0(m.size());
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int c = m.cell(i, j);
      y0[AntiPlaneModel::iw(c)] = omega0 * 0.5 * std::erfc((ax.centres()[i] - R_S) / (0.25 * H));
      y0[AntiPlaneModel::iu(c)] = std::log(g_guess);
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
  for (int i = 0; i < nx; ++i) (s.w_bc.y_lo[i].value != 0.0 ? bottom_driven : bottom_still) += -2.0 * pi * b.y_lo[i];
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
