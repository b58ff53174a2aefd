// Test support: the shipped cases and how tests shrink them (regression, check, studies): one
// rule for every test that runs a shipped case on a small grid.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"

namespace ngf::test {

// cases/*.toml, sorted (tests run from the source tree).
std::vector<std::filesystem::path> shipped_cases();
// The overrides that shrink a case of this scene: 60 cells in 1D, 32 x 16 in the split-bottom cell.
std::vector<std::string> shrink(SceneKind scene);
// A shipped case loaded on its small grid, with more overrides.
CaseConfig load_shrunk(const std::filesystem::path& path, std::vector<std::string> more = {});

}  // namespace ngf::test
