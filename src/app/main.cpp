// The `ngf` command line: run a case, describe a case. Exit codes: 0 ok, 2 bad input,
// 3 solver failure or a result that fails verification, 4 internal error.
#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <cstdlib>
#include <iostream>
#include <numbers>

#include "ngf/errors.hpp"
#include "ngf/config/case.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/io/summary.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/scenes/split_bottom.hpp"
#include "ngf/sim/bench.hpp"
#include "ngf/sim/check.hpp"
#include "ngf/sim/runner.hpp"
#include "ngf/sim/series.hpp"
#include "ngf/version.hpp"

namespace {

ngf::Case load(const std::string& path, const std::vector<std::string>& sets) {
  return path.empty() ? ngf::Case::builtin_default(sets) : ngf::Case::load_file(path, sets);
}

int describe(const std::string& path, const std::vector<std::string>& sets, bool template_only) {
  ngf::Case c = load(path, sets);
  if (template_only) {
    std::cout << c.template_toml();
    return 0;
  }
  if (c.scene() == "split_bottom") {
    ngf::SplitBottomSetup s = ngf::build_split_bottom(c);
    const ngf::Axis ax(s.spec.x_axis), ay(*s.spec.y_axis);
    std::cout << c.resolved_toml() << "\n";
    std::cout << fmt::format("# grid: {} x {} cells (r x z) on [{:.6g}, {:.6g}] x [0, {:.6g}] m; dr {:.4g} to {:.4g} m, "
                             "dz {:.4g} to {:.4g} m\n",
                             ax.n(), ay.n(), ax.lo(), ax.hi(), ay.hi(), ax.min_width(), ax.max_width(), ay.min_width(),
                             ay.max_width());
    std::cout << fmt::format("# unknowns: {} (omega and ln g per cell), sparse Jacobian (KLU, AMD ordering)\n",
                             2L * ax.n() * ay.n());
    std::cout << fmt::format("# pressure: {:.6g} Pa at the top to {:.6g} Pa at the bottom; floor in I: {:.6g} Pa\n",
                             s.P_top, s.spec.P.front(), s.spec.P_min);
    std::cout << fmt::format("# top: {}; split: width {:.4g} m about R_S = {:.4g} m\n",
                             s.P_top > 0 ? "plate (P_top, no shear traction)" : "free surface", s.split_width, s.R_S);
    if (ngf::is_series(c))
      std::cout << fmt::format("# series over {}: {} members\n", c.str("series.key"), c.list("series.values").size());
    return 0;
  }
  ngf::SceneSetup s = ngf::build_scene(c);
  const ngf::Axis axis(s.spec.x_axis);
  std::cout << c.resolved_toml() << "\n";
  std::cout << fmt::format("# grid: {} cells on [{:.6g}, {:.6g}] m ({}), cell widths {:.4g} to {:.4g} m\n", axis.n(),
                           axis.lo(), axis.hi(), s.coordinate, axis.min_width(), axis.max_width());
  double Pmin = s.spec.P[0], Pmax = s.spec.P[0];
  for (double P : s.spec.P) Pmin = std::min(Pmin, P), Pmax = std::max(Pmax, P);
  std::cout << fmt::format("# pressure at cell centres: {:.6g} to {:.6g} Pa; floor in I: {:.6g} Pa\n", Pmin, Pmax, s.spec.P_min);
  std::cout << fmt::format("# unknowns: {} (w and ln g per cell), banded Jacobian (bandwidth 3)\n", 2 * axis.n());
  std::cout << fmt::format("# nominal scales: w {:.6g} {}, g {:.6g} 1/s\n", s.w_wall_nominal, s.w_unit, s.g_nominal);
  const ngf::Material& m = s.spec.material;
  if (s.scene == "chute" && c.number("pressure.P_top") > 0.0) {
    std::cout << "# H_stop: the formula (pi/2) A d / sqrt(tan(theta) - mu_s) holds for P_top = 0 only "
                 "(with a top load mu = tau/P is below tan(theta) near the surface)\n";
  } else if (s.scene == "chute") {
    const double th = c.number("geometry.theta_deg") * std::numbers::pi / 180.0;
    if (std::tan(th) > m.mu_s)
      std::cout << fmt::format("# H_stop = (pi/2) A d / sqrt(tan(theta) - mu_s) = {:.6g} m (with g = 0 at the base)\n",
                               0.5 * std::numbers::pi * m.A * m.d / std::sqrt(std::tan(th) - m.mu_s));
    else
      std::cout << "# tan(theta) <= mu_s: no flow at any thickness\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ngf: non-local granular fluidity simulator (dynamic Ginzburg-Landau form, IDA + KINSOL)"};
  app.set_version_flag("--version", std::string(ngf::version));
  app.require_subcommand(1);

  std::string case_path, out_dir;
  std::vector<std::string> sets;
  auto* run = app.add_subcommand("run", "run a case (without CASE: the built-in default case, annular Couette flow)");
  run->add_option("case", case_path, "case file (TOML)");
  run->add_option("--set", sets, "override a case key: --set material.mu_s=0.2 (repeatable)")->take_all();
  run->add_option("--out", out_dir, "output directory (default: output.dir or out/<case name>)");
  auto* check = app.add_subcommand("check", "steady limit (IDA) vs direct steady solve (KINSOL) vs the reduced xi(mu) form");
  check->add_option("case", case_path, "case file (TOML)");
  check->add_option("--set", sets, "override a case key (repeatable)")->take_all();
  check->add_option("--out", out_dir, "output directory (default: out/<case name>/check)");
  auto* desc = app.add_subcommand("describe", "print the resolved case, grid and derived scales (no solve)");
  desc->add_option("case", case_path, "case file (TOML)");
  desc->add_option("--set", sets, "override a case key (repeatable)")->take_all();
  bool template_only = false;
  desc->add_flag("--template", template_only, "print the case as a documented template (\"auto\" keys unresolved)");

  auto* bench = app.add_subcommand("bench", "time steady and transient-to-steady solves of the shipped 1D cases");
  std::string cases_dir = "cases", csv = "out/bench/bench_1d.csv";
  int repeats = 5;
  long bench_n = 400;
  bench->add_option("--cases", cases_dir, "directory of case files")->capture_default_str();
  bench->add_option("--csv", csv, "CSV output")->capture_default_str();
  bench->add_option("--repeats", repeats, "runs per case and mode (the minimum is reported)")->capture_default_str();
  bench->add_option("--n", bench_n, "cells")->capture_default_str();
  bool bench_sbsc = false;
  std::string sbsc_case = "cases/split_bottom.toml", sbsc_ref = "out/bench/sbsc_reference.json";
  bench->add_flag("--sbsc", bench_sbsc, "accuracy per cost of the steady split-bottom solve (H = 50 mm) instead");
  bench->add_option("--sbsc-case", sbsc_case, "split-bottom case for --sbsc")->capture_default_str();
  bench->add_option("--sbsc-reference", sbsc_ref, "cached reference for --sbsc")->capture_default_str();
  bool bench_wp = false, bench_smoke = false, bench_plot = true;
  ngf::WorkPrecisionOptions wp;
  bench->add_flag("--wp", bench_wp,
                  "work-precision study of every single-run case: steady grid sweep per strategy, solver controls, "
                  "transient rtol sweep (CSV, tables, PNG diagrams)");
  bench->add_option("--out", wp.out_dir, "--wp: output directory (references are cached there)")->capture_default_str();
  bench->add_option("--only", wp.only, "--wp: case names (file stems) to study")->take_all();
  bench->add_flag("--smoke", bench_smoke, "--wp: tiny grids and sweeps (a test of the benchmark, not a benchmark)");
  bench->add_flag("!--no-plot", bench_plot, "--wp: do not draw the PNG diagrams");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : ngf::exit_input_error;
  }

  std::string dir = out_dir, name;
  try {
    if (*desc) return describe(case_path, sets, template_only);
    if (*check) {
      ngf::Case c = load(case_path, sets);
      name = c.name();
      dir = !out_dir.empty() ? out_dir : "out/" + c.name() + "/check";
      const ngf::CheckReport rep = ngf::run_check_and_write(c, dir);
      std::cout << rep.text;
      std::cout << fmt::format("  report: {}/check.json, fields: {}/check_fields.h5\n", dir, dir);
      // The PNG of the report is drawn by scripts/plot_check.py with Debian's python3 (numpy,
      // matplotlib, h5py); without them the report stands, and the note says how to draw it later.
      const std::filesystem::path script = std::filesystem::path(NGF_SOURCE_DIR) / "scripts" / "plot_check.py";
      const std::string png = dir + "/check.png";
      bool drawn = false;
      if (std::filesystem::exists(script) && std::filesystem::exists("/usr/bin/python3")) {
        const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + dir + "/check_fields.h5' -o '" + png +
                                "' > /dev/null 2>&1";
        drawn = std::system(cmd.c_str()) == 0;
      }
      std::cout << (drawn ? fmt::format("  figure: {}\n", png)
                          : fmt::format("  figure: not drawn here; run scripts/plot_check.py {}/check_fields.h5\n", dir));
      return rep.passed ? 0 : ngf::exit_check_failed;
    }
    if (*bench && bench_wp) {
      wp.cases_dir = cases_dir;
      wp.smoke = bench_smoke;
      if (bench->count("--repeats") > 0) wp.repeats = repeats;
      else if (bench_smoke) wp.repeats = 1;
      const int rc = ngf::run_work_precision(wp);
      // PNG diagrams by scripts/plot_bench.py with Debian's python3 (numpy, matplotlib)
      const std::filesystem::path script = std::filesystem::path(NGF_SOURCE_DIR) / "scripts" / "plot_bench.py";
      bool drawn = false;
      if (bench_plot && std::filesystem::exists(script) && std::filesystem::exists("/usr/bin/python3")) {
        const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + wp.out_dir + "' > /dev/null 2>&1";
        drawn = std::system(cmd.c_str()) == 0;
      }
      if (bench_plot)
        std::cout << (drawn ? fmt::format("figures: {}/wp_*.png\n", wp.out_dir)
                            : fmt::format("figures: not drawn here; run scripts/plot_bench.py {}\n", wp.out_dir));
      return rc;
    }
    if (*bench && bench_sbsc)
      return ngf::run_bench_sbsc(sbsc_case, csv == "out/bench/bench_1d.csv" ? "out/bench/bench_sbsc.csv" : csv, sbsc_ref, repeats);
    if (*bench) return ngf::run_bench(cases_dir, csv, repeats, bench_n);
    ngf::Case c = load(case_path, sets);
    name = c.name();
    dir = !out_dir.empty() ? out_dir : !c.str("output.dir").empty() ? c.str("output.dir") : "out/" + c.name();
    std::error_code ec;
    std::filesystem::remove(std::filesystem::path(dir) / "error.json", ec);  // a stale failure record
    if (ngf::is_series(c)) {
      std::cout << fmt::format("ngf {}: series '{}' over {} ({} members)\n", ngf::version, c.name(), c.str("series.key"),
                               c.list("series.values").size());
      const int failed = ngf::run_series(c, dir);
      std::cout << fmt::format("  table: {}/series.csv, {}/series.json\n", dir, dir);
      if (failed > 0) {
        std::cerr << "ngf: solver error: " << failed << " member(s) of the series failed (see series.json)\n";
        return ngf::exit_solver_error;
      }
      return 0;
    }
    ngf::RunOutput r = ngf::run_and_write(c, dir);
    std::cout << ngf::summary_text(r.summary);
    std::cout << fmt::format("  {:<22} {}/{}.h5, {}/summary.json\n", "output", dir, name, dir);
    return 0;
  } catch (const ngf::InputError& e) {
    std::cerr << "ngf: input error: " << e.what() << "\n";
    ngf::record_run_failure(dir, name, "input", e.what());
    return ngf::exit_input_error;
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "ngf: input error: cannot write the output directory: " << e.what() << "\n";
    return ngf::exit_input_error;
  } catch (const ngf::SolverError& e) {
    std::cerr << "ngf: solver error: " << e.what();
    if (e.time() > 0.0) std::cerr << fmt::format(" (at t = {:.6g} s)", e.time());
    if (e.flag() != 0) std::cerr << " [SUNDIALS flag " << e.flag() << "]";
    std::cerr << "\n";
    if (!e.advice().empty()) std::cerr << "ngf: advice: " << e.advice() << "\n";
    ngf::record_run_failure(dir, name, "solver", e.what());
    return ngf::exit_solver_error;
  } catch (const std::exception& e) {
    std::cerr << "ngf: internal error: " << e.what() << "\n";
    ngf::record_run_failure(dir, name, "internal", e.what());
    return ngf::exit_internal_error;
  }
}
