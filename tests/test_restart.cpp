// Restarts (initial.kind = "file"): a run continued from its checkpoint matches the uninterrupted
// run to the integration tolerance, and a start from a result on another grid (carried over
// conservatively) ends in the same steady state as a direct solve on that grid.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <iostream>
#include <unistd.h>

#include "ngf/config/config.hpp"
#include "ngf/errors.hpp"
#include "ngf/sim/simulation.hpp"

using namespace ngf;
namespace fs = std::filesystem;

namespace {

const char* kProtocol = R"(
[case]
scene = "annular"
mode = "transient"
[grid]
n = 80
[solver]
rtol = 1e-9
atol = 1e-11
[[schedule.stage]]
name = "shear"
duration = 20.0
[[schedule.stage]]
name = "stop"
duration = 4.0
drive.inner_speed = 0.0
[[schedule.stage]]
name = "ramp"
duration = 10.0
drive.inner_speed = { ramp_to = 0.02 }
)";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / fmt::format("ngf_test_restart_{}_{}", name, ::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

double max_rel_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) m = std::max(m, std::abs(a[k] - b[k]) / (1.0 + std::abs(b[k])));
  return m;
}

}  // namespace

TEST(Restart, ContinuedFromACheckpointMatchesTheUninterruptedRun) {
  const fs::path dir = scratch("ck");
  const fs::path ck = dir / "run.checkpoint.h5";
  // the uninterrupted run, writing a checkpoint every 100 IDA steps (the last one is mid-schedule)
  Simulation full(load_case_text(kProtocol, "ck", {"output.checkpoint_steps=100"}));
  full.set_checkpoint_path(ck.string());
  const RunResult a = full.run();
  ASSERT_TRUE(fs::exists(ck));
  const fs::path kept = dir / "kept.h5";
  fs::copy_file(ck, kept);
  Simulation resumed(load_case_text(kProtocol, "ck",
                                    {"initial.kind=\"file\"", fmt::format("initial.file=\"{}\"", kept.string()),
                                     "initial.resume=true"}));
  const RunResult b = resumed.run();
  const double t_resume = b.summary["stages"][0]["start_s"].get<double>();
  EXPECT_GT(b.summary["t_final_s"].get<double>(), 0.0);
  EXPECT_EQ(b.summary["t_final_s"].get<double>(), a.summary["t_final_s"].get<double>());
  // resumed inside the schedule, not at its start
  EXPECT_GT(b.summary["stages"].size(), 0u);
  EXPECT_LT(b.summary["stages"].size(), a.summary["stages"].size() + 1);
  EXPECT_NE(b.summary["solve_path"].get<std::string>().find("resumed"), std::string::npos) << b.summary["solve_path"];
  // the end states agree to the integration tolerance (rtol 1e-9: IDA restarts at order 1 there)
  std::cout << fmt::format("  resumed at t = {:.6g} s: max relative difference of the end states {:.3g}\n", t_resume, max_rel_diff(b.y, a.y));
  EXPECT_LT(max_rel_diff(b.y, a.y), 1e-6) << "resumed vs uninterrupted";
  EXPECT_NEAR(b.summary["wall_travel"].get<double>(), a.summary["wall_travel"].get<double>(), 1e-12);
  fs::remove_all(dir);
}

TEST(Restart, FromAResultOnAnotherGridReachesTheDirectSteadyState) {
  const fs::path dir = scratch("grid");
  // a steady result on 60 cells, written as a run writes it
  RunResult coarse = Simulation(load_case_file("cases/annular.toml", {"grid.n=60"})).run();
  write_result(coarse, "coarse", (dir / "coarse").string());
  // a transient-to-steady run on 150 cells from it, and the direct steady solve on 150 cells
  const std::string file = fmt::format("initial.file=\"{}\"", (dir / "coarse").string());
  const RunResult restarted = Simulation(load_case_file("cases/annular.toml", {"grid.n=150", "case.mode=\"transient-to-steady\"",
                                                                                "initial.kind=\"file\"", file}))
                                  .run();
  const RunResult direct = Simulation(load_case_file("cases/annular.toml", {"grid.n=150"})).run();
  ASSERT_TRUE(restarted.converged);
  EXPECT_NE(restarted.summary["solve_path"].get<std::string>().find("carried conservatively from 60 to 150"),
            std::string::npos)
      << restarted.summary["solve_path"];
  // two verified steady states of the same equations (residual <= 1e-10)
  EXPECT_LT(max_rel_diff(restarted.y, direct.y), 1e-7);
  // a steady solve from the carried state (its first guess) lands on the same state too
  const RunResult steady = Simulation(load_case_file("cases/annular.toml", {"grid.n=150", "initial.kind=\"file\"", file})).run();
  EXPECT_LT(max_rel_diff(steady.y, direct.y), 1e-7);
  fs::remove_all(dir);
}

TEST(Restart, BadRestartsAreInputErrorsNamingTheFile) {
  EXPECT_THROW(Simulation(load_case_file("cases/annular.toml", {"initial.kind=\"file\"", "initial.file=\"/nonexistent/x.h5\""}))
                   .run(),
               InputError);
  // a result of another scene
  const fs::path dir = scratch("bad");
  RunResult planar = Simulation(load_case_file("cases/planar_shear.toml", {"grid.n=40"})).run();
  write_result(planar, "p", (dir / "p").string());
  try {
    Simulation(load_case_file("cases/annular.toml",
                              {"initial.kind=\"file\"", fmt::format("initial.file=\"{}\"", (dir / "p").string())}))
        .run();
    FAIL() << "a planar result accepted for an annulus";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("planar_shear"), std::string::npos) << e.what();
  }
  // initial.file without initial.kind = "file"
  EXPECT_THROW(load_case_file("cases/annular.toml", {"initial.file=\"x.h5\""}), InputError);
  // resume of a steady case
  EXPECT_THROW(load_case_file("cases/annular.toml", {"initial.kind=\"file\"", "initial.file=\"x.h5\"", "initial.resume=true"}),
               InputError);
  fs::remove_all(dir);
}
