// The `ngf` command line: run a case, check it, find its onset of flow, describe it, benchmark. Exit codes: 0 ok,
// 1 a check failed, 2 bad input, 3 solver failure or a result that fails verification, 4 internal.
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <filesystem>
#include <fmt/core.h>
#include <iostream>
#include <memory>

#include "ngf/config/config.hpp"
#include "ngf/errors.hpp"
#include "ngf/io/result_dir.hpp"
#include "ngf/io/summary.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/sim/simulation.hpp"
#include "ngf/studies/bench.hpp"
#include "ngf/studies/check.hpp"
#include "ngf/studies/onset.hpp"
#include "ngf/studies/series.hpp"
#include "ngf/version.hpp"

namespace {

struct Options {
  std::string case_path, out_dir;
  std::vector<std::string> sets;
  bool template_only = false, progress = false, quiet = false;
  std::string cases_dir = "cases", csv = "out/bench/bench_1d.csv";
  int repeats = 5;
  long bench_n = 400;
  bool bench_wp = false, bench_smoke = false, bench_plot = true, repeats_given = false;
  ngf::WorkPrecisionOptions wp;
};

// Where the run writes and what it is called, known from the case file's name before the case
// loads and from the case afterwards, so that a failure can be recorded there; `out` is the
// staged output once its lock is held.
struct Target {
  std::string dir, name;
  std::unique_ptr<ngf::ResultDirectory> out;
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
  t.out = std::make_unique<ngf::ResultDirectory>(t.dir, t.name);
  const std::string stage = t.out->staging();
  const ngf::CheckReport rep = ngf::run_check_and_write(c, stage);
  // The PNG of the report is drawn (into the staged report, before it is committed) by
  // scripts/plot_check.py with Debian's python3 (numpy, matplotlib, h5py); without them the
  // report stands, and the note says how to draw it later.
  const bool drawn = draw("plot_check.py", "'" + stage + "/check_fields.h5' -o '" + stage + "/check.png'");
  t.out->commit();
  std::cout << rep.text;
  std::cout << fmt::format("  report: {}/check.json, fields: {}/check_fields.h5\n", t.dir, t.dir);
  std::cout << (drawn ? fmt::format("  figure: {}/check.png\n", t.dir)
                      : fmt::format("  figure: not drawn here; run scripts/plot_check.py {}/check_fields.h5\n", t.dir));
  return rep.passed ? 0 : ngf::exit_check_failed;
}

int cmd_onset(const Options& o, Target& t) {
  const ngf::CaseConfig c = load(o);
  t.name = c.name;
  t.dir = !o.out_dir.empty() ? o.out_dir : "out/" + c.name + "/onset";
  t.out = std::make_unique<ngf::ResultDirectory>(t.dir, t.name);
  const std::string stage = t.out->staging();
  const ngf::OnsetReport rep = ngf::run_onset_and_write(c, stage);
  // the mode and stress ratio, drawn by scripts/plot_onset.py with Debian's python3 when present
  const bool drawn = draw("plot_onset.py", "'" + stage + "/onset.h5' -o '" + stage + "/onset.png'");
  t.out->commit();
  std::cout << rep.text;
  std::cout << fmt::format("  report: {}/onset.json, mode: {}/onset.h5\n", t.dir, t.dir);
  std::cout << (drawn ? fmt::format("  figure: {}/onset.png\n", t.dir)
                      : fmt::format("  figure: not drawn here; run scripts/plot_onset.py {}/onset.h5\n", t.dir));
  return 0;
}

int cmd_bench(Options o) {
  // where the benchmark writes, checked before it runs (path and reason on failure)
  if (!o.bench_wp) {
    ngf::check_writable_directory(std::filesystem::path(o.csv).parent_path().string(), "--csv " + o.csv);
    return ngf::run_bench(o.cases_dir, o.csv, o.repeats, o.bench_n);
  }
  ngf::check_writable_directory(o.wp.out_dir, "--out of bench --wp");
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
  // Before the case is loaded its target is the file's: a case that fails its checks replaces
  // the results of an earlier run of the same case by the failure record.
  t.name = o.case_path.empty() ? "default_annular" : std::filesystem::path(o.case_path).stem().string();
  t.dir = !o.out_dir.empty() ? o.out_dir : "out/" + t.name;
  const ngf::CaseConfig c = load(o);
  t.name = c.name;
  t.dir = !o.out_dir.empty() ? o.out_dir : !c.output.dir.empty() ? c.output.dir : "out/" + c.name;
  // The output is staged and replaces the target in one step when complete; the lock, the
  // writability of the directory and the file names are checked here, before the solve.
  t.out = std::make_unique<ngf::ResultDirectory>(t.dir, t.name);
  if (c.is_series()) {
    std::cout << fmt::format("ngf {}: series '{}' over {} ({} members)\n", ngf::version, c.name, c.series.key,
                             c.series.values.size());
    const int failed = ngf::run_series(c, t.out->staging(), 0, !o.quiet);
    t.out->commit();
    std::cout << fmt::format("  table: {}/series.csv, {}/series.json\n", t.dir, t.dir);
    if (failed > 0) {
      std::cerr << "ngf: solver error: " << failed << " member(s) of the series failed (see series.json)\n";
      return ngf::exit_solver_error;
    }
    return 0;
  }
  t.out->check_names(ngf::result_file_names(c.name), "case.name");
  // a checkpoint lives beside the output directory: the directory itself is replaced only at the end
  std::string target = t.dir;
  while (target.size() > 1 && target.back() == '/') target.pop_back();
  const ngf::RunResult r = ngf::run_and_write(c, t.out->staging(), !o.quiet, t.out->run_id(), target + ".checkpoint.h5");
  t.out->commit();
  std::cout << ngf::summary_text(r.summary);
  std::cout << fmt::format("  {:<22} {}/{}.h5, {}/summary.json\n", "output", t.dir, t.name, t.dir);
  return 0;
}

void add_case_options(CLI::App* cmd, Options& o) {
  cmd->add_option("case", o.case_path, "case file (TOML)");
  // one key=value per --set: a following argument is the case path, not another override
  cmd->add_option("--set", o.sets, "override a case key: --set material.mu_s=0.2 (repeatable)")->allow_extra_args(false);
}

// A file-system error as "<operation>: <cause>: 'path' ['path2']" (libstdc++'s what() is
// "filesystem error: <operation>: <cause> [path] [path2]").
std::string fs_error_text(const std::filesystem::filesystem_error& e) {
  std::string op = e.what();
  const std::string prefix = "filesystem error: ", cause = e.code().message();
  if (op.rfind(prefix, 0) == 0) op = op.substr(prefix.size());
  op = op.substr(0, op.find(": " + cause));
  std::string text = fmt::format("{}: {}", op, cause);
  if (!e.path1().empty()) text += fmt::format(": '{}'", e.path1().string());
  if (!e.path2().empty()) text += fmt::format(" and '{}'", e.path2().string());
  return text;
}

// Replaces the target's result by the record of the failure (nothing when the command has no
// target or its result is committed already, or when the output directory itself is what failed).
void record_failure(Target& t, const std::string& kind, const std::string& message) {
  if (t.dir.empty() || (t.out && t.out->committed())) return;
  try {
    if (!t.out) t.out = std::make_unique<ngf::ResultDirectory>(t.dir, t.name);
    std::cerr << "ngf: error record: " << ngf::record_run_failure(*t.out, t.name, kind, message) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "ngf: no error record written: " << e.what() << "\n";
  }
}

// Reports an error of a command, records it in place of the results, and returns the exit code.
int report_failure(std::exception_ptr err, Target& t) {
  try {
    std::rethrow_exception(err);
  } catch (const ngf::OutputDirectoryError& e) {  // the output directory cannot take a record either
    std::cerr << "ngf: input error: " << e.what() << "\n";
    return ngf::exit_input_error;
  } catch (const ngf::InputError& e) {
    std::cerr << "ngf: input error: " << e.what() << "\n";
    record_failure(t, "input", e.what());
    return ngf::exit_input_error;
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "ngf: input error: " << fs_error_text(e) << "\n";
    record_failure(t, "input", fs_error_text(e));
    return ngf::exit_input_error;
  } catch (const ngf::SolverError& e) {
    std::cerr << "ngf: solver error: " << e.what();
    if (e.time() > 0.0) std::cerr << fmt::format(" (at t = {:.6g} s)", e.time());
    if (e.flag() != 0) std::cerr << " [SUNDIALS flag " << e.flag() << "]";
    std::cerr << "\n";
    if (!e.advice().empty()) std::cerr << "ngf: advice: " << e.advice() << "\n";
    record_failure(t, "solver", e.what());
    return ngf::exit_solver_error;
  } catch (const std::exception& e) {
    std::cerr << "ngf: internal error: " << e.what() << "\n";
    record_failure(t, "internal", e.what());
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
  run->add_flag("--progress", o.progress, "(the default) print progress to stderr once a run takes more than a second");
  run->add_flag("--quiet", o.quiet, "no progress output");
  auto* check = app.add_subcommand("check", "steady limit (IDA) vs direct steady solve (KINSOL) vs the reduced xi(mu) form");
  add_case_options(check, o);
  check->add_option("--out", o.out_dir, "output directory (default: out/<case name>/check)");
  auto* onset = app.add_subcommand("onset", "onset of flow: leading growth rate of g = 0 and its mode, and the critical "
                                             "value of the scene's load (or onset.parameter) by root finding");
  add_case_options(onset, o);
  onset->add_option("--out", o.out_dir, "output directory (default: out/<case name>/onset)");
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
  Target t{o.out_dir, "", nullptr};
  try {
    if (*desc) return cmd_describe(o);
    if (*check) return cmd_check(o, t);
    if (*onset) return cmd_onset(o, t);
    if (*bench) return cmd_bench(o);
    return cmd_run(o, t);
  } catch (...) {
    return report_failure(std::current_exception(), t);
  }
}
