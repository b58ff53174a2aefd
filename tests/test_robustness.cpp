// Robustness of steady solves and of IDACalcIC from extreme initial states (issue 5; the former
// failures of the stress suite, scripts/stress.py, reproduced on small grids).
//
//  1. Steady solves from a uniform tiny fluidity (initial.g = 1e-12 ... 3e-5 1/s): pseudo-
//     transient continuation from that first guess reaches the steady state found from the
//     default start (the scene's estimate) to 1e-8 (w relative to the wall speed, g relative to
//     max g). Formerly every pseudo-time step "failed" (solved to round-off of terms ~1e10, never
//     to solver.ftol) and continuation stalled without a step.
//  2. Steady solve from a uniform huge fluidity (1e6 1/s, a chute): the first guess fails, the
//     solve is retried from the scene's estimate, the solve path says so, the state is the same.
//  3. Transients from initial.g = 1e-12, 1e3 (strongly stretched grid) and 1e6 1/s: IDACalcIC
//     (which now solves with the Jacobian of its own Newton iteration) and the first steps (the
//     velocity error weights now follow |w| where it exceeds the wall speed) succeed, and
//     transient-to-steady ends in the default-start steady state to 1e-8. Formerly IDACalcIC
//     failed (flag -4, -13) or the error test failed at t = 0 (flag -3).
//  4. The consistent initial values IDACalcIC returns from g = 1e-12: (ln g)' = -R(y)/t0 with
//     R the steady residual; from the default starts F(y, y') = 0 to round-off; the system's
//     derivative coefficients are those of its residual.
//  5. Below flow onset (g = 0 the only steady state) a steady solve from a tiny uniform g fails
//     with a SolverError that says so and why (H < H_stop, tan(theta) <= mu_s, stress ratio below
//     yield); the transient ends arrested.
#include <gtest/gtest.h>
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"
#include "ngf/errors.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/scenes/split_bottom.hpp"
#include "ngf/sim/simulation.hpp"
#include "ngf/solvers/ida_driver.hpp"

using namespace ngf;

namespace {

struct Scenario {
  std::string file;                // case file under cases/
  std::vector<std::string> sets;   // overrides (grid, material, ...)
  std::string label;
};

RunResult run(const Scenario& s, const std::vector<std::string>& more = {}) {
  std::vector<std::string> sets = s.sets;
  sets.insert(sets.end(), more.begin(), more.end());
  const CaseConfig c = load_case_file("cases/" + s.file, sets);
  return Simulation(c).run();
}

const std::vector<double>& field(const RunResult& r, const std::string& name) {
  for (const auto& f : r.data.fields)
    if (f.name == name) return f.values;
  throw std::runtime_error("no field " + name);
}

// max |w_a - w_b| / w_wall and max |g_a - g_b| / max g_b
double max_dw(const RunResult& a, const RunResult& b) {
  const auto &wa = field(a, "w"), &wb = field(b, "w");
  const double ww = std::abs(b.summary.at("w_wall").get<double>());
  double m = 0.0;
  for (std::size_t k = 0; k < wa.size(); ++k) m = std::max(m, std::abs(wa[k] - wb[k]) / ww);
  return m;
}
double max_dg(const RunResult& a, const RunResult& b) {
  const auto &ga = field(a, "g"), &gb = field(b, "g");
  const double gmax = *std::max_element(gb.begin(), gb.end());
  double m = 0.0;
  for (std::size_t k = 0; k < ga.size(); ++k) m = std::max(m, std::abs(ga[k] - gb[k]) / gmax);
  return m;
}

std::string path_of(const RunResult& r) { return r.summary.at("solve_path").get<std::string>(); }
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::vector<std::string> uniform(double g) { return {"initial.kind=\"uniform\"", fmt::format("initial.g={:.17g}", g)}; }

// The reference: the steady state from the scene's default start (the estimate).
void expect_default_steady_state(const Scenario& s, const RunResult& r) {
  ASSERT_EQ(r.state, EndState::steady) << path_of(r);
  ASSERT_TRUE(r.converged);
  const RunResult ref = run(s, {"case.mode=\"steady\"", "case.form=\"dynamic\""});
  ASSERT_TRUE(ref.converged);
  EXPECT_LT(max_dw(r, ref), 1e-8) << path_of(r) << " | reference: " << path_of(ref);
  EXPECT_LT(max_dg(r, ref), 1e-8) << path_of(r) << " | reference: " << path_of(ref);
  EXPECT_GT(ref.summary.at("max_g_per_s").get<double>(), 0.0);
}

}  // namespace

// ------------------------------------------------------------ 1. steady from a tiny uniform g

TEST(SteadyFromTinyFluidity, ContinuationFromTheFirstGuessReachesTheSteadyState) {
  const std::vector<std::pair<Scenario, double>> cases = {
      {{"planar_shear_gravity.toml", {"grid.n=20"}, "planar shear with gravity"}, 1e-12},
      {{"annular.toml", {"grid.n=20"}, "annular"}, 1e-12},
      {{"split_bottom.toml", {"grid.nr=20", "grid.nz=10"}, "split-bottom cell"}, 1e-12},
      // stress suite, run 0110: steep pressure gradient, fast wall, from 3.2e-5 1/s
      {{"planar_shear_gravity.toml",
        {"material.mu_s=0.05", "material.alpha=0.2", "material.t0=1e-06", "material.drho=2500.0",
         "drive.wall_speed=10.0", "grid.n=14"},
        "stress run 0110"},
       3.2276e-05},
      // stress suite, run 0194: annulus, alpha = 0.2
      {{"annular.toml", {"material.mu_s=0.34417", "material.alpha=0.2", "material.t0=0.279244",
                         "drive.inner_speed=1.43623", "grid.n=17"}, "stress run 0194"},
       1e-12},
  };
  for (const auto& [s, g] : cases) {
    SCOPED_TRACE(fmt::format("{}, uniform g = {:g} 1/s", s.label, g));
    try {
      const RunResult r = run(s, uniform(g));
      // the first guess itself got there (not the retry from the estimate)
      EXPECT_TRUE(contains(path_of(r), "pseudo-transient continuation")) << path_of(r);
      EXPECT_FALSE(contains(path_of(r), "estimate")) << path_of(r);
      expect_default_steady_state(s, r);
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

// The reduced form starts from the dynamic steady state, which is found from the tiny first guess.
TEST(SteadyFromTinyFluidity, ReducedFormAsWell) {
  const Scenario s{"annular.toml", {"grid.n=20"}, "annular"};
  const RunResult r = run(s, {"case.form=\"reduced\"", "initial.kind=\"uniform\"", "initial.g=1e-12"});
  ASSERT_TRUE(r.converged) << path_of(r);
  EXPECT_FALSE(contains(path_of(r), "estimate")) << path_of(r);
  const RunResult ref = run(s, {"case.form=\"reduced\""});
  EXPECT_LT(max_dw(r, ref), 1e-8) << path_of(r);
  EXPECT_LT(max_dg(r, ref), 1e-8) << path_of(r);
}

// ------------------------------------------------------------ 2. steady from a huge uniform g

TEST(SteadyFromHugeFluidity, RetriedFromTheEstimateAndSaysSo) {
  const Scenario s{"chute.toml", {"grid.n=20"}, "chute"};
  const RunResult r = run(s, uniform(1e6));
  const std::string p = path_of(r);
  EXPECT_TRUE(contains(p, "first guess (uniform g = 1e+06 1/s) failed")) << p;
  EXPECT_TRUE(contains(p, "from the scene's estimate")) << p;
  expect_default_steady_state(s, r);
}

// ------------------------------------------------------------ 3. transients from extreme g

TEST(TransientFromExtremeFluidity, ConsistentStartAndTheSteadyState) {
  const std::vector<std::pair<Scenario, double>> cases = {
      {{"planar_shear.toml", {"grid.n=20"}, "planar shear"}, 1e-12},
      {{"planar_shear_gravity.toml", {"grid.n=20"}, "planar shear with gravity"}, 1e-12},
      {{"split_bottom.toml", {"grid.nr=20", "grid.nz=10"}, "split-bottom cell"}, 1e-12},
      // stress suite, run 0090 (on 60 cells): strongly stretched grid, the Laplacian's diagonal
      // A^2 d^2 / (h V) far above cj t0
      {{"chute.toml", {"material.A=2.0", "material.b=0.37271", "grid.n=60", "grid.cluster=\"both\"", "grid.beta=13.6102"},
        "chute, stretched grid"},
       1e3},
      // a chute 1e6 times more fluid than steady moves 1e6 times faster than its nominal speed
      {{"chute.toml", {"grid.n=20"}, "chute"}, 1e6},
  };
  for (const auto& [s, g] : cases) {
    SCOPED_TRACE(fmt::format("{}, uniform g = {:g} 1/s", s.label, g));
    std::vector<std::string> sets = uniform(g);
    sets.push_back("case.mode=\"transient-to-steady\"");
    try {
      const RunResult r = run(s, sets);
      // (the detector's path, or KINSOL from IDA's state once the steady measure is below solver.handover)
      EXPECT_TRUE(contains(path_of(r), "IDA to steady state") || contains(path_of(r), "KINSOL from there")) << path_of(r);
      expect_default_steady_state(s, r);
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

// ------------------------------------------------------------ 4. what IDACalcIC returns

// The state and derivative IDACalcIC returns (the output at t = 0 of a short integration).
struct Consistent {
  std::vector<double> y, yp;
};
Consistent consistent_start(const DaeSystem& sys, const std::vector<double>& y0, double t0) {
  IdaOptions opt;
  opt.t_end = 1e-3 * t0;
  opt.output_times = {0.0, opt.t_end};
  Consistent c;
  integrate(sys, y0, opt, [&](double t, const double* y, const double* yp) {
    if (t == 0.0) {
      c.y.assign(y, y + sys.size());
      c.yp.assign(yp, yp + sys.size());
    }
  });
  return c;
}

// Scaled residual max-norm of F(y, y') at the consistent start.
double start_residual(const DaeSystem& sys, const Consistent& c) {
  std::vector<double> F(sys.size()), scale(sys.size());
  EXPECT_EQ(sys.residual(0.0, c.y.data(), c.yp.data(), F.data()), 0);
  sys.residual_scales(scale.data());
  double m = 0.0;
  for (long k = 0; k < sys.size(); ++k) m = std::max(m, std::abs(F[k]) / scale[k]);
  return m;
}

TEST(IdaCalcIc, ConsistentValuesFromATinyFluidity) {
  const CaseConfig c = load_case_file("cases/planar_shear_gravity.toml",
                           {"grid.n=20", "case.mode=\"transient\"", "initial.kind=\"uniform\"", "initial.g=1e-12"});
  const SceneGrid scene = Scene::create(c)->discretize();
  const AntiPlaneModel model(scene.spec);
  const double t0 = scene.spec.material.t0;
  const Consistent s = consistent_start(model, scene.y0, t0);
  ASSERT_EQ(s.y.size(), static_cast<std::size_t>(model.size()));
  std::vector<double> R(model.size()), scale(model.size());
  ASSERT_EQ(model.residual(0.0, s.y.data(), nullptr, R.data()), 0);  // the steady residual R(y)
  model.residual_scales(scale.data());
  double rate_min = INFINITY;
  for (int i = 0; i < model.nx(); ++i) {
    const long w = AntiPlaneModel::iw(i), u = AntiPlaneModel::iu(i);
    EXPECT_EQ(s.y[u], scene.y0[u]) << "ln g is the given initial state";
    EXPECT_LT(std::abs(R[w]) / scale[w], 1e-10) << "momentum balance holds in cell " << i;
    // F = t0 (ln g)' + R: (ln g)' = -R / t0, here a growth rate ~1e10 / t0
    EXPECT_LT(std::abs(t0 * s.yp[u] + R[u]), 1e-8 * std::abs(R[u])) << "cell " << i;
    rate_min = std::min(rate_min, t0 * s.yp[u]);
  }
  EXPECT_GT(rate_min, 1e6) << "a fluidity 1e-12 grows at the rate mu = tau/P";
}

// From the default starts too IDACalcIC's values are consistent to round-off. (With IDA's own
// iteration matrix its Newton test, on the size of the correction, passed with the fluidity
// rows off by 1e-3 (split-bottom cell, 20 x 10) or 4e-6 (chute, 100 cells) in the scaled norm.)
TEST(IdaCalcIc, ConsistentToRoundOffFromTheDefaultStart) {
  {
    const CaseConfig c = load_case_file("cases/chute.toml", {"grid.n=100", "case.mode=\"transient\""});
    const SceneGrid scene = Scene::create(c)->discretize();
    const AntiPlaneModel model(scene.spec);
    EXPECT_LT(start_residual(model, consistent_start(model, scene.y0, scene.spec.material.t0)), 1e-12) << "chute";
  }
  {
    const CaseConfig c = load_case_file("cases/split_bottom.toml", {"grid.nr=20", "grid.nz=10", "case.mode=\"transient\""});
    const SceneGrid setup = Scene::create(c)->discretize();
    const AntiPlaneModel model(setup.spec);
    EXPECT_LT(start_residual(model, consistent_start(model, setup.y0, setup.spec.material.t0)), 1e-10)
        << "split-bottom cell";
  }
}

TEST(IdaCalcIc, DerivativeCoefficientsAreThoseOfTheResidual) {
  auto check = [](const DaeSystem& sys, const std::vector<double>& y) {
    const long n = sys.size();
    std::vector<double> coef(n), id(n), yp(n, 0.0), F0(n), F1(n);
    sys.derivative_coefficients(coef.data());
    sys.differential_ids(id.data());
    ASSERT_EQ(sys.residual(0.0, y.data(), yp.data(), F0.data()), 0);
    for (long k = 0; k < n; ++k) yp[k] = 1.0;
    ASSERT_EQ(sys.residual(0.0, y.data(), yp.data(), F1.data()), 0);
    for (long k = 0; k < n; ++k) {
      EXPECT_NEAR(F1[k] - F0[k], coef[k], 1e-9 * (std::abs(F0[k]) + std::abs(coef[k]))) << "row " << k;
      if (id[k] != 0.0) {
        EXPECT_GT(coef[k], 0.0) << "differential row " << k;
      }
    }
  };
  const CaseConfig c1 = load_case_file("cases/chute.toml", {"grid.n=12", "material.t0=3.5"});
  const SceneGrid s1 = Scene::create(c1)->discretize();
  check(AntiPlaneModel(s1.spec), s1.y0);
  const CaseConfig c2 = load_case_file("cases/split_bottom.toml", {"grid.nr=8", "grid.nz=4", "material.t0=0.25"});
  const SceneGrid s2 = Scene::create(c2)->discretize();
  const AntiPlaneModel m2(s2.spec);
  check(m2, s2.y0);
}

// ------------------------------------------------------------ 5. below flow onset

TEST(BelowFlowOnset, SteadySolveFromATinyFluiditySaysWhyThereIsNoFlow) {
  struct Item {
    Scenario s;
    std::string why;
  };
  const std::vector<Item> items = {
      {{"chute.toml", {"grid.n=20", "geometry.H=0.004"}, "chute thinner than H_stop"}, "below H_stop"},
      {{"chute.toml", {"grid.n=20", "material.mu_s=0.6"}, "chute tilted below atan(mu_s)"}, "tan(theta) = "},
      {{"planar_shear.toml", {"grid.n=20", "drive.kind=\"stress\"", "drive.wall_speed=nan", "drive.wall_stress=5"},
        "planar shear below the yield stress"},
       "below yield"},
  };
  for (const auto& it : items) {
    SCOPED_TRACE(it.s.label);
    try {
      (void)run(it.s, uniform(1e-12));
      ADD_FAILURE() << "a steady solve below onset must not succeed";
    } catch (const SolverError& e) {
      EXPECT_TRUE(contains(e.what(), "no flowing steady state")) << e.what();
      EXPECT_TRUE(contains(e.advice(), it.why)) << e.advice();
      EXPECT_TRUE(contains(e.advice(), "g = 0 is the only steady state")) << e.advice();
    }
  }
  // in time the same thin chute arrests
  const RunResult t = run(items[0].s, {"case.mode=\"transient-to-steady\"", "initial.kind=\"uniform\"", "initial.g=1e-12"});
  EXPECT_EQ(t.state, EndState::arrested);
  EXPECT_FALSE(t.converged);
}
