// `ngf onset` (studies/onset.hpp): the critical load found by root finding on the leading
// eigenvalue of the fluidity equation linearised about g = 0.
//   - chute: H_stop against the closed form (pi/2) A d / sqrt(tan(theta) - mu_s), order 2 in the
//     grid (uniform and clustered), within 1e-6 on 400 cells and 1e-9 by the reported Richardson
//     value; the critical tilt and mu_s against their closed forms (onset.parameter);
//   - uniform planar shear under a wall stress: the onset is mu_s P_top exactly;
//   - an annulus under a torque: the computed critical torque separates transients that grow from
//     transients that decay (IDA from a small uniform g at 0.95 and 1.05 times it), and steady
//     solves find a flowing branch just above it whose amplitude falls towards it;
//   - what is not an onset problem is an input error naming why (a speed-driven scene, the 2D
//     cell, a bracket without a sign change, a key the scene does not use).
#include <gtest/gtest.h>
#include <fmt/core.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"
#include "ngf/errors.hpp"
#include "ngf/sim/simulation.hpp"
#include "ngf/studies/onset.hpp"

using namespace ngf;

namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

CaseConfig chute(int n, const std::string& cluster = "none", double beta = 0.0, std::vector<std::string> more = {}) {
  std::vector<std::string> sets = {fmt::format("grid.n={}", n), "grid.cluster=\"" + cluster + "\"",
                                   fmt::format("grid.beta={}", beta)};
  sets.insert(sets.end(), more.begin(), more.end());
  return load_case_file("cases/chute.toml", sets);
}

double h_stop(const CaseConfig& c) {
  const Material& m = c.material;
  return 0.5 * std::numbers::pi * m.A * m.d / std::sqrt(std::tan(c.geometry.theta_deg * std::numbers::pi / 180.0) - m.mu_s);
}

double critical(const OnsetReport& r) { return r.json.at("critical").at("value").get<double>(); }

std::vector<std::string> annular_torque(double torque) {
  return {"drive.kind=\"torque\"", "drive.inner_speed=nan", fmt::format("drive.inner_torque={:.17g}", torque)};
}

InputError input_error_of(const CaseConfig& c) {
  try {
    (void)run_onset(c);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no input error";
  return InputError("");
}

}  // namespace

TEST(OnsetStudy, ChuteHStopConvergesAtOrderTwoToTheClosedForm) {
  for (const auto& [cluster, beta] : {std::pair<std::string, double>{"none", 0.0}, {"high", 2.0}}) {
    SCOPED_TRACE(cluster);
    std::vector<double> err;
    for (int n : {50, 100, 200, 400}) {
      const CaseConfig c = chute(n, cluster, beta);
      const OnsetReport r = run_onset(c);
      const double Hs = h_stop(c);
      EXPECT_EQ(r.json.at("parameter").get<std::string>(), "geometry.H");
      EXPECT_NEAR(r.json.at("critical").at("closed_form").get<double>(), Hs, 1e-15 * Hs);
      err.push_back(std::abs(critical(r) / Hs - 1.0));
      if (n == 400) {
        EXPECT_LT(err.back(), 1e-6) << "grid value on 400 cells";
        const double rich = r.json.at("critical").at("richardson").get<double>();
        EXPECT_LT(std::abs(rich / Hs - 1.0), 1e-9) << "Richardson value";
        // the estimate bounds the grid value's error within a factor 2
        const double est = r.json.at("critical").at("error_estimate").get<double>() / Hs;
        EXPECT_GT(est, 0.5 * err.back());
        EXPECT_LT(est, 2.0 * err.back());
        // the case's H is 8.8 times H_stop: unstable, with its growth time
        EXPECT_GT(r.json.at("lambda_per_t0").get<double>(), 0.0);
        EXPECT_NEAR(r.json.at("time_scale_s").get<double>() * r.json.at("lambda_per_t0").get<double>(), c.material.t0,
                    1e-12);
      }
    }
    for (std::size_t k = 0; k + 1 < err.size(); ++k) {
      const double p = std::log2(err[k] / err[k + 1]);
      fmt::print("  {} cells: H_stop error {:.3e} -> {:.3e}, order {:.3f}\n", 50 << k, err[k], err[k + 1], p);
      EXPECT_GT(p, 1.9);
      EXPECT_LT(p, 2.1);
    }
  }
}

TEST(OnsetStudy, ChuteCriticalTiltAndMuSByOnsetParameter) {
  const CaseConfig tilt = chute(400, "none", 0.0, {"onset.parameter=\"geometry.theta_deg\"", "geometry.H=0.01"});
  const OnsetReport rt = run_onset(tilt);
  const double k = 0.5 * std::numbers::pi * tilt.material.A * tilt.material.d / 0.01;
  const double theta_c = std::atan(tilt.material.mu_s + k * k) * 180.0 / std::numbers::pi;
  EXPECT_NEAR(critical(rt) / theta_c, 1.0, 1e-6);
  EXPECT_NEAR(rt.json.at("critical").at("richardson").get<double>() / theta_c, 1.0, 1e-9);
  const CaseConfig mus = chute(400, "none", 0.0, {"onset.parameter=\"material.mu_s\""});
  const OnsetReport rm = run_onset(mus);
  const double tan_t = std::tan(mus.geometry.theta_deg * std::numbers::pi / 180.0);
  const double k2 = 0.5 * std::numbers::pi * mus.material.A * mus.material.d / mus.geometry.H;
  EXPECT_NEAR(critical(rm) / (tan_t - k2 * k2), 1.0, 1e-6);
  // mu_s above the critical value is stable: the case (mu_s = 0.1 < critical) flows
  EXPECT_GT(rm.json.at("critical").at("value").get<double>(), mus.material.mu_s);
  EXPECT_GT(rm.json.at("lambda_per_t0").get<double>(), 0.0);
  // a given bracket is used as it is: the same root, found inside it, with other evaluations
  const CaseConfig br = chute(100, "none", 0.0, {"onset.bracket=[0.003, 0.02]"});
  const OnsetReport rb = run_onset(br), rs = run_onset(chute(100));
  EXPECT_NEAR(critical(rb), critical(rs), 1e-9 * h_stop(br));
  const auto b = rb.json.at("critical").at("bracket").get<std::vector<double>>();
  EXPECT_GE(b.front(), 0.003);
  EXPECT_LE(b.back(), 0.02);
  EXPECT_NE(rb.json.at("critical").at("evaluations").get<int>(), rs.json.at("critical").at("evaluations").get<int>());
}

// With g = 0 also at the free surface the chute's mode is sin(pi y / H): the onset is twice the
// H_stop of the zero-flux surface, and the closed form (which assumes zero flux) is not reported.
TEST(OnsetStudy, ChuteWithGZeroAtTheSurfaceHasNoClosedForm) {
  const CaseConfig c = chute(200, "none", 0.0, {"fluidity.bc_hi=\"value\"", "fluidity.g_hi=0"});
  const OnsetReport r = run_onset(c);
  EXPECT_FALSE(r.json.at("critical").contains("closed_form")) << r.json.dump();
  EXPECT_NEAR(critical(r) / (2.0 * h_stop(c)), 1.0, 1e-4);
}

// Negative wall stresses work by symmetry; under the full floor the closed form uses
// max(P_top, P_min).
TEST(OnsetStudy, PlanarOnsetWithANegativeStressAndUnderTheFullFloor) {
  const std::vector<std::string> stress = {"drive.kind=\"stress\"", "drive.wall_speed=nan"};
  auto with = [&](std::vector<std::string> more) {
    more.insert(more.end(), stress.begin(), stress.end());
    return load_case_file("cases/planar_shear.toml", more);
  };
  const CaseConfig neg = with({"drive.wall_stress=-37"});
  const double tau_s = neg.material.mu_s * neg.pressure.P_top;
  EXPECT_NEAR(critical(run_onset(neg)), -tau_s, 1e-9 * tau_s);
  const CaseConfig full = with({"drive.wall_stress=37", "pressure.P_min=200", "pressure.floor=\"full\""});
  const OnsetReport rf = run_onset(full);
  EXPECT_NEAR(critical(rf), full.material.mu_s * 200.0, 1e-9 * 20.0);
  EXPECT_NEAR(rf.json.at("critical").at("relative_to_closed_form").get<double>(), 0.0, 1e-9);
}

TEST(OnsetStudy, UniformPlanarShearOnsetIsMuSTimesP) {
  const CaseConfig c = load_case_file("cases/planar_shear.toml",
                                      {"drive.kind=\"stress\"", "drive.wall_speed=nan", "drive.wall_stress=37"});
  const OnsetReport r = run_onset(c);
  const double tau_s = c.material.mu_s * c.pressure.P_top;
  EXPECT_NEAR(critical(r), tau_s, 1e-9 * tau_s);
  EXPECT_NEAR(r.json.at("critical").at("closed_form").get<double>(), tau_s, 1e-14 * tau_s);
  // lambda = mu - mu_s exactly (the uniform mode)
  EXPECT_NEAR(r.json.at("lambda_per_t0").get<double>(), 37.0 / c.pressure.P_top - c.material.mu_s, 1e-12);
}

TEST(OnsetStudy, AnnulusCriticalTorqueSeparatesGrowingFromDecayingTransients) {
  const std::vector<std::string> grid = {"grid.n=100"};
  auto sets = [&](double T, std::vector<std::string> more) {
    auto s = annular_torque(T);
    s.insert(s.end(), grid.begin(), grid.end());
    s.insert(s.end(), more.begin(), more.end());
    return s;
  };
  const CaseConfig c = load_case_file("cases/annular.toml", sets(0.05, {}));
  const OnsetReport r = run_onset(c);
  const double Tc = critical(r);
  const double Ri = c.geometry.R_i;
  const double T_s = c.material.mu_s * 2.0 * std::numbers::pi * Ri * Ri * c.pressure.P_top;
  fmt::print("  critical torque {:.9g} N m/m ({:.4f} x the yield torque at the inner wall)\n", Tc, Tc / T_s);
  EXPECT_GT(Tc, T_s) << "non-local: above the torque that brings the inner wall to mu_s";
  // transients from a small uniform g: the growth rate's sign is the onset's side
  for (double f : {0.95, 1.05}) {
    SCOPED_TRACE(fmt::format("T = {} T_c", f));
    const CaseConfig t = load_case_file("cases/annular.toml",
                                        sets(f * Tc, {"case.mode=\"transient\"", "solver.t_end=400", "solver.n_out=4",
                                                      "initial.kind=\"uniform\"", "initial.g=1e-6"}));
    const RunResult tr = Simulation(t).run();
    const double g_end = tr.summary.at("max_g_per_s").get<double>();
    fmt::print("    max g after 400 t0: {:.3e} (from 1e-6)\n", g_end);
    if (f < 1.0) EXPECT_LT(g_end, 1e-6);
    else EXPECT_GT(g_end, 1e-6);
  }
  // steady solves: a flowing branch just above the onset, weaker the closer
  double g_prev = INFINITY;
  for (double f : {1.1, 1.01, 1.001}) {
    const RunResult s = Simulation(load_case_file("cases/annular.toml", sets(f * Tc, {}))).run();
    ASSERT_TRUE(s.converged) << f;
    const double g = s.summary.at("max_g_per_s").get<double>();
    EXPECT_LT(g, g_prev);
    g_prev = g;
  }
  // and none just below (the steady solve says so without solving)
  EXPECT_THROW((void)Simulation(load_case_file("cases/annular.toml", sets(0.999 * Tc, {}))).run(), SolverError);
}

TEST(OnsetStudy, WhatIsNotAnOnsetProblemIsAnInputErrorSayingWhy) {
  const InputError speed = input_error_of(load_case_file("cases/planar_shear.toml"));
  EXPECT_TRUE(contains(speed.what(), "prescribed speed")) << speed.what();
  EXPECT_TRUE(contains(speed.what(), "drive.wall_stress")) << speed.what();
  const InputError sb = input_error_of(load_case_file("cases/split_bottom.toml", {"grid.nr=20", "grid.nz=10"}));
  EXPECT_TRUE(contains(sb.what(), "2D split_bottom")) << sb.what();
  const InputError br = input_error_of(chute(50, "none", 0.0, {"onset.bracket=[0.01, 0.02]"}));
  EXPECT_TRUE(contains(br.what(), "same sign at both ends")) << br.what();
  EXPECT_THROW((void)chute(50, "none", 0.0, {"onset.parameter=\"drive.inner_torque\""}), InputError);
  EXPECT_THROW((void)chute(50, "none", 0.0, {"onset.parameter=\"case.name\""}), InputError);
  EXPECT_THROW((void)chute(50, "none", 0.0, {"onset.bracket=[0.02, 0.01]"}), InputError);
  EXPECT_THROW((void)chute(50, "none", 0.0, {"onset.parameter=\"grid.cluster\""}), InputError);
}
