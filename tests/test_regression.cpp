// Regression: every shipped case, shrunk by overrides, against blessed reference data in
// tests/reference/<case>.json. One tolerance rule for every scalar: |a - b| <= 1e-7 |b| + 1e-12
// (the steady residual target is 1e-10, so a correct build reproduces far below that).
// The references are regenerated only on purpose, by scripts/bless_reference.sh, which sets
// NGF_BLESS=1; the commit that changes them must say why the numbers changed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>

#include "ngf/config/case.hpp"
#include "ngf/sim/runner.hpp"
#include "ngf/version.hpp"

using namespace ngf;
namespace fs = std::filesystem;

namespace {

const std::vector<std::string> shrink_1d = {"grid.n=60"};
const std::vector<std::string> shrink_2d = {"grid.nr=32", "grid.nz=16"};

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
  for (std::size_t i = 0; i < s["probes"].size(); ++i)
    for (const char* k : {"w_norm", "g_per_s", "mu"})
      out["probe" + std::to_string(i) + "." + k] = s["probes"][i][k].get<double>();
  return out;
}

std::vector<fs::path> shipped_cases() {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator("cases"))
    if (e.path().extension() == ".toml") v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

TEST(Regression, ShippedCasesMatchBlessedReferences) {
  const bool bless = std::getenv("NGF_BLESS") != nullptr;
  const auto cases = shipped_cases();
  ASSERT_FALSE(cases.empty()) << "no cases/*.toml found (run from the source tree)";
  std::vector<std::pair<fs::path, Case>> members;  // series cases contribute every member
  for (const auto& path : cases) {
    const Case probe = Case::load_file(path.string());
    const auto& shrink = probe.scene() == "split_bottom" ? shrink_2d : shrink_1d;
    Case c = Case::load_file(path.string(), shrink);
    if (c.str("series.key").empty()) {
      members.emplace_back(path, c);
      continue;
    }
    for (double v : c.list("series.values")) {
      const std::string name = c.name() + "_" + fmt::format("{}", v);
      members.emplace_back(path, c.with(c.str("series.key") + "=" + fmt::format("{}", v))
                                     .with("case.name=\"" + name + "\"")
                                     .with("series.key=\"\""));
    }
  }
  for (auto& [path, c] : members) {
    const auto& shrink = c.scene() == "split_bottom" ? shrink_2d : shrink_1d;
    const RunOutput r = run_case(c);
    ASSERT_TRUE(r.converged) << path;
    const auto got = scalars(r.summary);
    const fs::path ref_path = fs::path("tests/reference") / (c.name() + ".json");
    if (bless) {
      nlohmann::json j;
      j["provenance"] = {{"ngf_version", ngf::version}, {"case", path.string()}, {"overrides", shrink},
                         {"how", "scripts/bless_reference.sh (NGF_BLESS=1 test_regression)"}};
      j["scalars"] = got;
      fs::create_directories(ref_path.parent_path());
      std::ofstream(ref_path) << j.dump(2) << "\n";
      continue;
    }
    std::ifstream in(ref_path);
    ASSERT_TRUE(in) << "missing reference " << ref_path << ": run scripts/bless_reference.sh";
    const nlohmann::json ref = nlohmann::json::parse(in);
    const auto& want = ref["scalars"];
    EXPECT_EQ(want.size(), got.size()) << path;
    for (const auto& [k, v] : got) {
      ASSERT_TRUE(want.contains(k)) << path << ": reference lacks " << k;
      const double b = want[k].get<double>();
      EXPECT_LE(std::abs(v - b), 1e-7 * std::abs(b) + 1e-12) << path << " " << k << ": got " << v << ", blessed " << b;
    }
  }
}
