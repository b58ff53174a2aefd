// Steady solves near the onset of flow (docs/model.md section 6, no-flow states).
//
//  1. The linear stability of g = 0 (model/linear_stability.hpp): lambda_h and the mode against
//     Eigen's dense symmetric solver on random small stretched grids (planar and axisymmetric,
//     zero flux and g = 0 walls), the operator assembled independently from the model's own
//     Laplacian (laplacian_over_g) and checked to be symmetric in the cell-volume inner product;
//     a mode that decays below 1e-80 keeps every entry to relative accuracy (the twisted
//     factorisation), where the decay ratio of the discrete recurrence is known exactly; the
//     chute's continuous H_stop recovered at order 2 by root finding on H.
#include <gtest/gtest.h>
#include <fmt/core.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"
#include "ngf/discretization/operators.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/model/linear_stability.hpp"
#include "ngf/scenes/local_limit.hpp"
#include "ngf/scenes/scene.hpp"

using namespace ngf;

namespace {

using FB = FluidityBC;

// A 1D spec on [lo, hi] with the given fluidity walls; velocity wall at the low end.
ModelSpec spec_1d(Geometry geo, const AxisSpec& ax, FB lo, FB hi, const Material& m) {
  ModelSpec s;
  s.geometry = geo;
  s.x_axis = ax;
  s.material = m;
  s.P.assign(ax.n, 50.0);
  s.w_bc.x_lo = {{VelocityBC::velocity, 0.0}};
  s.w_bc.x_hi = {{VelocityBC::traction, 1.0}};
  s.g_bc.x_lo = {lo};
  s.g_bc.x_hi = {hi};
  return s;
}

// The dense operator L g = A^2 d^2 lap(g) + (mu - mu_s) g from the model's own Laplacian
// (lap(g)_c = g_c laplacian_over_g), column by column: L e_j = L(1 + e_j) - L(1).
Eigen::MatrixXd dense_operator(const AntiPlaneModel& model, const std::vector<double>& mu) {
  const int n = model.cells();
  const Material& m = model.spec().material;
  const std::vector<FB> gbc = model.grid().flatten(model.spec().g_bc);
  auto apply = [&](const std::vector<double>& g) {
    Eigen::VectorXd out(n);
    for (int c = 0; c < n; ++c)
      out[c] = m.A * m.A * m.d * m.d * g[c] * laplacian_over_g(model.grid(), gbc, g.data(), c).value + (mu[c] - m.mu_s) * g[c];
    return out;
  };
  const std::vector<double> ones(n, 1.0);
  const Eigen::VectorXd base = apply(ones);
  Eigen::MatrixXd L(n, n);
  for (int j = 0; j < n; ++j) {
    std::vector<double> g = ones;
    g[j] += 1.0;
    L.col(j) = apply(g) - base;
  }
  return L;
}

// The chute of cases/chute.toml with H and cells (and a stretching: cluster, beta).
using Stretch = std::pair<Cluster, double>;
std::vector<std::string> chute_sets(double H, int n, Stretch st = {Cluster::none, 0.0}) {
  return {fmt::format("geometry.H={:.17g}", H), fmt::format("grid.n={}", n),
          "grid.cluster=\"" + to_string(st.first) + "\"", fmt::format("grid.beta={}", st.second)};
}

double chute_h_stop(const Material& m, double theta_deg) {
  return 0.5 * std::numbers::pi * m.A * m.d / std::sqrt(std::tan(theta_deg * std::numbers::pi / 180.0) - m.mu_s);
}

// lambda_h of the chute of thickness H on n cells.
double chute_lambda(double H, int n, Stretch st) {
  const SceneGrid sg = Scene::create(load_case_file("cases/chute.toml", chute_sets(H, n, st)))->discretize();
  const AntiPlaneModel model(sg.spec);
  return leading_mode(model, local_solution(sg.spec).mu).lambda;
}

// The discrete onset of the chute on n cells: lambda_h(H) = 0 by bisection.
double chute_discrete_onset(int n, double H_stop, Stretch st = {Cluster::none, 0.0}) {
  double lo = 0.5 * H_stop, hi = 2.0 * H_stop;
  EXPECT_LT(chute_lambda(lo, n, st), 0.0);
  EXPECT_GT(chute_lambda(hi, n, st), 0.0);
  while (hi - lo > 1e-14 * H_stop) {
    const double mid = 0.5 * (lo + hi);
    (chute_lambda(mid, n, st) > 0.0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

// ------------------------------------------------------------ 1. linear stability of g = 0

TEST(LinearStability, LeadingModeMatchesTheDenseSymmetricSolverOnRandomStretchedGrids) {
  std::mt19937 rng(20261214);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    SCOPED_TRACE(trial);
    const Geometry geo = trial % 2 ? Geometry::axisymmetric : Geometry::planar;
    const int n = 3 + static_cast<int>(u(rng) * 40);
    const Cluster cl = std::array{Cluster::none, Cluster::low, Cluster::high, Cluster::both}[trial % 4];
    const double lo = geo == Geometry::axisymmetric ? 0.005 + 0.02 * u(rng) : 0.0;
    const AxisSpec ax{lo, lo + 0.005 + 0.05 * u(rng), n, cl, cl == Cluster::none ? 0.0 : 3.0 * u(rng)};
    Material m;
    m.A = 0.2 + 0.6 * u(rng);
    m.mu_s = 0.1 + 0.3 * u(rng);
    const FB lo_bc = u(rng) < 0.5 ? FB{} : FB{FB::dirichlet, 0.0}, hi_bc = u(rng) < 0.5 ? FB{} : FB{FB::dirichlet, 0.0};
    const AntiPlaneModel model(spec_1d(geo, ax, lo_bc, hi_bc, m));
    std::vector<double> mu(n);
    for (double& v : mu) v = m.mu_s * (0.3 + 1.4 * u(rng));

    const Eigen::MatrixXd L = dense_operator(model, mu);
    Eigen::VectorXd V(n);
    for (int c = 0; c < n; ++c) V[c] = model.grid().fluidity_volume(c);
    const Eigen::MatrixXd VL = V.asDiagonal() * L;
    const double scale = VL.cwiseAbs().maxCoeff();
    EXPECT_LT((VL - VL.transpose()).cwiseAbs().maxCoeff(), 1e-13 * scale) << "L is not symmetric in the V inner product";
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (VL + VL.transpose()), Eigen::MatrixXd(V.asDiagonal()));
    ASSERT_EQ(es.info(), Eigen::Success);
    const double lambda_ref = es.eigenvalues()[n - 1];
    Eigen::VectorXd phi_ref = es.eigenvectors().col(n - 1);
    phi_ref /= phi_ref.cwiseAbs().maxCoeff() * (phi_ref.sum() < 0 ? -1.0 : 1.0);

    const OnsetMode om = leading_mode(model, mu);
    const double norm = L.cwiseAbs().rowwise().sum().maxCoeff();
    EXPECT_NEAR(om.lambda, lambda_ref, 1e-12 * norm);
    EXPECT_LE(std::abs(om.lambda - lambda_ref), om.lambda_error + 1e-13 * norm) << "the round-off bound is too small";
    EXPECT_LT(om.lambda_error, 1e-12 * norm);
    ASSERT_EQ(static_cast<int>(om.mode.size()), n);
    for (int c = 0; c < n; ++c) {
      EXPECT_GT(om.mode[c], 0.0);
      EXPECT_NEAR(om.mode[c], phi_ref[c], 1e-9) << "cell " << c;
      EXPECT_NEAR(std::log(om.mode[c]), om.log_mode[c], 1e-12);
    }
  }
}

// A mode confined to the first cells that decays below 1e-80 in a sub-yield region of
// constant coefficients: there the eigenvector obeys e x_(i-1) + (d - lambda) x_i + e x_(i+1) = 0,
// whose decaying solution has the ratio r = the smaller root of e r^2 + (d - lambda) r + e = 0.
TEST(LinearStability, DeeplyDecayingModeKeepsRelativeAccuracy) {
  const int n = 400;
  SymTridiagonal T;
  T.diag.assign(n, -3.0);  // e = 1, d = -3 below yield
  T.off.assign(n - 1, 1.0);
  for (int i = 0; i < 5; ++i) T.diag[i] = 2.0;  // an unstable patch at the start
  const LeadingEigen e = leading_eigen(T);
  EXPECT_GT(e.lambda, 0.0);
  const double b = T.diag[n / 2] - e.lambda;  // < -2: r^2 + b r + 1 = 0 has two positive roots
  const double r_small = (-b - std::sqrt(b * b - 4.0)) / 2.0;
  // from cell 20 to cell n / 2: the mode falls by exactly r_small per cell (to relative 1e-10)
  for (int i = 20; i < n / 2; ++i) EXPECT_NEAR(e.log_mode[i + 1] - e.log_mode[i], std::log(r_small), 1e-10) << i;
  EXPECT_LT(e.log_mode[n / 2], std::log(1e-80));
  for (double v : e.log_mode) EXPECT_TRUE(std::isfinite(v));
  // the residual of the eigen equation row by row, relative to the row's terms
  for (int i = 1; i + 1 < n / 2; ++i) {
    const double xm = std::exp(e.log_mode[i - 1] - e.log_mode[i]), xp = std::exp(e.log_mode[i + 1] - e.log_mode[i]);
    EXPECT_NEAR(T.off[i - 1] * xm + (T.diag[i] - e.lambda) + T.off[i] * xp, 0.0, 1e-12 * (std::abs(T.diag[i]) + 2.0)) << i;
  }
}

TEST(LinearStability, RefusesA2dModelAndAReducibleMatrix) {
  SymTridiagonal T{{1.0, 2.0}, {0.0}};
  EXPECT_THROW(leading_eigen(T), std::invalid_argument);
  ModelSpec s = spec_1d(Geometry::planar, {0.0, 0.01, 4}, {}, {}, Material{});
  s.y_axis = AxisSpec{0.0, 0.01, 3};
  s.P.assign(12, 50.0);
  s.w_bc.x_lo.assign(3, {VelocityBC::velocity, 0.0});
  s.w_bc.x_hi.assign(3, {VelocityBC::free, 0.0});
  s.w_bc.y_lo.assign(4, {VelocityBC::free, 0.0});
  s.w_bc.y_hi.assign(4, {VelocityBC::free, 0.0});
  s.g_bc.x_lo.assign(3, {});
  s.g_bc.x_hi.assign(3, {});
  s.g_bc.y_lo.assign(4, {});
  s.g_bc.y_hi.assign(4, {});
  const AntiPlaneModel m2(s);
  EXPECT_THROW(leading_mode(m2, std::vector<double>(12, 0.2)), std::invalid_argument);
}

// The discrete onset of the chute (g = 0 at the base, zero flux at the free surface, mu =
// tan(theta)) converges to (pi/2) A d / sqrt(tan(theta) - mu_s) at order 2, uniform and stretched
// (measured: below H_stop on uniform grids and cells clustered at the base, above it with cells
// clustered at the free surface).
TEST(LinearStability, ChuteOnsetConvergesToHStopAtOrderTwo) {
  const CaseConfig c = load_case_file("cases/chute.toml");
  const double H_stop = chute_h_stop(c.material, c.geometry.theta_deg);
  for (Stretch st : {Stretch{Cluster::none, 0.0}, Stretch{Cluster::low, 2.0}, Stretch{Cluster::high, 2.0}}) {
    SCOPED_TRACE(to_string(st.first));
    std::vector<double> err;
    for (int n : {20, 40, 80, 160}) err.push_back(std::abs(chute_discrete_onset(n, H_stop, st) / H_stop - 1.0));
    for (std::size_t k = 0; k + 1 < err.size(); ++k) {
      const double order = std::log2(err[k] / err[k + 1]);
      EXPECT_NEAR(order, 2.0, 0.05) << "errors " << err[k] << " -> " << err[k + 1];
    }
    EXPECT_LT(err.back(), 1e-4);
  }
}
