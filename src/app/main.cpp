// The `ngf` command line: run a case, check it, describe it, benchmark. Exit codes: 0 ok,
// 1 a check failed, 2 bad input, 3 solver failure or a result that fails verification, 4 internal.
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <filesystem>
#include <fmt/core.h>
#include <iostream>

#include "ngf/config/config.hpp"
#include "ngf/errors.hpp"
#include "ngf/io/summary.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/sim/simulation.hpp"
#include "ngf/studies/bench.hpp"
#include "ngf/studies/check.hpp"
#include "ngf/studies/series.hpp"
#include "ngf/version.hpp"

namespace {

struct Options {
  std::string case_path, out_dir;
  std::vector<std::string> sets;
  bool template_only = false, progress = false;
  std::string cases_dir = "cases", csv = "out/bench/bench_1d.csv";
  int repeats = 5;
  long bench_n = 400;
  bool bench_wp = false, bench_smoke = false, bench_plot = true, repeats_given = false;
  ngf::WorkPrecisionOptions wp;
};

// Where the run writes and what it is called, known as soon as the case is loaded, so that a
// failure can be recorded there.
struct Target {
  std::string dir, name;
};

ngf::CaseConfig load(const Options& o) {
  return o.case_path.empty() ? ngf::builtin_case(o.sets) : ngf::load_case_file(o.case_path, o.sets);
}

// Runs a helper script with Debian's python3 when both are there; false if it could not draw.
bool draw(const std::string& script_name, const std::string& args) {
  const std::filesystem::path script = std::filesystem::path(NGF_SOURCE_DIR) / "scripts" / script_name;
  if (!std::filesystem::exists(script) || !std::filesystem::exists("/usr/bin/python3")) return false;
  const std::string cmd = "/usr/bin/python3 '" + script.string() + "' " + args + " > /dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

int cmd_describe(const Options& o) {
  const ngf::CaseConfig c = load(o);
  if (o.template_only) {
    std::cout << ngf::template_toml(c);
    return 0;
  }
  const auto scene = ngf::Scene::create(c);
  std::cout << ngf::resolved_toml(c, scene->resolved()) << "\n" << scene->describe();
  if (c.is_series()) std::cout << fmt::format("# series over {}: {} members\n", c.series.key, c.series.values.size());
  return 0;
}

int cmd_check(const Options& o, Target& t) {
  const ngf::CaseConfig c = load(o);
  t.name = c.name;
  t.dir = !o.out_dir.empty() ? o.out_dir : "out/" + c.name + "/check";
  const ngf::CheckReport rep = ngf::run_check_and_write(c, t.dir);
  std::cout << rep.text;
  std::cout << fmt::format("  report: {}/check.json, fields: {}/check_fields.h5\n", t.dir, t.dir);
  // The PNG of the report is drawn by scripts/plot_check.py with Debian's python3 (numpy,
  // matplotlib, h5py); without them the report stands, and the note says how to draw it later.
  const std::string png = t.dir + "/check.png";
  const bool drawn = draw("plot_check.py", "'" + t.dir + "/check_fields.h5' -o '" + png + "'");
  std::cout << (drawn ? fmt::format("  figure: {}\n", png)
                      : fmt::format("  figure: not drawn here; run scripts/plot_check.py {}/check_fields.h5\n", t.dir));
  return rep.passed ? 0 : ngf::exit_check_failed;
}

int cmd_bench(Options o) {
  if (!o.bench_wp) return ngf::run_bench(o.cases_dir, o.csv, o.repeats, o.bench_n);
  o.wp.cases_dir = o.cases_dir;
  o.wp.smoke = o.bench_smoke;
  if (o.repeats_given) o.wp.repeats = o.repeats;
  else if (o.bench_smoke) o.wp.repeats = 1;
  const int rc = ngf::run_work_precision(o.wp);
  // PNG diagrams by scripts/plot_bench.py with Debian's python3 (numpy, matplotlib)
  if (o.bench_plot)
    std::cout << (draw("plot_bench.py", "'" + o.wp.out_dir + "'")
                      ? fmt::format("figures: {}/wp_*.png\n", o.wp.out_dir)
                      : fmt::format("figures: not drawn here; run scripts/plot_bench.py {}\n", o.wp.out_dir));
  return rc;
}

int cmd_run(const Options& o, Target& t) {
  // Before the case is loaded its target is the file's: a case that fails its checks still
  // removes the results of an earlier run of the same case (the failure is recorded there).
  t.name = o.case_path.empty() ? "default_annular" : std::filesystem::path(o.case_path).stem().string();
  t.dir = !o.out_dir.empty() ? o.out_dir : "out/" + t.name;
  const ngf::CaseConfig c = load(o);
  t.name = c.name;
  t.dir = !o.out_dir.empty() ? o.out_dir : !c.output.dir.empty() ? c.output.dir : "out/" + c.name;
  std::error_code ec;
  std::filesystem::remove(std::filesystem::path(t.dir) / "error.json", ec);  // a stale failure record
  if (c.is_series()) {
    std::cout << fmt::format("ngf {}: series '{}' over {} ({} members)\n", ngf::version, c.name, c.series.key,
                             c.series.values.size());
    const int failed = ngf::run_series(c, t.dir);
    std::cout << fmt::format("  table: {}/series.csv, {}/series.json\n", t.dir, t.dir);
    if (failed > 0) {
      std::cerr << "ngf: solver error: " << failed << " member(s) of the series failed (see series.json)\n";
      return ngf::exit_solver_error;
    }
    return 0;
  }
  const ngf::RunResult r = ngf::run_and_write(c, t.dir, o.progress);
  std::cout << ngf::summary_text(r.summary);
  std::cout << fmt::format("  {:<22} {}/{}.h5, {}/summary.json\n", "output", t.dir, t.name, t.dir);
  return 0;
}

void add_case_options(CLI::App* cmd, Options& o) {
  cmd->add_option("case", o.case_path, "case file (TOML)");
  // one key=value per --set: a following argument is the case path, not another override
  cmd->add_option("--set", o.sets, "override a case key: --set material.mu_s=0.2 (repeatable)")->allow_extra_args(false);
}

// Reports an error of a command, records it beside the results, and returns the exit code.
int report_failure(std::exception_ptr err, const Target& t) {
  try {
    std::rethrow_exception(err);
  } catch (const ngf::InputError& e) {
    std::cerr << "ngf: input error: " << e.what() << "\n";
    ngf::record_run_failure(t.dir, t.name, "input", e.what());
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
    ngf::record_run_failure(t.dir, t.name, "solver", e.what());
    return ngf::exit_solver_error;
  } catch (const std::exception& e) {
    std::cerr << "ngf: internal error: " << e.what() << "\n";
    ngf::record_run_failure(t.dir, t.name, "internal", e.what());
    return ngf::exit_internal_error;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ngf: non-local granular fluidity simulator (dynamic Ginzburg-Landau form, IDA + KINSOL)"};
  app.set_version_flag("--version", std::string(ngf::version));
  app.require_subcommand(1);
  Options o;
  auto* run = app.add_subcommand("run", "run a case (without CASE: the built-in default case, annular Couette flow)");
  add_case_options(run, o);
  run->add_option("--out", o.out_dir, "output directory (default: output.dir or out/<case name>)");
  run->add_flag("--progress", o.progress, "print the progress of a transient to stderr");
  auto* check = app.add_subcommand("check", "steady limit (IDA) vs direct steady solve (KINSOL) vs the reduced xi(mu) form");
  add_case_options(check, o);
  check->add_option("--out", o.out_dir, "output directory (default: out/<case name>/check)");
  auto* desc = app.add_subcommand("describe", "print the resolved case, grid and derived scales (no solve)");
  add_case_options(desc, o);
  desc->add_flag("--template", o.template_only, "print the case as a documented template (\"auto\" keys unresolved)");
  auto* bench = app.add_subcommand("bench", "time steady and transient-to-steady solves of the shipped cases");
  bench->add_option("--cases", o.cases_dir, "directory of case files")->capture_default_str();
  bench->add_option("--csv", o.csv, "CSV output")->capture_default_str();
  bench->add_option("--repeats", o.repeats, "runs per case and mode (the minimum is reported)")->capture_default_str();
  bench->add_option("--n", o.bench_n, "cells of the 1D cases")->capture_default_str();
  bench->add_flag("--wp", o.bench_wp,
                  "work-precision study of every single-run case: steady grid sweep per strategy, solver controls, "
                  "transient rtol sweep (CSV, tables, PNG diagrams)");
  bench->add_option("--out", o.wp.out_dir, "--wp: output directory (references are cached there)")->capture_default_str();
  bench->add_option("--only", o.wp.only, "--wp: case names (file stems) to study")->take_all();
  bench->add_flag("--smoke", o.bench_smoke, "--wp: tiny grids and sweeps (a test of the benchmark, not a benchmark)");
  bench->add_flag("!--no-plot", o.bench_plot, "--wp: do not draw the PNG diagrams");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : ngf::exit_input_error;
  }
  o.repeats_given = bench->count("--repeats") > 0;
  Target t{o.out_dir, ""};
  try {
    if (*desc) return cmd_describe(o);
    if (*check) return cmd_check(o, t);
    if (*bench) return cmd_bench(o);
    return cmd_run(o, t);
  } catch (...) {
    return report_failure(std::current_exception(), t);
  }
}
