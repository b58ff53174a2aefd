// Steady solves near the onset of flow (docs/model.md section 6, no-flow states).
//
//  1. The linear stability of g = 0 (model/linear_stability.hpp): lambda_h and the mode against
//     Eigen's dense symmetric solver on random small stretched grids (planar and axisymmetric,
//     zero flux and g = 0 walls), the operator assembled independently from the model's own
//     Laplacian (laplacian_over_g) and checked to be symmetric in the cell-volume inner product;
//     a mode that decays below 1e-80 keeps every entry to relative accuracy (the twisted
//     factorisation), where the decay ratio of the discrete recurrence is known exactly; the
//     chute's continuous H_stop recovered at order 2 by root finding on H.
//  2. Stress-fixed scenes at and near the onset: a chute at H/H_stop - 1 = 1e-5 ... 1e-2 on 200
//     and 400 cells ends converged (max g growing with the distance from onset, and tending to
//     the one-mode Galerkin amplitude a ~ lambda^(1/alpha)) where lambda_h > 0, or with the
//     onset message where lambda_h <= 0; planar shear at a wall stress ratio of exactly mu_s
//     fails at once with the onset message (nothing solved), at mu_s (1 + 1e-3) converges; an
//     annulus driven by a torque just above and at its onset: converged / a message in terms of
//     the torque, never of a chute; both forms; a transient below onset still arrests.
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
#include "ngf/errors.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/model/linear_stability.hpp"
#include "ngf/scenes/local_limit.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/sim/simulation.hpp"

using namespace ngf;

namespace {

using FB = FluidityBC;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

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

// ------------------------------------------------------------ 2. stress-fixed scenes near onset

namespace {

CaseConfig case_of(const std::string& file, const std::vector<std::string>& sets) {
  return load_case_file("cases/" + file, sets);
}

// lambda_h, the mode and the Galerkin amplitude of a case on its grid.
struct Linear {
  OnsetMode mode;
  double amplitude = 0.0;
};
Linear linear_of(const CaseConfig& c) {
  const SceneGrid sg = Scene::create(c)->discretize();
  const AntiPlaneModel model(sg.spec);
  const std::vector<double> mu = local_solution(sg.spec).mu;
  Linear l;
  l.mode = leading_mode(model, mu);
  l.amplitude = galerkin_amplitude(model, mu, l.mode);
  return l;
}

// The SolverError of a run that must fail (an empty what() when it succeeded).
SolverError failure_of(const CaseConfig& c) {
  try {
    (void)Simulation(c).run();
  } catch (const SolverError& e) {
    return e;
  }
  return SolverError("");
}

std::vector<std::string> planar_stress(double wall_stress) {
  return {"drive.kind=\"stress\"", "drive.wall_speed=nan", fmt::format("drive.wall_stress={:.17g}", wall_stress)};
}
std::vector<std::string> annular_torque(double torque) {
  return {"drive.kind=\"torque\"", "drive.inner_speed=nan", fmt::format("drive.inner_torque={:.17g}", torque)};
}

}  // namespace

// A chute just above H_stop: converged where the discrete lambda_h > 0, with max g growing with
// the distance from onset and tending to the one-mode Galerkin amplitude (its relative error
// falling with lambda_h); else the onset message with the discrete and the continuous onset.
TEST(NearOnset, ChuteJustAboveHStop) {
  const CaseConfig base = load_case_file("cases/chute.toml");
  const double H_stop = chute_h_stop(base.material, base.geometry.theta_deg);
  for (int n : {200, 400}) {
    double g_prev = 0.0;
    std::vector<double> galerkin_err;
    for (double delta : {1e-5, 1e-4, 1e-3, 1e-2}) {
      SCOPED_TRACE(fmt::format("n = {}, H/H_stop - 1 = {:g}", n, delta));
      const CaseConfig c = load_case_file("cases/chute.toml", chute_sets(H_stop * (1.0 + delta), n));
      const Linear lin = linear_of(c);
      if (!lin.mode.unstable()) {
        const SolverError e = failure_of(c);
        EXPECT_TRUE(contains(e.what(), "no flowing steady state")) << e.what();
        EXPECT_TRUE(contains(e.advice(), "within the discretisation error of onset")) << e.advice();
        EXPECT_TRUE(contains(e.advice(), "the continuous H_stop")) << e.advice();
        continue;
      }
      const RunResult r = Simulation(c).run();
      EXPECT_TRUE(r.converged);
      EXPECT_EQ(r.state, EndState::steady);
      const double g_max = r.summary.at("max_g_per_s").get<double>();
      EXPECT_GT(g_max, g_prev);
      g_prev = g_max;
      galerkin_err.push_back(std::abs(g_max / lin.amplitude - 1.0));
    }
    ASSERT_GE(galerkin_err.size(), 3u);
    for (std::size_t k = 0; k + 1 < galerkin_err.size(); ++k) EXPECT_LT(galerkin_err[k], galerkin_err[k + 1]);
    EXPECT_LT(galerkin_err.front(), 1e-2);
  }
}

TEST(NearOnset, ChuteBelowTheDiscreteOnsetOfACoarseGrid) {
  // 20 cells clustered at the free surface put the discrete onset ~2e-4 above H_stop: H = H_stop
  // (1 + 1e-5) is below it
  const CaseConfig base = load_case_file("cases/chute.toml");
  const double H_stop = chute_h_stop(base.material, base.geometry.theta_deg);
  const Stretch st{Cluster::high, 2.0};
  const CaseConfig c = load_case_file("cases/chute.toml", chute_sets(H_stop * (1.0 + 1e-5), 20, st));
  ASSERT_FALSE(linear_of(c).mode.unstable());
  const SolverError e = failure_of(c);
  EXPECT_TRUE(contains(e.what(), "nothing was solved")) << e.what();
  EXPECT_TRUE(contains(e.advice(), "on this grid (20 cells) the onset of flow is at H = ")) << e.advice();
  EXPECT_TRUE(contains(e.advice(), "within the discretisation error of onset")) << e.advice();
  EXPECT_TRUE(contains(e.advice(), fmt::format("the continuous H_stop = (pi/2) A d / sqrt(tan(theta) - mu_s) = {:.6g} m",
                                               H_stop)))
      << e.advice();
  EXPECT_TRUE(contains(e.advice(), "refine the grid")) << e.advice();
  EXPECT_FALSE(contains(e.advice(), "transient")) << e.advice();
  // the onset it names is the discrete one
  const double H_c = chute_discrete_onset(20, H_stop, st);
  EXPECT_GT(H_c, H_stop * (1.0 + 1e-4));
  EXPECT_TRUE(contains(e.advice(), fmt::format("H = {:.6g} m", H_c))) << e.advice() << " vs " << H_c;
  // refined 16 times the same layer flows
  const RunResult r = Simulation(load_case_file("cases/chute.toml", chute_sets(H_stop * (1.0 + 1e-5), 320, st))).run();
  EXPECT_TRUE(r.converged);
}

// Planar shear driven at a wall stress ratio of exactly mu_s: the onset itself, g = 0 the only
// steady state, said at once; at mu_s (1 + 1e-3) the homogeneous weak flow g = g_loc.
TEST(NearOnset, PlanarShearAtAndJustAboveTheYieldStress) {
  const CaseConfig probe = load_case_file("cases/planar_shear.toml");
  const double tau_s = probe.material.mu_s * probe.pressure.P_top;
  for (const std::string form : {"dynamic", "reduced"}) {
    SCOPED_TRACE(form);
    const SolverError e = failure_of(case_of("planar_shear.toml", [&] {
      auto s = planar_stress(tau_s);
      s.push_back("case.form=\"" + form + "\"");
      return s;
    }()));
    EXPECT_TRUE(contains(e.what(), "no flowing steady state")) << e.what();
    EXPECT_TRUE(contains(e.what(), "nothing was solved")) << e.what();
    EXPECT_TRUE(contains(e.advice(), "equals mu_s")) << e.advice();
    EXPECT_TRUE(contains(e.advice(), "this is the onset of flow, g = 0 is the only steady state")) << e.advice();
    EXPECT_FALSE(contains(e.advice(), "transient")) << e.advice();
  }
  const CaseConfig c = case_of("planar_shear.toml", planar_stress(tau_s * (1.0 + 1e-3)));
  const RunResult r = Simulation(c).run();
  EXPECT_TRUE(r.converged);
  const Material& m = c.material;
  const double mu = m.mu_s * (1.0 + 1e-3);
  const double g_loc = rheology::g_loc(m, mu, c.pressure.P_top);
  EXPECT_NEAR(r.summary.at("max_g_per_s").get<double>() / g_loc, 1.0, 1e-8);
  EXPECT_NEAR(linear_of(c).amplitude / g_loc, 1.0, 1e-10) << "uniform: the one-mode projection is exact";
}

// An annulus driven by a torque: the inner wall stress ratio at mu_s is the onset's lower bound
// (mu falls as (R_i/r)^2, so g = 0 is stable); just above the discrete onset torque it flows.
TEST(NearOnset, AnnulusDrivenByATorque) {
  const CaseConfig probe = load_case_file("cases/annular.toml");
  const double Ri = probe.geometry.R_i;
  const double T_s = probe.material.mu_s * 2.0 * std::numbers::pi * Ri * Ri * probe.pressure.P_top;
  // the discrete onset torque on the default grid
  auto flows = [&](double T) { return linear_of(case_of("annular.toml", annular_torque(T))).mode.unstable(); };
  double lo = T_s, hi = 2.0 * T_s;
  ASSERT_FALSE(flows(lo));
  ASSERT_TRUE(flows(hi));
  while (hi - lo > 1e-12 * hi) (flows(0.5 * (lo + hi)) ? hi : lo) = 0.5 * (lo + hi);
  for (double T : {T_s, 0.5 * (T_s + lo)}) {
    SCOPED_TRACE(fmt::format("T = {:.9g} (T_s = {:.9g}, onset {:.9g})", T, T_s, hi));
    const SolverError e = failure_of(case_of("annular.toml", annular_torque(T)));
    EXPECT_TRUE(contains(e.what(), "no flowing steady state")) << e.what();
    EXPECT_TRUE(contains(e.advice(), "inner wall stress ratio")) << e.advice();
    EXPECT_TRUE(contains(e.advice(), "|drive.inner_torque| = ")) << e.advice();
    EXPECT_TRUE(contains(e.advice(), T == T_s ? "equals mu_s" : "only in a layer too thin")) << e.advice();
    EXPECT_FALSE(contains(e.advice(), "chute")) << e.advice();
    EXPECT_FALSE(contains(e.advice(), "transient")) << e.advice();
  }
  for (const std::string form : {"dynamic", "reduced"}) {
    SCOPED_TRACE(form);
    auto sets = annular_torque(hi * (1.0 + 1e-3));
    sets.push_back("case.form=\"" + form + "\"");
    const RunResult r = Simulation(case_of("annular.toml", sets)).run();
    EXPECT_TRUE(r.converged);
    EXPECT_EQ(r.state, EndState::steady);
  }
}

// The reduced form starts from the dynamic state near onset too; below onset its dynamic start
// does not exist, and a transient still arrests.
TEST(NearOnset, ReducedFormAndTransientBelowOnset) {
  const CaseConfig base = load_case_file("cases/chute.toml");
  const double H_stop = chute_h_stop(base.material, base.geometry.theta_deg);
  const RunResult r = Simulation(case_of("chute.toml", {fmt::format("geometry.H={:.17g}", H_stop * 1.001),
                                                         "case.form=\"reduced\""}))
                          .run();
  EXPECT_TRUE(r.converged);
  const std::vector<std::string> thin = {fmt::format("geometry.H={:.17g}", H_stop * 0.99), "grid.n=100"};
  auto sets = thin;
  sets.push_back("case.form=\"reduced\"");
  const SolverError e = failure_of(case_of("chute.toml", sets));
  EXPECT_TRUE(contains(e.advice(), "below H_stop")) << e.advice();
  sets = thin;
  sets.push_back("case.mode=\"transient\"");
  const RunResult t = Simulation(case_of("chute.toml", sets)).run();
  EXPECT_EQ(t.state, EndState::arrested);
}
