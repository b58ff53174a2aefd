// Regression: every shipped case (one test per case and series member), shrunk by overrides, against blessed reference data in
// tests/reference/<case>.json. One tolerance rule for every scalar of a steady state: |a - b| <=
// 1e-7 |b| + 1e-12 (the steady residual target is 1e-10, so a correct build reproduces far below
// that); 100 solver.rtol in place of 1e-7 for the end of a transient (mode "transient").
// The references are regenerated only on purpose, by scripts/bless_reference.sh, which sets
// NGF_BLESS=1; the commit that changes them must say why the numbers changed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <set>

#include "ngf/config/config.hpp"
#include "ngf/sim/simulation.hpp"
#include "ngf/version.hpp"
#include "support/cases.hpp"

using namespace ngf;
namespace fs = std::filesystem;

namespace {

// The scalars compared: flat name -> value (numbers only; a null, e.g. no dome crossing, is
// recorded as the string "null" elsewhere and compared as such).
std::map<std::string, double> scalars(const nlohmann::json& s) {
  std::map<std::string, double> out;
  for (const char* k : {"wall_stress_ratio", "wall_shear_stress_Pa", "flow_rate_m2_per_s", "max_g_per_s", "w_wall",
                        "torque_per_height_N", "torque_drive_Nm", "torque_still_Nm"})
    if (s.contains(k)) out[k] = s[k].get<double>();
  // the parameters of an ill-conditioned erf fit (a dome below the mid-plane) are not physical and
  // not reproducible: they are not compared
  const bool fit_usable = s.contains("band_fit") && !s["band_fit"]["ill_conditioned"].get<bool>();
  for (const char* group : {"band_fit", "dome_height_m"})
    if (s.contains(group) && (std::string(group) != "band_fit" || fit_usable))
      for (auto it = s[group].begin(); it != s[group].end(); ++it)
        if (it.value().is_number()) out[std::string(group) + "." + it.key()] = it.value().get<double>();
  // a scheduled transient: where each stage ended and the wall travel, where every stage ran its
  // duration (the time an until-steady stage ends is the first IDA step below ss_tol, or a
  // hand-over: it moves by a step length with the step sequence, and the later stages with it)
  bool planned = s.contains("stages");
  if (planned)
    for (const auto& st : s["stages"]) planned = planned && st["end_reason"].get<std::string>() == "duration";
  if (planned)
    for (std::size_t i = 0; i < s["stages"].size(); ++i) {
      out["stage" + std::to_string(i) + ".end_s"] = s["stages"][i]["end_s"].get<double>();
      out["stage" + std::to_string(i) + ".wall_travel"] = s["stages"][i]["wall_travel"].get<double>();
    }
  for (std::size_t i = 0; i < s["probes"].size(); ++i)
    for (const char* k : {"w_norm", "g_per_s", "mu"})
      out["probe" + std::to_string(i) + "." + k] = s["probes"][i][k].get<double>();
  return out;
}

// One regression member: a shipped case (a series contributes every member), shrunk.
struct Member {
  fs::path path;
  std::vector<std::string> shrink, overrides;  // the shrinking overrides; all overrides
  std::string name;
};

std::vector<Member> members() {
  std::vector<Member> out;
  for (const auto& path : test::shipped_cases()) {
    const CaseConfig probe = load_case_file(path.string());
    const std::vector<std::string> shrink = test::shrink(probe.scene);
    if (!probe.is_series()) {
      out.push_back({path, shrink, shrink, probe.name});
      continue;
    }
    for (double v : probe.series.values) {
      const std::string name = probe.name + "_" + fmt::format("{}", v);
      std::vector<std::string> o = shrink;
      o.push_back(probe.series.key + "=" + fmt::format("{}", v));
      o.push_back("case.name=\"" + name + "\"");
      o.push_back("series.key=\"\"");
      out.push_back({path, shrink, o, name});
    }
  }
  return out;
}

class Regression : public ::testing::TestWithParam<Member> {};

}  // namespace

TEST(RegressionSet, EveryReferenceHasAMember) {
  std::set<std::string> names;
  for (const auto& m : members()) names.insert(m.name);
  for (const auto& e : fs::directory_iterator("tests/reference"))
    EXPECT_TRUE(names.count(e.path().stem().string())) << e.path() << " belongs to no shipped case";
}

TEST_P(Regression, MatchesBlessedReference) {
  const Member& m = GetParam();
  const CaseConfig c = load_case_file(m.path.string(), m.overrides);
  const RunResult r = Simulation(c).run();
  // A steady state (solved, or reached and polished) reproduces to far below its residual target
  // 1e-10; the end of a transient only to IDA's tolerance, as another build may take other steps:
  // 100 solver.rtol (1e-4 by default) there.
  const bool transient_end = c.mode == Mode::transient;
  const double rel = transient_end ? 100.0 * c.solver.rtol : 1e-7;
  if (transient_end) ASSERT_EQ(r.summary["state"].get<std::string>(), "transient") << m.path;
  else ASSERT_TRUE(r.converged) << m.path;
  const auto got = scalars(r.summary);
  const fs::path ref_path = fs::path("tests/reference") / (m.name + ".json");
  if (std::getenv("NGF_BLESS") != nullptr) {
    nlohmann::json j;
    j["provenance"] = {{"ngf_version", ngf::version}, {"case", m.path.string()}, {"overrides", m.shrink},
                       {"how", "scripts/bless_reference.sh (NGF_BLESS=1 test_regression)"}};
    j["scalars"] = got;
    fs::create_directories(ref_path.parent_path());
    std::ofstream(ref_path) << j.dump(2) << "\n";
    return;
  }
  std::ifstream in(ref_path);
  ASSERT_TRUE(in) << "missing reference " << ref_path << ": run scripts/bless_reference.sh";
  const nlohmann::json ref = nlohmann::json::parse(in);
  const auto& want = ref["scalars"];
  EXPECT_EQ(want.size(), got.size()) << m.path;
  for (const auto& [k, v] : got) {
    ASSERT_TRUE(want.contains(k)) << m.path << ": reference lacks " << k;
    const double b = want[k].get<double>();
    EXPECT_LE(std::abs(v - b), rel * std::abs(b) + 1e-12) << m.name << " " << k << ": got " << v << ", blessed " << b;
  }
}

INSTANTIATE_TEST_SUITE_P(ShippedCases, Regression, ::testing::ValuesIn(members()),
                         [](const ::testing::TestParamInfo<Member>& info) {
                           std::string n = info.param.name;
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });
