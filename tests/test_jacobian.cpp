// The analytic Jacobian of the anti-plane model against central finite differences
// (tests/support/jacobian_check.hpp), at perturbed (non-steady) states, for both forms and cj = 0
// and cj != 0:
//  - 1D: every scene and boundary condition of the shipped cases, and on specs built directly
//    the conditions and terms no shipped scene combines (traction and free walls in both
//    geometries, prescribed g, an active pressure floor, source terms, P vanishing at a free
//    surface or at a moving wall); the band (3, 3) holds.
//  - 2D: 5 x 4 grids stretched in both directions (Cluster::interior about a point in x,
//    Cluster::low in y): velocity conditions of different values on all four sides; the
//    split-bottom set-up (free top, ramped bottom); planar traction; axisymmetric traction on a
//    y face; prescribed g on some faces; an active pressure floor; body_force and g_source; the
//    reduced form with mu on both sides of mu_s. The sparsity pattern is well formed and holds
//    the Jacobian, and it is exactly the 5-point stencil of 2x2 blocks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <utility>

#include "ngf/config/config.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/scenes/scene.hpp"
#include "support/jacobian_check.hpp"

using namespace ngf;
using ngf::test::jacobian_error;

namespace {

using VB = VelocityBC;
using FB = FluidityBC;

// =============================================================================================
// 1D
// =============================================================================================

// A 1D model of a shipped scene at a perturbed, non-uniform state y (a model cannot be copied:
// it is built in place).
std::unique_ptr<AntiPlaneModel> model_for(std::string toml, std::vector<double>& y) {
  const CaseConfig c = load_case_text(toml + "[initial]\nkind = 'uniform'\ng = 0.05\n", "jac");
  const SceneGrid s = Scene::create(c)->discretize();
  y = s.y0;
  // a perturbed, non-uniform state
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::size_t k = 1; k < y.size(); k += 2) y[k] += 0.5 * u(rng);
  auto m = std::make_unique<AntiPlaneModel>(s.spec);
  m->solve_momentum(y.data());
  for (std::size_t k = 0; k < y.size(); k += 2) y[k] *= 1.0 + 0.02 * std::sin(0.7 * k) + 0.01 * u(rng);
  return m;
}

}  // namespace

struct JacCase {
  const char* name;
  const char* toml;
};

class JacobianTest : public ::testing::TestWithParam<JacCase> {};

TEST_P(JacobianTest, MatchesFiniteDifferences) {
  std::vector<double> y;
  const auto m = model_for(GetParam().toml, y);
  ASSERT_TRUE(m->one_dimensional());
  ASSERT_EQ(m->lower_bandwidth(), 3);
  for (double cj : {0.0, 3.7}) {
    if (!m->is_transient() && cj != 0.0) continue;
    const double e = jacobian_error(*m, y, cj);
    EXPECT_LT(e, 1e-4) << GetParam().name << " cj = " << cj;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, JacobianTest,
    ::testing::Values(
        JacCase{"planar_speed", "[case]\nscene='planar_shear'\n[grid]\nn=7\ncluster='both'\nbeta=2.0\n"},
        JacCase{"planar_stress_gravity",
                "[case]\nscene='planar_shear'\n[drive]\nkind='stress'\nwall_stress=0.6\n[pressure]\ngravity=true\nP_top=2.0\n[grid]\nn=6\n"},
        JacCase{"planar_gvalue", "[case]\nscene='planar_shear'\n[fluidity]\nbc_lo='value'\ng_lo=0.01\nbc_hi='value'\ng_hi=0.3\n[grid]\nn=5\n"},
        JacCase{"annular_speed", "[case]\nscene='annular'\n[grid]\nn=8\ncluster='low'\nbeta=1.5\n"},
        JacCase{"annular_torque", "[case]\nscene='annular'\n[drive]\nkind='torque'\ninner_torque=0.05\n[grid]\nn=6\n"},
        JacCase{"chute", "[case]\nscene='chute'\n[grid]\nn=7\n"},
        JacCase{"planar_reduced", "[case]\nscene='planar_shear'\nform='reduced'\n[grid]\nn=7\n"},
        JacCase{"annular_reduced", "[case]\nscene='annular'\nform='reduced'\n[grid]\nn=9\n"},
        JacCase{"chute_reduced_alpha1", "[case]\nscene='chute'\nform='reduced'\n[material]\nalpha=1.0\n[grid]\nn=6\n"},
        // the full pressure floor in a shipped scene (chute: P_min covers the top half grain)
        JacCase{"chute_full_floor", "[case]\nscene='chute'\n[pressure]\nfloor='full'\n[grid]\nn=7\ncluster='high'\nbeta=2\n"},
        JacCase{"planar_gravity_full_floor_reduced",
                "[case]\nscene='planar_shear'\nform='reduced'\n[pressure]\ngravity=true\nP_top=0.001\nfloor='full'\n[grid]\nn=7\ncluster='high'\nbeta=2\n"}),
    [](const auto& info) { return std::string(info.param.name); });

// Boundary conditions and terms that no shipped scene combines, on specs built directly:
// traction on a high axisymmetric wall and on a low planar wall, a free axisymmetric wall,
// prescribed g in axisymmetric geometry, an active pressure floor, an extra fluidity source and
// a momentum source, P vanishing at a free surface and at a moving wall (the face-pressure guard).
namespace {

std::unique_ptr<AntiPlaneModel> direct_model(Geometry geo, VelocityBC lo, VelocityBC hi, FluidityBC glo, FluidityBC ghi,
                                             Form form, bool floor_active, bool sources, double P_top,
                                             std::vector<double>& y, bool full_floor = false) {
  ModelSpec s;
  s.geometry = geo;
  s.form = form;
  const int n = 7;
  s.x_axis = {geo == Geometry::axisymmetric ? 0.02 : 0.0, geo == Geometry::axisymmetric ? 0.05 : 0.03, n, Cluster::both, 1.5};
  const Axis ax(s.x_axis);
  for (int i = 0; i < n; ++i) s.P.push_back(P_top + 400.0 * (ax.hi() - ax.centres()[i]));
  s.P_min = floor_active ? 25.0 : 0.0;  // above P in the top cells when active
  s.floor_everywhere = full_floor;      // pressure.floor = "full": also in P/g and tau/P
  if (sources) {
    for (int i = 0; i < n; ++i) {
      s.body_force.push_back(3.0 + std::sin(i));
      s.g_source.push_back(1e-3 * (1.0 + 0.5 * std::cos(i)));
    }
  }
  s.w_bc.x_lo = {lo};
  s.w_bc.x_hi = {hi};
  s.g_bc.x_lo = {glo};
  s.g_bc.x_hi = {ghi};
  s.w_scale = 1e-3;
  auto m = std::make_unique<AntiPlaneModel>(s);
  y.assign(2 * n, 0.0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < n; ++i) y[AntiPlaneModel::iu(i)] = std::log(0.05) + 0.4 * u(rng);
  m->solve_momentum(y.data());
  for (int i = 0; i < n; ++i) y[AntiPlaneModel::iw(i)] *= 1.0 + 0.02 * u(rng);
  return m;
}

TEST(JacobianDirect, BoundaryConditionsAndTermsNotInShippedScenes) {
  struct C {
    const char* name;
    Geometry geo;
    VB lo, hi;
    FB glo, ghi;
    Form form;
    bool floor, sources;
    double P_top = 20.0;  // P at hi: 0 puts a free surface (or a moving wall, the guard) where P vanishes
  };
  const C cases[] = {
      {"axi_traction_high", Geometry::axisymmetric, {VB::velocity, 0.0}, {VB::traction, 8.0}, {}, {}, Form::dynamic, false, false},
      {"planar_traction_low", Geometry::planar, {VB::traction, -6.0}, {VB::velocity, 0.0}, {}, {}, Form::dynamic, false, false},
      {"axi_free_high", Geometry::axisymmetric, {VB::velocity, 0.01}, {VB::free, 0.0}, {}, {}, Form::dynamic, false, true},
      {"axi_value_g", Geometry::axisymmetric, {VB::velocity, 0.01}, {VB::velocity, 0.0}, {FB::dirichlet, 0.2},
       {FB::dirichlet, 0.01}, Form::dynamic, false, false},
      {"planar_floor_sources", Geometry::planar, {VB::velocity, 0.0}, {VB::velocity, 1e-3}, {}, {}, Form::dynamic, true, true},
      {"axi_reduced_floor_sources", Geometry::axisymmetric, {VB::velocity, 0.01}, {VB::velocity, 0.0}, {FB::dirichlet, 0.1}, {},
       Form::reduced, true, true},
      {"planar_free_surface_P0", Geometry::planar, {VB::velocity, 0.0}, {VB::free, 0.0}, {FB::dirichlet, 0.0}, {},
       Form::dynamic, true, true, 0.0},
      {"planar_moving_wall_P0", Geometry::planar, {VB::velocity, 0.0}, {VB::velocity, 1e-3}, {}, {}, Form::reduced, true,
       false, 0.0},
  };
  for (const C& c : cases) {
    for (bool full : {false, true}) {
      if (full && !c.floor) continue;  // the floor reading matters only where the floor is active
      SCOPED_TRACE(std::string(c.name) + (full ? " (pressure.floor = full)" : ""));
      std::vector<double> y;
      const auto m = direct_model(c.geo, c.lo, c.hi, c.glo, c.ghi, c.form, c.floor, c.sources, c.P_top, y, full);
      for (double cj : {0.0, 2.5}) EXPECT_LT(jacobian_error(*m, y, cj), 1e-4) << c.name << " cj = " << cj;
    }
  }
}

}  // namespace

// =============================================================================================
// 2D
// =============================================================================================

namespace {

struct JacCase2D {
  std::string name;
  Geometry geometry = Geometry::axisymmetric;
  Form form = Form::dynamic;
  bool floor = false;    // P_min above P in the top cells
  bool full_floor = false;  // pressure.floor = "full" (P_min also in P/g and tau/P)
  bool sources = false;  // body_force and g_source
  bool expect_crossing = false;  // mu on both sides of mu_s at the test state (asserted)
  std::function<void(ModelSpec&)> bcs;  // boundary conditions on top of the defaults
};

// 5 x 4 cells, stretched in both directions; P varies in both directions.
ModelSpec jac_spec(const JacCase2D& jc) {
  ModelSpec s;
  const bool axi = jc.geometry == Geometry::axisymmetric;
  s.geometry = jc.geometry;
  s.form = jc.form;
  s.x_axis = axi ? AxisSpec{0.01, 0.07, 5, Cluster::interior, 2.0, 0.045} : AxisSpec{0.0, 0.04, 5, Cluster::interior, 2.0, 0.015};
  s.y_axis = AxisSpec{0.0, axi ? 0.03 : 0.02, 4, Cluster::low, 1.5, 0.0};
  const Axis ax(s.x_axis), ay(*s.y_axis);
  const int nx = ax.n(), ny = ay.n();
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double sx = (ax.centres()[i] - ax.lo()) / (ax.hi() - ax.lo());
      const double ty = (ay.centres()[j] - ay.lo()) / (ay.hi() - ay.lo());
      s.P.push_back(4.0 + 30.0 * (1.0 - ty) + 5.0 * sx);
    }
  s.P_min = jc.floor ? 12.0 : 0.0;
  s.floor_everywhere = jc.full_floor;
  if (jc.sources) {
    for (int c = 0; c < nx * ny; ++c) {
      s.body_force.push_back((axi ? 2e-3 : 3.0) * (1.0 + 0.5 * std::sin(c)));
      s.g_source.push_back(1e-2 * (1.0 + 0.5 * std::cos(c)));
    }
  }
  s.w_scale = axi ? 0.02 : 1e-3;
  s.w_bc.x_lo.assign(ny, {VB::velocity, s.w_scale});
  s.w_bc.x_hi.assign(ny, {VB::velocity, 0.0});
  s.w_bc.y_lo.assign(nx, {VB::velocity, 0.0});
  s.w_bc.y_hi.assign(nx, {VB::velocity, 0.0});
  s.g_bc.x_lo.assign(ny, {});
  s.g_bc.x_hi.assign(ny, {});
  s.g_bc.y_lo.assign(nx, {});
  s.g_bc.y_hi.assign(nx, {});
  if (jc.bcs) jc.bcs(s);
  return s;
}

// A perturbed, non-steady state: a smooth shear band plus noise in w, noisy ln g.
std::vector<double> jac_state(const AntiPlaneModel& m) {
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
      y[AntiPlaneModel::iw(c)] = sp.w_scale * (0.5 * std::erfc(3.0 * (sx - 0.5)) * (1.0 - 0.3 * ty) + 0.2 * u(rng));
      y[AntiPlaneModel::iu(c)] = std::log(g0) + 0.5 * u(rng);
    }
  return y;
}

std::ostream& operator<<(std::ostream& os, const JacCase2D& c) { return os << c.name; }

JacCase2D named(std::string name) {
  JacCase2D c;
  c.name = std::move(name);
  return c;
}

std::vector<JacCase2D> jac_cases() {
  std::vector<JacCase2D> v;
  const double w0 = 0.02;  // axisymmetric drive (rad/s)
  auto split_bottom = [w0](ModelSpec& s) {
    const int nx = static_cast<int>(s.w_bc.y_lo.size());
    s.w_bc.x_lo.assign(s.w_bc.x_lo.size(), {VB::velocity, w0});
    s.w_bc.x_hi.assign(s.w_bc.x_hi.size(), {VB::velocity, 0.0});
    s.w_bc.y_hi.assign(nx, {VB::free, 0.0});
    const double ramp[5] = {1.0, 1.0, 0.6, 0.1, 0.0};
    for (int i = 0; i < nx; ++i) s.w_bc.y_lo[i] = {VB::velocity, w0 * ramp[std::min(i, 4)]};
  };
  {
    JacCase2D c = named("axi_velocity_four_sides");
    c.bcs = [w0](ModelSpec& s) {
      for (std::size_t j = 0; j < s.w_bc.x_lo.size(); ++j) s.w_bc.x_lo[j] = {VB::velocity, w0 * (1.0 + 0.05 * j)};
      for (std::size_t j = 0; j < s.w_bc.x_hi.size(); ++j) s.w_bc.x_hi[j] = {VB::velocity, -0.2 * w0 + 0.01 * w0 * j};
      for (std::size_t i = 0; i < s.w_bc.y_lo.size(); ++i) s.w_bc.y_lo[i] = {VB::velocity, w0 * (0.5 - 0.1 * i)};
      for (std::size_t i = 0; i < s.w_bc.y_hi.size(); ++i) s.w_bc.y_hi[i] = {VB::velocity, 0.7 * w0 + 0.02 * w0 * i};
    };
    v.push_back(c);
  }
  {
    JacCase2D c = named("axi_split_bottom");
    c.bcs = split_bottom;
    v.push_back(c);
  }
  {
    JacCase2D c = named("planar_traction_xlo");
    c.geometry = Geometry::planar;
    c.bcs = [](ModelSpec& s) {
      for (std::size_t j = 0; j < s.w_bc.x_lo.size(); ++j) s.w_bc.x_lo[j] = {VB::traction, -2.0 - 0.3 * j};
      s.w_bc.y_lo.assign(s.w_bc.y_lo.size(), {VB::velocity, 1e-3});
      s.w_bc.y_hi.assign(s.w_bc.y_hi.size(), {VB::free, 0.0});
    };
    v.push_back(c);
  }
  {
    JacCase2D c = named("axi_traction_top_g_dirichlet");
    c.bcs = [split_bottom](ModelSpec& s) {
      split_bottom(s);
      for (std::size_t i = 0; i < s.w_bc.y_hi.size(); ++i) s.w_bc.y_hi[i] = {VB::traction, 0.5 + 0.1 * i};
      for (std::size_t i = 0; i < s.g_bc.y_lo.size(); ++i) s.g_bc.y_lo[i] = {FB::dirichlet, 0.2 + 0.1 * i};
      for (std::size_t j = 0; j < s.g_bc.x_hi.size(); ++j) s.g_bc.x_hi[j] = {FB::dirichlet, 0.05 * (1.0 + j)};
      s.g_bc.y_hi[2] = {FB::dirichlet, 1.0};
    };
    v.push_back(c);
  }
  {
    JacCase2D c = named("axi_split_bottom_floor_sources");
    c.floor = true;
    c.sources = true;
    c.bcs = split_bottom;
    v.push_back(c);
  }
  {
    JacCase2D c = named("planar_floor_sources_g_dirichlet");
    c.geometry = Geometry::planar;
    c.floor = true;
    c.sources = true;
    c.bcs = [](ModelSpec& s) {
      for (std::size_t j = 0; j < s.g_bc.x_lo.size(); ++j) s.g_bc.x_lo[j] = {FB::dirichlet, 0.3 + 0.2 * j};
      s.g_bc.y_hi[1] = {FB::dirichlet, 0.0};  // g = 0 on one face (rough wall)
    };
    v.push_back(c);
  }
  {
    JacCase2D c = named("axi_reduced_split_bottom_floor_g_dirichlet");
    c.form = Form::reduced;
    c.floor = true;
    c.expect_crossing = true;
    c.bcs = [split_bottom](ModelSpec& s) {
      split_bottom(s);
      for (std::size_t j = 0; j < s.g_bc.x_hi.size(); ++j) s.g_bc.x_hi[j] = {FB::dirichlet, 0.1};
    };
    v.push_back(c);
  }
  {
    JacCase2D c = named("planar_reduced_traction_sources");
    c.geometry = Geometry::planar;
    c.form = Form::reduced;
    c.sources = true;
    c.expect_crossing = true;
    c.bcs = [](ModelSpec& s) {
      for (std::size_t j = 0; j < s.w_bc.x_hi.size(); ++j) s.w_bc.x_hi[j] = {VB::traction, 1.5 + 0.2 * j};
      s.w_bc.y_hi.assign(s.w_bc.y_hi.size(), {VB::free, 0.0});
      s.g_bc.y_lo.assign(s.g_bc.y_lo.size(), {FB::dirichlet, 0.4});
    };
    v.push_back(c);
  }
  // every case with an active floor again with the full floor reading
  const std::size_t n = v.size();
  for (std::size_t k = 0; k < n; ++k)
    if (v[k].floor) {
      JacCase2D c = v[k];
      c.name += "_full_floor";
      c.full_floor = true;
      v.push_back(c);
    }
  return v;
}

class Jacobian2D : public ::testing::TestWithParam<JacCase2D> {};

TEST_P(Jacobian2D, MatchesFiniteDifferencesInsidePattern) {
  const JacCase2D& jc = GetParam();
  const AntiPlaneModel m(jac_spec(jc));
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
                         [](const ::testing::TestParamInfo<JacCase2D>& info) { return info.param.name; });

// Stencil of the pattern: each row holds exactly the two unknowns of the cell and of each
// neighbour that exists (5-point stencil of 2x2 blocks).
TEST(Jacobian2DPattern, FivePointStencilOfBlocks) {
  JacCase2D jc = named("pattern");
  const AntiPlaneModel m(jac_spec(jc));
  std::vector<long> rp, cols;
  m.sparsity(rp, cols);
  for (int j = 0; j < m.ny(); ++j)
    for (int i = 0; i < m.nx(); ++i) {
      const int c = m.cell(i, j);
      std::set<long> want;
      auto add_cell = [&](int ii, int jj) {
        if (ii < 0 || jj < 0 || ii >= m.nx() || jj >= m.ny()) return;
        want.insert(AntiPlaneModel::iw(m.cell(ii, jj)));
        want.insert(AntiPlaneModel::iu(m.cell(ii, jj)));
      };
      add_cell(i, j);
      add_cell(i - 1, j);
      add_cell(i + 1, j);
      add_cell(i, j - 1);
      add_cell(i, j + 1);
      for (long row : {AntiPlaneModel::iw(c), AntiPlaneModel::iu(c)}) {
        const std::set<long> got(cols.begin() + rp[row], cols.begin() + rp[row + 1]);
        EXPECT_EQ(got, want) << "row " << row;
      }
    }
}

}  // namespace
