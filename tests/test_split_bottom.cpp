// The split-bottom shear cell: physics checks of issue 3 and grid convergence.
//  - shallow layers (H <= 28 mm): the band reaches the free surface (the top at r = 0.5 R_S
//    rotates, omega/omega0 > 0.5, and the vertical line r = 0.5 R_S never crosses 0.5);
//  - H = 50 mm: the band closes into a dome (omega/omega0 = 0.5 is crossed on r = 0.5 R_S below
//    the mid-plane, and the mid-plane erf fit is flagged ill-conditioned);
//  - the dome is lower under P_top = 240.7 Pa than unconfined;
//  - a smaller A gives a narrower band (A = 0.1 against 0.4 at H = 20 mm);
//  - the torques balance at steady state (|T_drive + T_still| / T_drive at round-off level);
//  - grid convergence (split_width = d): probe values converge regularly at order 2 (a band) on
//    40 x 20, 80 x 40, 160 x 80, which share one map (faces on the kinks of the data); the torque
//    converges with the C1 split profile and cells clustered at the split (the linear profile's
//    kinks limit it to about first order: measured and printed).
#include <gtest/gtest.h>
#include <fmt/core.h>

#include <cmath>

#include "ngf/config/config.hpp"
#include "ngf/scenes/split_bottom.hpp"
#include "ngf/sim/simulation.hpp"

using namespace ngf;

namespace {

RunResult run(const std::vector<std::string>& sets) {
  const CaseConfig c = load_case_text("[case]\nscene = 'split_bottom'\n", "sbsc_test", sets);
  return Simulation(c).run();
}

double probe(const RunResult& r, std::size_t k) { return r.summary["probes"][k]["w_norm"].get<double>(); }

bool is_null(const nlohmann::json& v) { return v.is_null(); }

}  // namespace

TEST(SplitBottom, ShallowLayersShearUpToTheSurface) {
  for (double H : {0.015, 0.020, 0.028}) {
    SCOPED_TRACE(fmt::format("H = {} m", H));
    // probe (0.5 R_S, 0.999 H): just below the free surface
    const RunResult r = run({fmt::format("geometry.H={}", H), "grid.nr=60", "grid.nz=30", "output.probes=[0.5,0.999,0.8,0.5]"});
    ASSERT_TRUE(r.converged);
    EXPECT_GT(probe(r, 0), 0.5) << "the surface above r = 0.5 R_S should rotate with the disk";
    EXPECT_TRUE(is_null(r.summary["dome_height_m"]["r_0.5R_S"])) << r.summary["dome_height_m"].dump();
    EXPECT_FALSE(r.summary["band_fit"]["ill_conditioned"].get<bool>()) << r.summary["band_fit"].dump();
    const double Rc = r.summary["band_fit"]["R_c_m"].get<double>();
    EXPECT_LT(Rc, 0.0475);  // the band moves inwards from the split as it rises
    EXPECT_GT(Rc, 0.025);
  }
}

TEST(SplitBottom, DeepLayerClosesIntoADomeLowerUnderConfinement) {
  const RunResult free = run({"geometry.H=0.05", "grid.nr=60", "grid.nz=30", "output.probes=[0.5,0.999]"});
  const RunResult conf = run({"geometry.H=0.05", "pressure.P_top=240.7", "grid.nr=60", "grid.nz=30", "output.probes=[0.5,0.999]"});
  ASSERT_TRUE(free.converged && conf.converged);
  EXPECT_LT(probe(free, 0), 0.5) << "above the dome the surface is (nearly) still";
  const auto& d_free = free.summary["dome_height_m"]["r_0.5R_S"];
  const auto& d_conf = conf.summary["dome_height_m"]["r_0.5R_S"];
  ASSERT_TRUE(d_free.is_number() && d_conf.is_number()) << free.summary["dome_height_m"].dump() << conf.summary["dome_height_m"].dump();
  EXPECT_LT(d_free.get<double>(), 0.025) << "the dome closes below the mid-plane";
  EXPECT_TRUE(free.summary["band_fit"]["ill_conditioned"].get<bool>()) << free.summary["band_fit"].dump();
  EXPECT_LT(d_conf.get<double>(), 0.8 * d_free.get<double>()) << "confinement lowers the dome";
  fmt::print("  dome height at r = 0.5 R_S: unconfined {:.2f} mm, P_top = 240.7 Pa {:.2f} mm\n", 1e3 * d_free.get<double>(),
             1e3 * d_conf.get<double>());
}

TEST(SplitBottom, SmallerAGivesANarrowerBand) {
  const RunResult a04 = run({"geometry.H=0.02", "grid.nr=80", "grid.nz=40"});
  const RunResult a01 = run({"geometry.H=0.02", "material.A=0.1", "grid.nr=80", "grid.nz=40"});
  ASSERT_TRUE(a04.converged && a01.converged);
  const double d04 = a04.summary["band_fit"]["delta_m"].get<double>();
  const double d01 = a01.summary["band_fit"]["delta_m"].get<double>();
  fmt::print("  band width at H = 20 mm: A = 0.4 {:.2f} mm, A = 0.1 {:.2f} mm\n", 1e3 * d04, 1e3 * d01);
  EXPECT_LT(d01, 0.9 * d04);
}

TEST(SplitBottom, TorquesBalance) {
  for (const char* H : {"geometry.H=0.02", "geometry.H=0.05"}) {
    const RunResult r = run({H, "grid.nr=48", "grid.nz=24", "solver.ftol=1e-12"});
    ASSERT_TRUE(r.converged);
    const double td = r.summary["torque_drive_Nm"].get<double>(), ts = r.summary["torque_still_Nm"].get<double>();
    EXPECT_GT(td, 0.0);
    EXPECT_LT(ts, 0.0);
    // the steady momentum rows sum to the boundary torques: the imbalance is the residual level
    EXPECT_LT(std::abs(r.summary["torque_imbalance"].get<double>()), 1e-8) << H;
  }
}

TEST(SplitBottom, GridConvergenceOfProbesAndTorque) {
  // grids refined by 2 from 40 x 20, multiples of the 20 x 10 base on which the faces at the kinks
  // of the data are placed, so all three share one map; the probes are interpolated cubically.
  // Measured (H = 31 mm): successive changes fall by 3.7 to 4.2 on the three probes that change
  // by more than 1e-4 (order 1.9 to 2.1; on 80 -> 160 -> 320 by 3.8 to 4.3), and every probe's
  // changes keep their sign; the fourth moves by 1e-5 and is not yet in its asymptotic range.
  std::vector<RunResult> runs;
  for (int k = 0; k < 3; ++k) {
    runs.push_back(run({"geometry.H=0.031", fmt::format("grid.nr={}", 40 << k), fmt::format("grid.nz={}", 20 << k),
                        "solver.ftol=1e-12"}));
    ASSERT_TRUE(runs.back().converged);
  }
  for (std::size_t k = 0; k < 4; ++k) {
    const double d1 = probe(runs[0], k) - probe(runs[1], k), d2 = probe(runs[1], k) - probe(runs[2], k);
    const double p = std::log2(std::abs(d1 / d2));
    fmt::print("  probe {}: {:.7f} {:.7f} {:.7f}  changes {:.2e} {:.2e}, observed order {:.2f}\n", k, probe(runs[0], k),
               probe(runs[1], k), probe(runs[2], k), d1, d2, p);
    EXPECT_GT(d1 * d2, 0.0) << "probe " << k << ": the change reverses its sign";
    if (std::abs(d1) > 1e-4) {
      EXPECT_GT(p, 1.7) << "probe " << k;
      EXPECT_LT(p, 2.3) << "probe " << k;
    }
    // the in-run Richardson estimate of the finest grid (its coarser sequencing level is 80 x 40)
    const auto& pr = runs[2].summary["probes"][k];
    ASSERT_TRUE(pr.contains("w_norm_error_estimate")) << pr.dump();
    EXPECT_NEAR(pr["w_norm_error_estimate"].get<double>(), std::abs(d2) / 3.0, 1e-9) << "probe " << k;
  }
  // the torque (linear split) converges at about order 1.45, regularly: the extrapolation with the
  // observed order of the finest grid and its two coarser levels (measured: order 1.45 at 160 x 80,
  // extrapolated 1.643824e-5 N m; 1.643867e-5 from 320 x 160, 2.6e-5 relative apart)
  const auto t = [&](int k) { return runs[k].summary["torque_drive_Nm"].get<double>(); };
  const double pt = std::log2((t(0) - t(1)) / (t(1) - t(2)));
  fmt::print("  torque: {:.7e} {:.7e} {:.7e}  observed order {:.2f}\n", t(0), t(1), t(2), pt);
  EXPECT_GT(pt, 1.3);
  EXPECT_LT(pt, 1.7);
  const auto& ex = runs[2].summary["torque_extrapolation"];
  ASSERT_TRUE(ex["torque_drive_Nm"].is_number()) << ex.dump();
  EXPECT_NEAR(ex["observed_order"].get<double>(), pt, 1e-9);  // its levels are the 80 x 40 and 40 x 20 runs
  const double t_star = ex["torque_drive_Nm"].get<double>();
  EXPECT_NEAR(t_star, t(2) + (t(2) - t(1)) / (std::pow(2.0, pt) - 1.0), 1e-12 * t(2));
  EXPECT_LT(std::abs(t_star - t(2)), std::abs(t(2) - t(1)));
  // a grid whose coarser levels leave the 20 x 10 family says why there is no extrapolation
  const RunResult off = run({"geometry.H=0.031", "grid.nr=120", "grid.nz=60"});  // levels 60 x 30, 30 x 15
  ASSERT_TRUE(off.converged);
  EXPECT_FALSE(off.summary["torque_extrapolation"].contains("torque_drive_Nm"));
  EXPECT_NE(off.summary["torque_extrapolation"]["reason"].get<std::string>().find("multiples"), std::string::npos)
      << off.summary["torque_extrapolation"].dump();
}

// Torque convergence with the C1 split profile of width d (H = 31 mm, default clustering). The
// profile's second derivative jumps at the ends of the fall, so the wall stress goes as x ln|x| there
// and the torque's error expansion is a h^2 ln h + b h^2: the order a power fit shows drifts upwards
// with the grid (measured 1.20, 1.37, 1.56, 1.67 at 80 x 40 ... 640 x 320), and an extrapolation with
// it is off by 1.2e-3 at 160 x 80, while the h^2 ln h extrapolation that the summary reports agrees
// between 160 x 80 and 320 x 160 to 4.4e-6 (and 640 x 320 to 2.4e-6 more).
TEST(SplitBottom, SmoothSplitTorqueFollowsItsH2LogHExpansion) {
  std::vector<RunResult> runs;
  for (int n : {160, 320}) {
    runs.push_back(run({"geometry.H=0.031", "geometry.split_profile=\"smooth\"", fmt::format("grid.nr={}", n),
                        fmt::format("grid.nz={}", n / 2), "solver.ftol=1e-12"}));
    ASSERT_TRUE(runs.back().converged);
  }
  const auto& e0 = runs[0].summary["torque_extrapolation"];
  const auto& e1 = runs[1].summary["torque_extrapolation"];
  ASSERT_TRUE(e0["torque_drive_Nm"].is_number() && e1["torque_drive_Nm"].is_number()) << e0.dump() << e1.dump();
  const auto t = e1["torques_Nm"].get<std::vector<double>>();  // 320 x 160, 160 x 80, 80 x 40
  ASSERT_EQ(t.size(), 3u);
  // the levels are the grids' own solutions: the 160 x 80 level is the 160 x 80 run
  EXPECT_NEAR(t[1], runs[0].summary["torque_drive_Nm"].get<double>(), 1e-9 * t[1]);
  const double d0 = t[0] - t[1], d1 = t[1] - t[2];
  const double t_star = e1["torque_drive_Nm"].get<double>();
  EXPECT_NEAR(t_star, extrapolate_h2_log_h(t[0], t[1], t[2]), 1e-12 * t[0]);  // from the levels' own torques
  (void)d0, (void)d1;
  const double t_coarse = e0["torque_drive_Nm"].get<double>();
  const double p0 = e0["observed_order"].get<double>(), p1 = e1["observed_order"].get<double>();
  const auto t0 = e0["torques_Nm"].get<std::vector<double>>();
  const double t_power = t0[0] + (t0[0] - t0[1]) / (std::pow(2.0, p0) - 1.0);  // what a fitted power gives
  fmt::print("  torque (smooth split): {:.8e} {:.8e} {:.8e}; observed order {:.2f} then {:.2f}\n"
             "  extrapolated (h^2 ln h) from 160 x 80: {:.8e}, from 320 x 160: {:.8e} ({:.1e} apart); with the "
             "fitted power from 160 x 80: {:.8e} ({:.1e} off)\n",
             t[2], t[1], t[0], p0, p1, t_coarse, t_star, std::abs(t_coarse / t_star - 1.0), t_power,
             std::abs(t_power / t_star - 1.0));
  EXPECT_LT(std::abs(t_coarse / t_star - 1.0), 2e-5);  // measured 4.4e-6
  EXPECT_GT(std::abs(t_power / t_star - 1.0), 3e-4);   // measured 1.2e-3: the power is not the expansion
  EXPECT_GT(p1, p0);                                   // the fitted order drifts
  EXPECT_LT(std::abs(t_star - t[0]), std::abs(t[0] - t[1]));
}

// The extrapolation formula of the smooth profile is exact for T* + a h^2 ln h + b h^2 (any a, b,
// any h), and the order-2 Richardson value when a = 0; for a pure power h^1.45 it is not exact.
TEST(SplitBottom, H2LogHExtrapolationIsExactForItsExpansion) {
  const double T = 2.884e-5;
  for (double h : {1e-3, 1.0 / 80.0, 0.3})
    for (const auto& [a, b] : {std::pair{3e-3, -2e-4}, std::pair{-5e-2, 7e-3}, std::pair{0.0, 1e-2}}) {
      const auto t = [&](double x) { return T + a * x * x * std::log(x) + b * x * x; };
      EXPECT_NEAR(extrapolate_h2_log_h(t(h), t(2 * h), t(4 * h)), T, 1e-12 * T) << h << " " << a << " " << b;
    }
  const auto p = [&](double x) { return T + 1e-4 * std::pow(x, 1.45); };
  EXPECT_GT(std::abs(extrapolate_h2_log_h(p(0.01), p(0.02), p(0.04)) - T), 1e-3 * std::abs(p(0.01) - T));
}

// The sharp split's torque grows like ln(1/h): no extrapolation, and the summary says why.
TEST(SplitBottom, SharpSplitHasNoTorqueExtrapolation) {
  const RunResult r = run({"geometry.H=0.031", "geometry.split_width=0", "grid.nr=80", "grid.nz=40"});
  ASSERT_TRUE(r.converged);
  const auto& e = r.summary["torque_extrapolation"];
  EXPECT_FALSE(e.contains("torque_drive_Nm")) << e.dump();
  EXPECT_NE(e["reason"].get<std::string>().find("sharp split"), std::string::npos) << e.dump();
}

// With the smooth (C1) fall of the bottom speed over a resolved width the torque converges at
// better than first order (w = 10 mm, uniform grids 20 x 10 ... 80 x 40, faces on the ends of the fall).
TEST(SplitBottom, SmoothRampTorqueConverges) {
  std::vector<double> t;
  for (int k = 0; k < 3; ++k) {
    const RunResult r = run({"geometry.H=0.031", "geometry.split_width=0.01", "geometry.split_profile=\"smooth\"",
                             "grid.r_beta=0", "grid.z_beta=0", fmt::format("grid.nr={}", 20 << k),
                             fmt::format("grid.nz={}", 10 << k), "solver.ftol=1e-12"});
    ASSERT_TRUE(r.converged);
    t.push_back(r.summary["torque_drive_Nm"].get<double>());
  }
  const double pt = std::log2(std::abs(t[0] - t[1]) / std::abs(t[1] - t[2]));
  fmt::print("  torque (smooth 10 mm ramp): {:.6e} {:.6e} {:.6e}  observed order {:.2f}\n", t[0], t[1], t[2], pt);
  EXPECT_GT(pt, 1.2);
}

// Start-up from a seeded (uniform, small) fluidity: IDA to the detected steady state, KINSOL
// polish; the series carry torques and band parameters, the start-up torque overshoot relaxes, and the
// polished state is the direct steady solution (same probes and torque to solver tolerance).
TEST(SplitBottom, StartUpReachesTheDirectSteadyState) {
  const std::vector<std::string> grid = {"geometry.H=0.02", "grid.nr=30", "grid.nz=15", "solver.ftol=1e-11"};
  std::vector<std::string> t = grid;
  t.push_back("case.mode=\"transient-to-steady\"");
  const RunResult tr = run(t);
  const RunResult st = run(grid);
  ASSERT_EQ(tr.state, EndState::steady);
  ASSERT_TRUE(tr.converged && st.converged);
  const auto& times = tr.data.times;
  ASSERT_GT(times.size(), 5u);
  auto series = [&](const std::string& name) -> const std::vector<double>& {
    for (const auto& f : tr.data.series_scalars)
      if (f.name == name) return f.values;
    ADD_FAILURE() << "no series " << name;
    static const std::vector<double> none;
    return none;
  };
  const auto& torque = series("torque_drive");
  ASSERT_EQ(torque.size(), times.size());
  // velocity-driven start from a small fluidity: the nearly rigid material first carries a large
  // stress (P/g is large), which relaxes as g grows: the torque overshoots and falls
  EXPECT_GT(torque.front(), 10.0 * torque.back());
  EXPECT_EQ(series("R_c").size(), times.size());
  EXPECT_GT(series("R_c").back(), 0.0);
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_NEAR(probe(tr, k), probe(st, k), 1e-7) << "probe " << k;
  const double a = tr.summary["torque_drive_Nm"].get<double>(), b = st.summary["torque_drive_Nm"].get<double>();
  EXPECT_NEAR(a / b, 1.0, 1e-7);
}
