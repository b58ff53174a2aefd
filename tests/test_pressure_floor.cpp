// The two readings of the pressure floor (pressure.floor, docs/model.md section 3):
// "inertial" (max(P, P_min) in I only) and "full" (also in the viscosity P/g and in mu = tau/P).
//   - where P >= P_min in every cell the two are the same equations: identical results;
//   - the chute under the full floor: mu = tan(theta) P / P_min within P_min of the free surface
//     (tan(theta) under the inertial floor), so H_stop has no closed form; `ngf onset` finds it
//     above the inertial one, and IDA transients from a small g decay at 0.97 and grow at 1.03
//     times it (the growth-rate sign change);
//   - every scene solves in both forms with the full floor (planar shear with gravity and a free
//     top, chute, split-bottom cell), and the split-bottom velocities change where the floor acts
//     (near the free surface), by a few 1e-3 of omega0.
#include <gtest/gtest.h>
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"
#include "ngf/sim/simulation.hpp"
#include "ngf/studies/onset.hpp"

using namespace ngf;

namespace {

const std::vector<double>& field(const RunResult& r, const std::string& name) {
  for (const auto& f : r.data.fields)
    if (f.name == name) return f.values;
  ADD_FAILURE() << "no field " << name;
  static const std::vector<double> none;
  return none;
}

RunResult run(const std::string& file, std::vector<std::string> sets) {
  return Simulation(load_case_file("cases/" + file, sets)).run();
}

}  // namespace

TEST(PressureFloor, ReadingsAgreeWhereThePressureIsAboveTheFloorEverywhere) {
  // planar shear with gravity under P_top = 0.2 Pa: P >= 0.2 Pa > P_min = 0.015 Pa in every cell
  for (const std::string form : {"dynamic", "reduced"}) {
    SCOPED_TRACE(form);
    const RunResult a = run("planar_shear_gravity.toml", {"case.form=\"" + form + "\"", "grid.n=100"});
    const RunResult b = run("planar_shear_gravity.toml", {"case.form=\"" + form + "\"", "grid.n=100", "pressure.floor=\"full\""});
    ASSERT_TRUE(a.converged && b.converged);
    EXPECT_EQ(a.y, b.y) << "the same equations: the same state, bit for bit";
  }
}

TEST(PressureFloor, ChuteOnsetUnderTheFullFloorIsFoundAndVerifiedByTransients) {
  const std::vector<std::string> grid = {"grid.n=100"};
  auto sets = [&](std::vector<std::string> more) {
    more.insert(more.end(), grid.begin(), grid.end());
    return more;
  };
  const OnsetReport inertial = run_onset(load_case_file("cases/chute.toml", sets({})));
  const CaseConfig full_case = load_case_file("cases/chute.toml", sets({"pressure.floor=\"full\""}));
  const OnsetReport full = run_onset(full_case);
  const double H_i = inertial.json.at("critical").at("value").get<double>();
  const double H_f = full.json.at("critical").at("value").get<double>();
  EXPECT_FALSE(full.json.at("critical").contains("closed_form")) << "no closed form under the full floor";
  EXPECT_TRUE(inertial.json.at("critical").contains("closed_form"));
  fmt::print("  H_stop: inertial floor {:.7g} m, full floor {:.7g} m (x {:.4f}; P_min = {:.4g} Pa)\n", H_i, H_f, H_f / H_i,
             full_case.pressure.P_min);
  EXPECT_GT(H_f, H_i * 1.05) << "the floor lowers mu in the top half grain: a thicker layer is needed";
  for (double f : {0.97, 1.03}) {
    SCOPED_TRACE(fmt::format("H = {} H_c", f));
    const RunResult t = run("chute.toml", sets({"pressure.floor=\"full\"", fmt::format("geometry.H={:.17g}", f * H_f),
                                                "case.mode=\"transient\"", "solver.t_end=300", "solver.n_out=3",
                                                "initial.kind=\"uniform\"", "initial.g=1e-6"}));
    const double g_end = t.summary.at("max_g_per_s").get<double>();
    fmt::print("    max g after 300 t0: {:.3e} (from 1e-6)\n", g_end);
    if (f < 1.0) EXPECT_LT(g_end, 1e-6);
    else EXPECT_GT(g_end, 1e-6);
  }
}

TEST(PressureFloor, FullFloorInEveryScene) {
  // chute (free surface, g = 0 base): the top cells' mu is tan(theta) P / P_min under the full floor
  for (const std::string form : {"dynamic", "reduced"}) {
    SCOPED_TRACE(form);
    const std::vector<std::string> base = {"case.form=\"" + form + "\"", "grid.n=200", "grid.cluster=\"high\"", "grid.beta=2"};
    auto with = [&](const char* fl) {
      auto s = base;
      s.push_back(std::string("pressure.floor=\"") + fl + "\"");
      return s;
    };
    const RunResult a = run("chute.toml", with("inertial"));
    const RunResult b = run("chute.toml", with("full"));
    ASSERT_TRUE(a.converged && b.converged);
    const CaseConfig c = load_case_file("cases/chute.toml", with("full"));
    const double tan_t = std::tan(c.geometry.theta_deg * std::numbers::pi / 180.0);
    const auto& P = field(b, "P");
    const auto& mu_a = field(a, "mu");
    const auto& mu_b = field(b, "mu");
    int floored = 0;
    for (std::size_t i = 0; i < P.size(); ++i) {
      EXPECT_NEAR(mu_a[i], tan_t, 1e-8) << "inertial floor: mu = tan(theta) in every cell " << i;
      const double expect = tan_t * P[i] / std::max(P[i], c.pressure.P_min);
      EXPECT_NEAR(mu_b[i], expect, 1e-8) << "full floor, cell " << i;
      if (P[i] < c.pressure.P_min) ++floored;
    }
    EXPECT_GT(floored, 3) << "the floor acts in several cells on this grid";
  }
  // planar shear with gravity and a free top (P -> 0 at the moving wall), both forms
  for (const std::string form : {"dynamic", "reduced"}) {
    const RunResult r = run("planar_shear_gravity.toml", {"case.form=\"" + form + "\"", "grid.n=100", "pressure.P_top=0",
                                                          "pressure.floor=\"full\""});
    EXPECT_TRUE(r.converged) << form;
  }
  // split-bottom cell, H = 15 mm: the velocities change near the free surface by a few 1e-3 of
  // omega0 (measured on 80 x 40: 9.8e-3 in the top row, 1.7e-3 at mid-height)
  const std::vector<std::string> sb = {"geometry.H=0.015", "grid.nr=80", "grid.nz=40"};
  auto sbf = [&](const char* fl) {
    auto s = sb;
    s.push_back(std::string("pressure.floor=\"") + fl + "\"");
    return s;
  };
  const RunResult a = run("split_bottom.toml", sbf("inertial"));
  const RunResult b = run("split_bottom.toml", sbf("full"));
  ASSERT_TRUE(a.converged && b.converged);
  const auto& wa = field(a, "w_norm");
  const auto& wb = field(b, "w_norm");
  const int nr = 80, nz = 40;
  double top = 0.0, bottom = 0.0;
  for (int i = 0; i < nr; ++i) {
    top = std::max(top, std::abs(wa[i + nr * (nz - 1)] - wb[i + nr * (nz - 1)]));
    bottom = std::max(bottom, std::abs(wa[i] - wb[i]));
  }
  fmt::print("  split-bottom H = 15 mm: max |d omega|/omega0 top row {:.3g}, bottom row {:.3g}\n", top, bottom);
  EXPECT_GT(top, 1e-3);
  EXPECT_LT(top, 3e-2);
  EXPECT_LT(bottom, top);
  const RunResult r = run("split_bottom.toml", [&] {
    auto s = sbf("full");
    s.push_back("case.form=\"reduced\"");
    return s;
  }());
  EXPECT_TRUE(r.converged) << "reduced form, full floor";
}
