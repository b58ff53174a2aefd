// The 1D speed benchmark (see include/ngf/sim/bench.hpp).
#include "ngf/sim/bench.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <iostream>

#include "ngf/config/case.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/solvers/kinsol_driver.hpp"
#include "ngf/scenes/split_bottom.hpp"
#include "ngf/sim/runner.hpp"
#include "ngf/version.hpp"
#include "ngf/errors.hpp"
#include <sstream>
#include <functional>

namespace ngf {

double cost_floor(Case& c, const std::vector<double>& y, int repeats) {
  if (c.scene() == "split_bottom") {
    const SplitBottomSetup scene = build_split_bottom(c);
    const AntiPlaneModel model(scene.spec);
    return time_factor_and_solve(model, y, repeats > 0 ? repeats : 5);
  }
  const SceneSetup scene = build_scene(c);
  const AntiPlaneModel model(scene.spec);
  return time_factor_and_solve(model, y, repeats > 0 ? repeats : 20);
}

int run_bench(const std::string& cases_dir, const std::string& csv_path, int repeats, long n_cells) {
  namespace fs = std::filesystem;
  std::vector<fs::path> cases;
  for (const auto& e : fs::directory_iterator(cases_dir))
    if (e.path().extension() == ".toml") cases.push_back(e.path());
  std::sort(cases.begin(), cases.end());
  std::string csv = "case,mode,n,min_wall_s,floor_s,ratio_to_floor,newton_iters,ida_steps\n";
  std::cout << fmt::format("{:<22} {:<20} {:>7} {:>12} {:>12} {:>9} {:>7} {:>7}\n", "case", "mode", "grid", "min time ms",
                           "floor ms", "x floor", "newton", "steps");
  for (const auto& path : cases) {
    const Case probe = Case::load_file(path.string());
    if (!probe.str("series.key").empty()) continue;  // series: benchmark their single-run counterpart
    const bool two_d = probe.scene() == "split_bottom";
    for (const std::string mode : {"steady", "transient-to-steady"}) {
      // 2D: the default 120 x 60 grid (n_cells does not apply)
      const std::vector<std::string> sets = two_d ? std::vector<std::string>{"case.mode=" + mode}
                                                  : std::vector<std::string>{"case.mode=" + mode, "grid.n=" + std::to_string(n_cells)};
      double best = INFINITY, floor = INFINITY;
      long newton = 0, steps = 0, out_grid_nr = 0, out_grid_nz = 0;
      for (int r = 0; r < repeats; ++r) {
        Case c = Case::load_file(path.string(), sets);
        const RunOutput out = run_case(c);
        best = std::min(best, out.summary["solve_wall_time_s"].get<double>());
        newton = out.summary["stats"]["kinsol"]["newton_iters"].get<long>();
        steps = out.summary["stats"]["ida"]["steps"].get<long>();
        if (two_d) {
          out_grid_nr = out.summary["grid"]["nr"].get<long>();
          out_grid_nz = out.summary["grid"]["nz"].get<long>();
        }
        if (r == 0) {
          Case c2 = Case::load_file(path.string(), sets);
          floor = cost_floor(c2, out.y);
        }
      }
      const std::string name = path.stem().string();
      const std::string grid = two_d ? fmt::format("{}x{}", out_grid_nr, out_grid_nz) : std::to_string(n_cells);
      std::cout << fmt::format("{:<22} {:<20} {:>7} {:>12.3f} {:>12.4f} {:>9.1f} {:>7} {:>7}\n", name, mode, grid,
                               1e3 * best, 1e3 * floor, best / floor, newton, steps);
      csv += fmt::format("{},{},{},{:.6g},{:.6g},{:.4g},{},{}\n", name, mode, grid, best, floor, best / floor, newton, steps);
    }
  }
  if (!csv_path.empty()) {
    fs::create_directories(fs::path(csv_path).parent_path());
    write_text_atomic(csv_path, csv);
    std::cout << "written: " << csv_path << "\n";
  }
  return 0;
}


int run_bench_sbsc(const std::string& case_path, const std::string& csv_path, const std::string& reference_path,
                   int repeats) {
  namespace fs = std::filesystem;
  if (repeats < 1) throw InputError("bench: --repeats must be at least 1");
  std::string case_text;
  {
    std::ifstream in(case_path);
    if (!in) throw InputError("bench: cannot read " + case_path);
    std::stringstream ss;
    ss << in.rdbuf();
    case_text = ss.str();
  }
  auto run_grid = [&](int nr, int nz, std::vector<std::string> extra = {}) {
    std::vector<std::string> sets = {"grid.nr=" + std::to_string(nr), "grid.nz=" + std::to_string(nz), "case.mode=\"steady\"",
                                     "series.key=\"\""};
    sets.insert(sets.end(), extra.begin(), extra.end());
    Case c = Case::load_file(case_path, sets);
    return std::make_pair(run_case(c), c);
  };
  // reference (cached)
  nlohmann::json ref;
  if (fs::exists(reference_path)) {
    std::ifstream in(reference_path);
    ref = nlohmann::json::parse(in);
  }
  // the cached reference is valid for the same case text and program version only
  const std::string key = fmt::format("{:x}", std::hash<std::string>{}(case_text + ngf::version));
  if (!ref.contains("probes") || ref.value("case", "") != case_path || ref.value("key", "") != key) {
    std::cout << "computing the reference on 320 x 160 and 480 x 240 cells (once; cached in " << reference_path << ")\n";
    const auto [a, ca] = run_grid(320, 160, {"solver.ftol=1e-11"});
    const auto [b, cb] = run_grid(480, 240, {"solver.ftol=1e-11"});
    std::vector<double> q;
    for (std::size_t k = 0; k < a.summary["probes"].size(); ++k) {
      const double qa = a.summary["probes"][k]["w_norm"].get<double>(), qb = b.summary["probes"][k]["w_norm"].get<double>();
      q.push_back(qb + (qb - qa) / (1.5 * 1.5 - 1.0));  // second order, grids in ratio 1.5
    }
    ref = {{"case", case_path}, {"key", key}, {"probes", q}, {"grids", {"320x160", "480x240"}},
           {"method", "Richardson extrapolation, order 2, grid ratio 1.5"}, {"ngf_version", a.summary["ngf_version"]}};
    fs::create_directories(fs::path(reference_path).parent_path());
    write_text_atomic(reference_path, ref.dump(2) + "\n");
  }
  const std::vector<double> qref = ref["probes"].get<std::vector<double>>();
  std::string csv = "grid,min_wall_s,floor_s,ratio_to_floor,max_probe_error,max_probe_error_richardson\n";
  std::cout << fmt::format("{:<9} {:>10} {:>10} {:>8} {:>12} {:>14}\n", "grid", "time ms", "floor ms", "x floor", "probe err",
                           "Richardson err");
  for (const auto& [nr, nz] : std::vector<std::pair<int, int>>{{40, 20}, {80, 40}, {120, 60}, {160, 80}, {240, 120}}) {
    double best = INFINITY, err = 0.0, err_r = NAN;
    std::vector<double> y_final;
    for (int r = 0; r < repeats; ++r) {
      const auto [out, c] = run_grid(nr, nz);
      best = std::min(best, out.summary["solve_wall_time_s"].get<double>());
      err = 0.0;
      err_r = out.summary["probes"][0].contains("w_norm_richardson") ? 0.0 : NAN;
      if (out.summary["probes"].size() != qref.size()) throw InputError("bench: the cached reference has other probes; delete it");
      for (std::size_t k = 0; k < qref.size(); ++k) {
        const auto& p = out.summary["probes"][k];
        err = std::max(err, std::abs(p["w_norm"].get<double>() - qref[k]));
        if (p.contains("w_norm_richardson")) err_r = std::max(err_r, std::abs(p["w_norm_richardson"].get<double>() - qref[k]));
      }
      y_final = out.y;
    }
    Case c = Case::load_file(case_path, {"grid.nr=" + std::to_string(nr), "grid.nz=" + std::to_string(nz), "series.key=\"\""});
    const double floor = cost_floor(c, y_final);
    const std::string grid = fmt::format("{}x{}", nr, nz);
    std::cout << fmt::format("{:<9} {:>10.1f} {:>10.2f} {:>8.1f} {:>12.2e} {:>14.2e}\n", grid, 1e3 * best, 1e3 * floor, best / floor,
                             err, err_r);
    csv += fmt::format("{},{:.6g},{:.6g},{:.4g},{:.4g},{:.4g}\n", grid, best, floor, best / floor, err, err_r);
  }
  if (!csv_path.empty()) {
    fs::create_directories(fs::path(csv_path).parent_path());
    write_text_atomic(csv_path, csv);
    std::cout << "written: " << csv_path << "\n";
  }
  return 0;
}

}  // namespace ngf
