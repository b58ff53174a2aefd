// Tests of `ngf check` (src/studies/check.cpp), label `check`:
//  1. homogeneous planar shear: the IDA steady limit, the direct KINSOL solve and the reduced form
//     coincide to round-off;
//  2. a weak pressure variation of relative size eps over a stress-driven layer (gravity with a small
//     drho): the difference between the dynamic and the reduced forms scales as eps^2 (fitted
//     slope 2 +- 0.15);
//  3. sub-yield creep: both forms give the same leading-order decay length of g (xi);
//  4. every shipped case (shrunk grids; a series case on its first member) runs through the check
//     with every stage converging and the 1 vs 2 agreement holding.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fmt/core.h>

#include "ngf/config/config.hpp"
#include "ngf/studies/check.hpp"
#include "support/cases.hpp"
#include "ngf/sim/simulation.hpp"

using namespace ngf;

namespace {

std::string num(double v) { return fmt::format("{:.17g}", v); }

const std::vector<double>& field(const RunResult& r, const std::string& name) {
  for (const auto& f : r.data.fields)
    if (f.name == name) return f.values;
  throw std::runtime_error("no field " + name);
}

double jd(const nlohmann::ordered_json& j, const std::string& a, const std::string& b) { return j.at(a).at(b).get<double>(); }

// least-squares slope of y(x) over the points with lo <= x <= hi
double slope(const std::vector<double>& x, const std::vector<double>& y, double lo, double hi) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (x[i] < lo || x[i] > hi) continue;
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
    ++n;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// Stress-driven planar shear, mu = tau/P_top = 0.2 > mu_s = 0.1; the weight of the layer changes P by
// the relative amount eps over the depth L = 10 xi (eps = 0: homogeneous).
std::string layer_case(double eps) {
  const double P_top = 100.0, L = 0.05, phi = 0.64, G = 9.81;
  const double drho = eps > 0 ? eps * P_top / (phi * G * L) : 2.0;
  return fmt::format(
      "[case]\nscene = 'planar_shear'\nmode = 'steady'\n[material]\ndrho = {}\n[geometry]\nL = {}\n"
      "[pressure]\nP_top = {}\ngravity = {}\n[drive]\nkind = 'stress'\nwall_stress = {}\n[grid]\nn = 80\n"
      "[check]\nstability = false\n",
      num(drho), num(L), num(P_top), eps > 0 ? "true" : "false", num(0.2 * P_top));
}

}  // namespace

// solver.ftol = 1e-12: the two steady solves agree to about ftol, the forms exactly (g = g_loc).
TEST(Check, HomogeneousShearAllThreeCoincide) {
  const CaseConfig c = load_case_text(layer_case(0.0), "homogeneous", {"check.stability=true", "solver.ftol=1e-12"});
  const CheckReport r = run_check(c);
  std::cout << r.text;
  EXPECT_TRUE(r.passed);
  EXPECT_LT(jd(r.json, "ida_vs_kinsol", "max_dw_over_w_wall"), 1e-10);
  EXPECT_LT(jd(r.json, "ida_vs_kinsol", "max_dg_over_max_g"), 1e-10);
  EXPECT_LT(jd(r.json, "dynamic_vs_reduced", "max_dw_over_w_wall"), 1e-10);
  EXPECT_LT(jd(r.json, "dynamic_vs_reduced", "max_dg_over_max_g"), 1e-10);
  EXPECT_TRUE(r.json["stability"]["returned"].get<bool>());
  EXPECT_DOUBLE_EQ(jd(r.json, "validity", "fraction_below_0.1"), 1.0);
}

TEST(Check, FormDifferenceScalesAsEpsSquared) {
  std::vector<double> le, lw, lg;
  for (double eps : {0.005, 0.01, 0.02, 0.04}) {
    const CaseConfig c = load_case_text(layer_case(eps), "weak_gravity");
    const CheckReport r = run_check(c);
    ASSERT_TRUE(r.json["ida_vs_kinsol"]["pass"].get<bool>()) << r.text;
    const double dw = jd(r.json, "dynamic_vs_reduced", "max_dw_over_w_wall");
    const double dg = jd(r.json, "dynamic_vs_reduced", "max_dg_over_max_g");
    fmt::print("  eps = {:.4f}: max|dw|/w_wall = {:.3e}, max|dg|/max g = {:.3e}\n", eps, dw, dg);
    le.push_back(std::log(eps));
    lw.push_back(std::log(dw));
    lg.push_back(std::log(dg));
  }
  const double sw = slope(le, lw, -1e9, 1e9), sg = slope(le, lg, -1e9, 1e9);
  fmt::print("  fitted slopes: w {:.4f}, g {:.4f}\n", sw, sg);
  EXPECT_NEAR(sg, 2.0, 0.15);
  EXPECT_NEAR(sw, 2.0, 0.15);
}

// Sub-yield creep (as in tests/test_physics.cpp): mu = 0.05 < mu_s = 0.1 uniform, g = 1e-6 1/s
// prescribed at the driving wall, zero flux at the fixed one; L = 15 xi, 10 cells per xi. Both forms
// decay as exp(-(L - y)/xi) to leading order: the fitted slopes of ln g over [3, 12] xi agree with
// each other to 1e-3 and with 1/xi to 1 % (discretisation (h/xi)^2/24 ~ 4e-4, boundary 1 - tanh(3)).
TEST(Check, SubYieldCreepSameDecayLength) {
  const double mu_s = 0.1, A = 0.4, d = 2.4e-3, mu = 0.05, P = 100.0;
  const double xi = A * d / std::sqrt(mu_s - mu), L = 15 * xi;
  const std::string text = fmt::format(
      "[case]\nscene = 'planar_shear'\nmode = 'steady'\n[geometry]\nL = {}\n[pressure]\nP_top = {}\ngravity = false\n"
      "[drive]\nkind = 'stress'\nwall_stress = {}\n[fluidity]\nbc_hi = 'value'\ng_hi = 1e-6\n[grid]\nn = 150\n"
      "[solver]\nsequencing = false\n[check]\nstability = false\n",
      num(L), num(P), num(mu * P));
  const CaseConfig c = load_case_text(text, "creep");
  const CheckReport rep = run_check(c);
  std::cout << rep.text;
  EXPECT_TRUE(rep.json["ida_vs_kinsol"]["pass"].get<bool>());
  // the fields of the two steady stages, as the check computes them
  CaseConfig cd = c, cr = c;
  cd.form = Form::dynamic;
  cr.form = Form::reduced;
  const RunResult rd = Simulation(cd).run(), rr = Simulation(cr).run();
  std::vector<double> x(rd.data.centres.size()), ld(x.size()), lr(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = rd.data.centres[i] / xi;
    ld[i] = std::log(field(rd, "g")[i]);
    lr[i] = std::log(field(rr, "g")[i]);
  }
  const double sd = slope(x, ld, 3, 12), sr = slope(x, lr, 3, 12);
  fmt::print("  creep: slope of ln g x xi: dynamic {:.6f}, reduced {:.6f}\n", sd, sr);
  EXPECT_NEAR(sd, sr, 1e-3);
  EXPECT_NEAR(sd, 1.0, 1e-2);
  EXPECT_NEAR(sr, 1.0, 1e-2);
}

TEST(Check, EveryShippedCaseIdaAgreesWithKinsol) {
  const auto files = test::shipped_cases();
  ASSERT_FALSE(files.empty());
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    const CaseConfig c = test::load_shrunk(f);
    const CheckReport r = run_check(c);
    std::cout << r.text;
    for (const auto& s : r.json["stages"]) EXPECT_TRUE(s["ok"].get<bool>()) << s.dump();
    EXPECT_TRUE(r.json["ida_vs_kinsol"]["pass"].get<bool>());
    EXPECT_LT(jd(r.json, "ida_vs_kinsol", "max_dw_over_w_wall"), 1e-6);
    EXPECT_LT(jd(r.json, "ida_vs_kinsol", "max_dg_over_max_g"), 1e-6);
    if (r.json["stability"]["ran"].get<bool>()) {
      EXPECT_TRUE(r.json["stability"]["returned"].get<bool>());
    }
  }
}

TEST(Check, WritesReportAndFields) {
  const CaseConfig c = load_case_file("cases/annular.toml", {"grid.n=40", "check.stability=false"});
  const std::string dir = (std::filesystem::temp_directory_path() / "ngf_test_check_out").string();
  std::filesystem::remove_all(dir);
  const CheckReport r = run_check_and_write(c, dir);
  EXPECT_TRUE(std::filesystem::exists(dir + "/check.json"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/check_fields.h5"));
  EXPECT_FALSE(r.text.empty());
  std::filesystem::remove_all(dir);
}

// On the most strongly clustered grids that ngf accepts (the largest cell close to 1e6 times the
// smallest, cells of 1e-9 m at a wall), the direct steady solve and IDA's steady limit (polished)
// give the same scalars to 1e-8: wall stress, torque, flow rate and probes. The wall flux comes
// from the momentum balance carried from the best-determined face, not from the velocity
// difference across a thin wall cell (which the steady tolerance leaves uncertain by 5e-4 of the
// stress there).
TEST(Check, StretchedGridsRoutesAgreeInEveryScalar) {
  for (const char* name : {"annular", "planar_shear", "planar_shear_gravity", "chute"})
    for (const char* cluster : {"low", "high", "both"}) {
      SCOPED_TRACE(std::string(name) + " cluster " + cluster);
      const CaseConfig c = load_case_file(std::string("cases/") + name + ".toml",
                                          {std::string("grid.cluster=\"") + cluster + "\"", "grid.beta=7.6",
                                           "check.stability=false"});
      const CheckReport r = run_check(c);
      ASSERT_TRUE(r.json["ida_vs_kinsol"]["available"].get<bool>()) << r.text;
      EXPECT_TRUE(r.json["ida_vs_kinsol"]["pass"].get<bool>()) << r.text;
      EXPECT_LE(jd(r.json, "ida_vs_kinsol", "worst_asserted_scalar_diff"), 1e-8) << r.text;
    }
}

// The verdict is the numerics (IDA limit = KINSOL) and the stability; the form difference is
// physics and enters the verdict only where the case bounds it. The weak-gravity layer at
// eps = 0.04 has forms 1e-3 apart: without a bound the check passes and says it did not assert
// the forms; with a bound below the difference it fails; the report says where the differences
// are largest, with the validity there, and how large they are where the linearisation holds.
TEST(Check, FormDifferenceIsAVerdictOnlyWhereTheCaseBoundsIt) {
  const CaseConfig free_case = load_case_text(layer_case(0.04), "weak_gravity");
  ASSERT_TRUE(std::isnan(free_case.check.max_dw_forms) && std::isnan(free_case.check.max_dg_forms)) << "default: no bound";
  const CheckReport r = run_check(free_case);
  EXPECT_TRUE(r.passed) << r.text;
  const auto& f = r.json["dynamic_vs_reduced"];
  EXPECT_FALSE(f["asserted"].get<bool>());
  EXPECT_FALSE(f.contains("pass"));
  EXPECT_TRUE(r.text.find("not asserted") != std::string::npos) << r.text;
  const double dg = f["max_dg_over_max_g"].get<double>();
  EXPECT_GT(dg, 1e-5);
  ASSERT_TRUE(f["max_dg_at"].contains("y_m")) << f.dump();
  EXPECT_TRUE(f["max_dg_at"].contains("validity"));
  EXPECT_EQ(f["where_validity_below_0.1"]["cells"].get<long>() + f["where_validity_above_0.1"]["cells"].get<long>(), 80);
  // the largest difference of the two regions is the overall one (a region without cells has none)
  double regions_max = 0.0;
  for (const char* region : {"where_validity_below_0.1", "where_validity_above_0.1"}) {
    const auto& g = f.at(region);
    if (g.at("cells").get<long>() > 0) regions_max = std::max(regions_max, g.at("max_dg_over_max_g").get<double>());
    else EXPECT_FALSE(g.contains("max_dg_over_max_g")) << region;
  }
  EXPECT_EQ(regions_max, dg);
  const CheckReport bounded = run_check(with_overrides(free_case, {fmt::format("check.max_dg_forms={:.17g}", 0.5 * dg)}));
  EXPECT_FALSE(bounded.passed) << bounded.text;
  EXPECT_TRUE(bounded.json["dynamic_vs_reduced"]["asserted"].get<bool>());
  EXPECT_FALSE(bounded.json["dynamic_vs_reduced"]["pass"].get<bool>());
  const CheckReport loose = run_check(with_overrides(free_case, {fmt::format("check.max_dg_forms={:.17g}", 2.0 * dg)}));
  EXPECT_TRUE(loose.passed) << loose.text;
}
