// Test support: the shipped cases and their shrinking (see cases.hpp).
#include "cases.hpp"

#include <algorithm>

namespace ngf::test {

std::vector<std::filesystem::path> shipped_cases() {
  std::vector<std::filesystem::path> v;
  for (const auto& e : std::filesystem::directory_iterator("cases"))
    if (e.path().extension() == ".toml") v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

std::vector<std::string> shrink(SceneKind scene) {
  if (is_2d(scene)) return {"grid.nr=32", "grid.nz=16"};
  return {"grid.n=60"};
}

CaseConfig load_shrunk(const std::filesystem::path& path, std::vector<std::string> more) {
  std::vector<std::string> sets = shrink(load_case_file(path.string()).scene);
  sets.insert(sets.end(), more.begin(), more.end());
  return load_case_file(path.string(), sets);
}

}  // namespace ngf::test
