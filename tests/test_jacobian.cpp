// The analytic Jacobian of the anti-plane model against central finite differences, for every
// scene, boundary condition and both forms, at perturbed (non-steady) states.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "ngf/config/case.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/scenes/scene.hpp"

using namespace ngf;

namespace {

class DenseSink final : public JacobianSink {
 public:
  explicit DenseSink(long n) : n_(n), a_(n * n, 0.0) {}
  void add(long r, long c, double v) override { a_[r * n_ + c] += v; }
  double operator()(long r, long c) const { return a_[r * n_ + c]; }

 private:
  long n_;
  std::vector<double> a_;
};

// Max relative error of the analytic Jacobian against central differences.
double jacobian_error(const AntiPlaneModel& m, std::vector<double> y, double cj) {
  const long N = m.size();
  std::vector<double> yp(N, 0.0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& v : yp) v = 0.1 * u(rng);
  DenseSink J(N);
  m.jacobian(0.0, cj, y.data(), yp.data(), J);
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
    m.residual(0.0, y.data(), ypp.data(), Fp.data());
    y[k] = y0 - h;
    ypm = yp;
    ypm[k] -= cj * h;
    m.residual(0.0, y.data(), ypm.data(), Fm.data());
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
      if (std::abs(r - k) > 3) {
        EXPECT_EQ(J(r, k), 0.0) << "entry outside the band at " << r << "," << k;
      }
    }
  }
  return worst;
}

AntiPlaneModel model_for(std::string toml, std::vector<double>& y) {
  Case c = Case::from_string(toml + "[initial]\nkind = 'uniform'\ng = 0.05\n", "jac");
  SceneSetup s = build_scene(c);
  y = s.y0;
  // a perturbed, non-uniform state
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::size_t k = 1; k < y.size(); k += 2) y[k] += 0.5 * u(rng);
  AntiPlaneModel m(s.spec);
  m.solve_momentum(y.data());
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
  const AntiPlaneModel m = model_for(GetParam().toml, y);
  for (double cj : {0.0, 3.7}) {
    if (!m.is_transient() && cj != 0.0) continue;
    const double e = jacobian_error(m, y, cj);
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
        JacCase{"chute_reduced_alpha1", "[case]\nscene='chute'\nform='reduced'\n[material]\nalpha=1.0\n[grid]\nn=6\n"}),
    [](const auto& info) { return std::string(info.param.name); });

// Boundary conditions and terms that no shipped scene combines, on specs built directly:
// traction on a high axisymmetric wall and on a low planar wall, a free axisymmetric wall,
// prescribed g in axisymmetric geometry, an active pressure floor, an extra fluidity source and
// a momentum source.
namespace {

AntiPlaneModel direct_model(Geometry geo, VelocityBC lo, VelocityBC hi, FluidityBC glo, FluidityBC ghi, Form form,
                            bool floor_active, bool sources, std::vector<double>& y) {
  AntiPlaneSpec s;
  s.geometry = geo;
  s.form = form;
  const int n = 7;
  s.axis = {geo == Geometry::axisymmetric ? 0.02 : 0.0, geo == Geometry::axisymmetric ? 0.05 : 0.03, n, Cluster::both, 1.5};
  const Axis ax(s.axis);
  for (int i = 0; i < n; ++i) s.P.push_back(20.0 + 400.0 * (ax.hi() - ax.centres()[i]));
  s.P_min = floor_active ? 25.0 : 0.0;  // above P in the top cells when active
  if (sources) {
    for (int i = 0; i < n; ++i) {
      s.body_force.push_back(3.0 + std::sin(i));
      s.g_source.push_back(1e-3 * (1.0 + 0.5 * std::cos(i)));
    }
  }
  s.w_lo = lo;
  s.w_hi = hi;
  s.g_lo = glo;
  s.g_hi = ghi;
  s.w_scale = 1e-3;
  AntiPlaneModel m(s);
  y.assign(2 * n, 0.0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < n; ++i) y[AntiPlaneModel::iu(i)] = std::log(0.05) + 0.4 * u(rng);
  m.solve_momentum(y.data());
  for (int i = 0; i < n; ++i) y[AntiPlaneModel::iw(i)] *= 1.0 + 0.02 * u(rng);
  return m;
}

}  // namespace

TEST(JacobianDirect, BoundaryConditionsAndTermsNotInShippedScenes) {
  using VB = VelocityBC;
  using FB = FluidityBC;
  struct C {
    const char* name;
    Geometry geo;
    VB lo, hi;
    FB glo, ghi;
    Form form;
    bool floor, sources;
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
  };
  for (const C& c : cases) {
    SCOPED_TRACE(c.name);
    std::vector<double> y;
    const AntiPlaneModel m = direct_model(c.geo, c.lo, c.hi, c.glo, c.ghi, c.form, c.floor, c.sources, y);
    for (double cj : {0.0, 2.5}) EXPECT_LT(jacobian_error(m, y, cj), 1e-4) << c.name << " cj = " << cj;
  }
}
