// The per-scene speed benchmark (see include/ngf/studies/bench.hpp).
#include "ngf/studies/bench.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <iostream>

#include "ngf/config/config.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/sim/simulation.hpp"
#include "ngf/solvers/kinsol_driver.hpp"

namespace ngf {

double cost_floor(const CaseConfig& c, const std::vector<double>& y, int repeats) {
  Simulation sim(c);
  sim.setup();
  return time_factor_and_solve(sim.model(), y, repeats > 0 ? repeats : is_2d(c.scene) ? 5 : 20);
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
    const CaseConfig probe = load_case_file(path.string());
    if (probe.is_series()) continue;  // series: benchmark their single-run counterpart
    if (!probe.schedule.empty()) continue;  // protocols: a schedule is no steady or start-up benchmark
    const bool two_d = is_2d(probe.scene);
    for (const std::string mode : {"steady", "transient-to-steady"}) {
      // 2D: the default 120 x 60 grid (n_cells does not apply)
      const std::vector<std::string> sets = two_d ? std::vector<std::string>{"case.mode=" + mode}
                                                  : std::vector<std::string>{"case.mode=" + mode, "grid.n=" + std::to_string(n_cells)};
      double best = INFINITY, floor = INFINITY;
      long newton = 0, steps = 0, out_grid_nr = 0, out_grid_nz = 0;
      for (int r = 0; r < repeats; ++r) {
        const RunResult out = Simulation(load_case_file(path.string(), sets)).run();
        best = std::min(best, out.summary["solve_wall_time_s"].get<double>());
        newton = out.summary["stats"]["kinsol"]["newton_iters"].get<long>();
        steps = out.summary["stats"]["ida"]["steps"].get<long>();
        if (two_d) {
          out_grid_nr = out.summary["grid"]["nr"].get<long>();
          out_grid_nz = out.summary["grid"]["nz"].get<long>();
        }
        if (r == 0) {
          floor = cost_floor(load_case_file(path.string(), sets), out.y);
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


}  // namespace ngf
