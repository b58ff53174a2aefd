// End-to-end tests of the `ngf` command line (the built executable NGF_EXE, run through the shell).
//
// Checks, for each case: the exit code (0 ok, 2 input error, 3 solver error), the message on
// stderr (it must name the offending key or say what is wrong), and the files left in the output
// directory (DIR/<name>.h5, DIR/summary.json, DIR/<name>.resolved.toml on success; no .h5 and no
// summary.json after a failure, plus DIR/error.json recording it).
//   - input errors: malformed TOML, unknown key, key not used by the scene, wrong type, negative
//     diameter, mu_s <= 0, fewer than 3 cells, bad --set (unknown key, missing '='), missing file;
//   - solver errors: transient-to-steady that cannot reach steady state by a tiny t_end, a
//     transient capped at solver.max_steps = 3; a failing re-run removes earlier results;
//     input and solver errors have distinct exit codes;
//   - success: `ngf run` of small annular / planar_shear / chute cases (summary text, the three
//     files, summary.json contents) and the round trip of the resolved case; the built-in default
//     case; `ngf describe` (prints, writes nothing); `ngf --help`;
//   - every shipped case file NGF_SOURCE_DIR/cases/*.toml runs on a shrunk grid (1D: grid.n = 60;
//     split-bottom: 32 x 16); a series case writes its table and one result per member.
// Each test works in its own directory under the system temp directory; the directory is kept
// when the test fails, so that the captured stdout/stderr and outputs can be inspected.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#ifndef NGF_EXE
#error "NGF_EXE (path of the ngf executable) must be defined"
#endif
#ifndef NGF_SOURCE_DIR
#error "NGF_SOURCE_DIR (the source tree) must be defined"
#endif

namespace fs = std::filesystem;

namespace {

struct Result {
  int code = -1;  // exit status, or -1 if the process did not exit normally
  std::string out, err;
  std::string cmd;
};

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The files in a directory, for failure messages.
std::string listing(const fs::path& dir) {
  if (!fs::exists(dir)) return "(" + dir.string() + " does not exist)";
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  std::string s = dir.string() + ": [";
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s + "]";
}

// Everything about a run, for failure messages.
std::string context(const Result& r) {
  return "\n  command: " + r.cmd + "\n  exit code: " + std::to_string(r.code) + "\n  --- stderr ---\n" + r.err +
         "  --- stdout ---\n" + r.out + "  --------------";
}

bool contains(const std::string& hay, const std::string& needle) { return hay.find(needle) != std::string::npos; }

class Cli : public ::testing::Test {
 protected:
  fs::path root;  // unique per test
  fs::path work;  // working directory of the program
  int runs = 0;

  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root = fs::temp_directory_path() /
           ("ngf_test_cli." + std::to_string(::getpid()) + "." + info->test_suite_name() + "." + info->name());
    fs::remove_all(root);
    fs::create_directories(root / "io");
    fs::create_directories(root / "cases");
    work = root / "work";
    fs::create_directories(work);
  }
  void TearDown() override {
    if (!HasFailure()) {
      std::error_code ec;
      fs::remove_all(root, ec);
    } else {
      std::cerr << "[ kept ] test files in " << root << "\n";
    }
  }

  fs::path write_case(const std::string& name, const std::string& text) {
    const fs::path p = root / "cases" / (name + ".toml");
    std::ofstream(p) << text;
    return p;
  }

  // Runs ngf with the given arguments in the directory `work`, capturing stdout and stderr.
  Result ngf(const std::vector<std::string>& args) {
    const int k = runs++;
    const fs::path out = root / "io" / ("stdout." + std::to_string(k)), err = root / "io" / ("stderr." + std::to_string(k));
    std::string cmd = shell_quote(NGF_EXE);
    for (const auto& a : args) cmd += " " + shell_quote(a);
    Result r;
    r.cmd = cmd;
    const std::string full = "cd " + shell_quote(work.string()) + " && " + cmd + " >" + shell_quote(out.string()) +
                             " 2>" + shell_quote(err.string()) + " </dev/null";
    const int status = std::system(full.c_str());
    r.code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
    r.out = read_text(out);
    r.err = read_text(err);
    return r;
  }

  // An input error (exit 2) whose message contains every one of `needles`, leaving no results.
  void expect_input_error(const Result& r, const std::vector<std::string>& needles, const fs::path& out_dir) {
    EXPECT_EQ(r.code, 2) << "expected exit 2 (input error)" << context(r);
    EXPECT_TRUE(contains(r.err, "input error")) << context(r);
    for (const auto& n : needles) EXPECT_TRUE(contains(r.err, n)) << "stderr should mention '" << n << "'" << context(r);
    if (!out_dir.empty()) expect_no_results(out_dir, r);
  }

  void expect_no_results(const fs::path& out_dir, const Result& r) {
    if (!fs::exists(out_dir)) return;
    for (const auto& e : fs::directory_iterator(out_dir)) {
      const std::string f = e.path().filename().string();
      EXPECT_FALSE(e.path().extension() == ".h5") << "result file " << f << " left after a failure; " << listing(out_dir)
                                                   << context(r);
      EXPECT_NE(f, "summary.json") << "summary.json left after a failure; " << listing(out_dir) << context(r);
    }
  }

  // Writes case `name` with `text` and runs it with --out root/out_<name> and `extra` arguments.
  Result run_case_text(const std::string& name, const std::string& text, const std::vector<std::string>& extra = {}) {
    const fs::path c = write_case(name, text);
    std::vector<std::string> args{"run", c.string(), "--out", (root / ("out_" + name)).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return ngf(args);
  }

  // Runs a case that must succeed and checks its outputs; then runs its resolved case again
  // (round trip) and compares the wall stress ratio.
  void check_success(const std::string& name, const std::string& scene, const std::string& text) {
    const fs::path out = root / ("out_" + name);
    const Result r = run_case_text(name, text);
    ASSERT_EQ(r.code, 0) << "a small " << scene << " case should run" << context(r);
    EXPECT_TRUE(contains(r.out, "wall time")) << "the summary should report the wall time" << context(r);
    const fs::path h5 = out / (name + ".h5"), js = out / "summary.json", res = out / (name + ".resolved.toml");
    for (const auto& p : {h5, js, res})
      EXPECT_TRUE(fs::is_regular_file(p) && fs::file_size(p) > 0) << p << " missing or empty; " << listing(out) << context(r);
    EXPECT_FALSE(fs::exists(out / "error.json")) << listing(out);
    ASSERT_TRUE(fs::is_regular_file(js)) << listing(out);

    nlohmann::json s;
    try {
      s = nlohmann::json::parse(read_text(js));
    } catch (const std::exception& e) {
      FAIL() << "summary.json does not parse: " << e.what() << "\n" << read_text(js);
    }
    std::vector<std::string> keys{"scene", "form", "mode", "state", "converged", "residual_max_norm", "wall_stress_ratio",
                                  "flow_rate_m2_per_s", "probes", "solve_wall_time_s"};
    if (scene == "annular") keys.push_back("torque_per_height_N");
    for (const auto& k : keys) EXPECT_TRUE(s.contains(k)) << "summary.json lacks '" << k << "':\n" << s.dump(2);
    if (::testing::Test::HasFailure()) return;
    EXPECT_EQ(s["scene"], scene);
    EXPECT_EQ(s["form"], "dynamic");
    EXPECT_EQ(s["mode"], "steady");
    EXPECT_EQ(s["state"], "steady");
    EXPECT_EQ(s["converged"], true);
    ASSERT_TRUE(s["residual_max_norm"].is_number()) << s.dump(2);
    EXPECT_LE(s["residual_max_norm"].get<double>(), 1e-10);
    for (const auto& k : std::vector<std::string>{"wall_stress_ratio", "flow_rate_m2_per_s", "solve_wall_time_s"}) {
      ASSERT_TRUE(s[k].is_number()) << k << ":\n" << s.dump(2);
      EXPECT_TRUE(std::isfinite(s[k].get<double>())) << k;
    }
    EXPECT_GT(s["wall_stress_ratio"].get<double>(), 0.0);
    EXPECT_GE(s["solve_wall_time_s"].get<double>(), 0.0);
    if (scene == "annular") {
      ASSERT_TRUE(s["torque_per_height_N"].is_number());
      EXPECT_TRUE(std::isfinite(s["torque_per_height_N"].get<double>()));
    }
    ASSERT_TRUE(s["probes"].is_array());
    EXPECT_EQ(s["probes"].size(), 3u) << "three probes (quarter points) by default:\n" << s["probes"].dump(2);

    // Round trip: the resolved case is itself a valid case that gives the same answer.
    const fs::path out2 = root / ("out_" + name + "_roundtrip");
    const Result r2 = ngf({"run", res.string(), "--out", out2.string()});
    ASSERT_EQ(r2.code, 0) << "the resolved case " << res << " should load and run again:\n"
                          << read_text(res) << context(r2);
    const nlohmann::json s2 = nlohmann::json::parse(read_text(out2 / "summary.json"));
    const double a = s["wall_stress_ratio"].get<double>(), b = s2["wall_stress_ratio"].get<double>();
    EXPECT_LE(std::abs(a - b), 1e-12 * std::abs(a)) << "wall_stress_ratio " << a << " vs round trip " << b;
    EXPECT_EQ(s2["case"], s["case"]);
  }
};

const std::string annular_small = "[case]\nscene = \"annular\"\n[grid]\nn = 50\n";
const std::string planar_small = "[case]\nscene = \"planar_shear\"\n[grid]\nn = 50\n";

// ---------------------------------------------------------------- input errors

TEST_F(Cli, MalformedTomlIsAnInputErrorWithLineNumber) {
  const Result r = run_case_text("broken", "[case\nscene = 'annular'\n");
  expect_input_error(r, {"malformed TOML"}, root / "out_broken");
  EXPECT_TRUE(std::regex_search(r.err, std::regex("line [0-9]+"))) << "the message should give a line number" << context(r);
}

TEST_F(Cli, UnknownKeyIsNamed) {
  const Result r = run_case_text("unknown", "[case]\nscene = \"annular\"\n[material]\nmu_ss = 0.2\n");
  expect_input_error(r, {"material.mu_ss"}, root / "out_unknown");
}

TEST_F(Cli, KeyNotUsedBySceneIsNamed) {
  const Result r = run_case_text("notused", "[case]\nscene = \"planar_shear\"\n[geometry]\nR_i = 0.02\n");
  expect_input_error(r, {"geometry.R_i", "planar_shear"}, root / "out_notused");
  // the same through --set
  const Result r2 = ngf({"run", "--set", "case.scene=planar_shear", "--set", "geometry.R_o=0.1", "--out",
                         (root / "out_notused2").string()});
  expect_input_error(r2, {"geometry.R_o"}, root / "out_notused2");
}

TEST_F(Cli, WrongTypeIsNamed) {
  const Result r = run_case_text("wrongtype", "[case]\nscene = \"annular\"\n[grid]\nn = 'many'\n");
  expect_input_error(r, {"grid.n", "integer"}, root / "out_wrongtype");
  const Result r2 = ngf({"run", "--set", "grid.n=many", "--out", (root / "out_wrongtype2").string()});
  expect_input_error(r2, {"grid.n"}, root / "out_wrongtype2");
}

TEST_F(Cli, NegativeDiameterIsNamed) {
  const Result r = run_case_text("negd", "[case]\nscene = \"annular\"\n[material]\nd = -1e-3\n");
  expect_input_error(r, {"material.d"}, root / "out_negd");
}

TEST_F(Cli, NonPositiveMuSIsNamed) {
  for (const std::string v : {"0", "-0.1", "0.0"}) {
    SCOPED_TRACE("mu_s = " + v);
    const Result r = run_case_text("mus", "[case]\nscene = \"annular\"\n[grid]\nn = 50\n[material]\nmu_s = " + v + "\n");
    expect_input_error(r, {"material.mu_s"}, root / "out_mus");
  }
}

TEST_F(Cli, FewerThanThreeCellsIsAnInputError) {
  for (const std::string v : {"2", "1", "0"}) {
    SCOPED_TRACE("grid.n = " + v);
    const Result r = run_case_text("fewcells", "[case]\nscene = \"annular\"\n[grid]\nn = " + v + "\n");
    expect_input_error(r, {"grid.n", "3 cells"}, root / "out_fewcells");
  }
}

TEST_F(Cli, BadSetIsAnInputError) {
  const fs::path out = root / "out_set";
  {
    const Result r = ngf({"run", "--set", "material.foo=1", "--out", out.string()});
    expect_input_error(r, {"material.foo"}, out);
  }
  {
    const Result r = ngf({"run", "--set", "grid.n", "--out", out.string()});
    expect_input_error(r, {"key=value"}, out);
  }
  {
    const Result r = ngf({"run", "--set", "=3", "--out", out.string()});
    expect_input_error(r, {"key=value"}, out);
  }
  {  // also for describe
    const Result r = ngf({"describe", "--set", "material.mu_s"});
    EXPECT_EQ(r.code, 2) << context(r);
  }
}

TEST_F(Cli, MissingCaseFileAndBadCommandLineAreInputErrors) {
  const Result r = ngf({"run", (root / "cases" / "no_such_case.toml").string(), "--out", (root / "o").string()});
  expect_input_error(r, {"no_such_case.toml"}, root / "o");
  const Result r2 = ngf({});
  EXPECT_EQ(r2.code, 2) << "no subcommand" << context(r2);
  const Result r3 = ngf({"run", "--no-such-option"});
  EXPECT_EQ(r3.code, 2) << context(r3);
  EXPECT_TRUE(fs::is_empty(work)) << listing(work);
}

// What is not a regular file is refused by kind before it is opened (a FIFO would block, a
// device never end); a file that cannot be read says why; a huge file is refused by its size.
TEST_F(Cli, CaseFilesOfEveryKindAreCheckedBeforeReading) {
  const fs::path fifo = root / "cases" / "fifo.toml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const fs::path big = root / "cases" / "big.toml";
  std::ofstream(big) << "[case]\nscene = \"annular\"\n" << std::string(2 << 20, '#') << "\n";
  const std::vector<std::pair<std::string, std::vector<std::string>>> table = {
      {(root / "cases").string(), {"is not a regular file (a directory)"}},
      {fifo.string(), {"is not a regular file (a FIFO)"}},
      {"/dev/null", {"case file '/dev/null' is not a regular file (a character device)"}},
      {"/proc/self/mem", {"cannot read case file '/proc/self/mem': Input/output error"}},
      {big.string(), {"big.toml' is too large", "at most 1048576"}},
  };
  for (const auto& [path, words] : table) {
    SCOPED_TRACE(path);
    for (const std::string cmd : {"run", "describe", "check"}) {
      const Result r = ngf({cmd, path, "--out", (root / "o").string()});
      if (cmd == "describe") {  // describe takes no --out
        EXPECT_EQ(r.code, 2) << context(r);
        continue;
      }
      expect_input_error(r, words, root / "o");
      EXPECT_FALSE(contains(r.err, "scene is required")) << context(r);
    }
  }
}

// 100 000 levels of arrays, a header and a dotted key of 31 000 parts: refused before the TOML
// parser, whose recursion would overflow the stack (SIGSEGV).
TEST_F(Cli, PathologicalNestingIsAnInputError) {
  std::string parts = "a";
  for (int i = 1; i < 31000; ++i) parts += ".a";
  const std::vector<std::pair<std::string, std::string>> table = {
      {"[case]\nscene = \"annular\"\n[output]\nprobes = " + std::string(100000, '[') + std::string(100000, ']') + "\n",
       "nested more than 64 levels deep"},
      {"[case]\nscene = \"annular\"\n[" + parts + "]\n", "more than 64 dotted parts"},
      {"[case]\nscene = \"annular\"\n" + parts + " = 1\n", "more than 64 dotted parts"},
  };
  for (const auto& [text, words] : table) {
    const fs::path c = write_case("deep", text);
    for (const std::string cmd : {"run", "describe"}) {
      const Result r = ngf({cmd, c.string()});
      EXPECT_EQ(r.code, 2) << context(r);
      EXPECT_TRUE(contains(r.err, "input error: case file deep: line ")) << context(r);
      EXPECT_TRUE(contains(r.err, words)) << context(r);
    }
  }
  const Result r = ngf({"describe", "--set", "output.probes=" + std::string(100000, '[')});
  EXPECT_EQ(r.code, 2) << context(r);
  EXPECT_TRUE(contains(r.err, "--set output.probes: line 1: arrays or inline tables nested more than 64")) << context(r);
}

// --set takes one key=value: the case path after it is the case, --set repeats, and a value
// with a line break (whose second line would be parsed as another key, and ignored) is refused.
TEST_F(Cli, SetBeforeTheCasePathAndOnOneLine) {
  const fs::path c = write_case("order", annular_small);
  const fs::path out = root / "out_order";
  const Result r = ngf({"run", "--set", "grid.n=20", "--set", "material.mu_s=0.2", c.string(), "--out", out.string()});
  ASSERT_EQ(r.code, 0) << context(r);
  const std::string resolved = read_text(out / "order.resolved.toml");
  EXPECT_TRUE(contains(resolved, "\nn = 20  # set\n")) << resolved;
  EXPECT_TRUE(contains(resolved, "\nmu_s = 0.2  # set\n")) << resolved;
  const Result d = ngf({"describe", "--set", "grid.n=30", c.string()});
  EXPECT_EQ(d.code, 0) << context(d);
  EXPECT_TRUE(contains(d.out, "# grid: 30 cells")) << context(d);
  const Result nl = ngf({"run", c.string(), "--set", "grid.n=20\nsolver.rtol=nan", "--out", (root / "out_nl").string()});
  expect_input_error(nl, {"--set grid.n", "line break"}, root / "out_nl");
}

// Sizes a case may ask for are bounded at load, naming the key and the limit that raises them.
TEST_F(Cli, OversizedRequestsAreInputErrors) {
  const std::vector<std::pair<std::vector<std::string>, std::vector<std::string>>> table = {
      {{"case.scene=split_bottom", "grid.nr=4294967300", "grid.nz=4611686014132420612"}, {"grid.nr = 4294967300", "out of range"}},
      {{"case.scene=split_bottom", "grid.nr=2000000", "grid.nz=2000000"}, {"grid.nr x grid.nz", "limits.max_cells"}},
      {{"case.mode=transient", "solver.n_out=10000000", "grid.n=8"}, {"solver.n_out", "limits.max_outputs"}},
      {{"case.mode=transient", "solver.n_out=100000", "limits.max_outputs=100000"}, {"solver.n_out", "MB", "limits.max_output_mb"}},
      {{"case.name=" + std::string(240, 'n')}, {"case.name", "240 characters"}},
      {{"solver.t_end=inf"}, {"solver.t_end = inf", "must be finite"}},
      {{"solver.atol=inf"}, {"solver.atol = inf", "must be finite"}},
      {{"case.mode=transient", "solver.t_end=1e-300"}, {"solver.t_end", "1e-12 material.t0"}},
  };
  for (const auto& [sets, words] : table) {
    std::vector<std::string> args{"run", "--out", (root / "out_big").string()};
    for (const auto& s : sets) args.insert(args.end(), {"--set", s});
    SCOPED_TRACE(sets.front());
    const Result r = ngf(args);
    expect_input_error(r, words, root / "out_big");
    EXPECT_FALSE(contains(r.err, "output_times")) << context(r);
    EXPECT_FALSE(contains(r.err, "SUNDIALS")) << context(r);
  }
}

// A series of 10 000 values is refused by default and, with the limit raised, costs O(N): the
// members no longer copy the value list (which took 7.7 s and 881 MB).
TEST_F(Cli, LargeSeriesIsBoundedAndLinear) {
  std::string values;
  for (int i = 1; i <= 10000; ++i) values += std::to_string(i) + (i < 10000 ? ", " : "");
  const fs::path c = write_case("many", "[case]\nscene = \"annular\"\n[series]\nkey = \"pressure.P_top\"\nvalues = [" + values + "]\n");
  const Result r = ngf({"describe", c.string()});
  EXPECT_EQ(r.code, 2) << context(r);
  EXPECT_TRUE(contains(r.err, "series.values: 10000 members; at most limits.max_series = 1000")) << context(r);
  const Result ok = ngf({"describe", c.string(), "--set", "limits.max_series=10000", "--set", "grid.n=10"});
  EXPECT_EQ(ok.code, 0) << context(ok);
  EXPECT_TRUE(contains(ok.out, "# series over pressure.P_top: 10000 members")) << context(ok);
}

// A member with an input error is an input error of the series: exit 2 and a top-level error.json.
TEST_F(Cli, SeriesMemberInputErrorIsASeriesInputError) {
  const fs::path out = root / "out_members";
  const Result r = run_case_text("members", annular_small + "[series]\nkey = \"pressure.P_top\"\nvalues = [1, -2]\n");
  expect_input_error(r, {"series.values: the member pressure.P_top = -2"}, out);
  ASSERT_TRUE(fs::is_regular_file(out / "error.json")) << listing(out) << context(r);
  const nlohmann::json e = nlohmann::json::parse(read_text(out / "error.json"));
  EXPECT_EQ(e.value("error", ""), "input") << e.dump(2);
  EXPECT_FALSE(fs::exists(out / "members_P_top1")) << "no member ran; " << listing(out);
}

// describe stays cheap on the largest 1D grid allowed (it solves nothing): it returns.
TEST_F(Cli, DescribeOnTheLargestGridReturns) {
  for (const std::string scene : {"annular", "planar_shear"}) {
    const Result r = ngf({"describe", "--set", "case.scene=" + scene, "--set", "grid.n=1000000"});
    EXPECT_EQ(r.code, 0) << context(r);
    EXPECT_TRUE(contains(r.out, "# grid: 1000000 cells")) << context(r);
  }
}

// ---------------------------------------------------------------- solver errors

// No steady state can be reached by t_end = 1e-3 s (t0 = 1 s): an honest, quick failure.
TEST_F(Cli, TransientToSteadyWithTinyTEndIsASolverError) {
  const fs::path out = root / "out_nosteady";
  fs::create_directories(out);  // an existing (empty) output directory
  const Result r = run_case_text("nosteady", annular_small,
                                 {"--set", "case.mode=\"transient-to-steady\"", "--set", "solver.t_end=1e-3"});
  EXPECT_EQ(r.code, 3) << "expected exit 3 (solver error)" << context(r);
  EXPECT_TRUE(contains(r.err, "solver error")) << context(r);
  EXPECT_TRUE(contains(r.err, "steady")) << context(r);
  expect_no_results(out, r);
  ASSERT_TRUE(fs::is_regular_file(out / "error.json")) << "error.json should record the failure; " << listing(out) << context(r);
  const nlohmann::json e = nlohmann::json::parse(read_text(out / "error.json"));
  EXPECT_EQ(e.value("error", ""), "solver") << e.dump(2);
  EXPECT_EQ(e.value("case", ""), "nosteady") << e.dump(2);
  EXPECT_TRUE(contains(r.err, e.value("message", "<none>"))) << e.dump(2) << context(r);
}

TEST_F(Cli, TransientCappedAtThreeStepsIsASolverError) {
  const fs::path out = root / "out_maxsteps";
  fs::create_directories(out);
  const Result r = run_case_text("maxsteps", annular_small, {"--set", "case.mode=\"transient\"", "--set", "solver.max_steps=3"});
  EXPECT_EQ(r.code, 3) << "expected exit 3 (solver error)" << context(r);
  EXPECT_TRUE(contains(r.err, "solver error")) << context(r);
  EXPECT_TRUE(contains(r.err, "max_steps")) << context(r);
  expect_no_results(out, r);
  EXPECT_TRUE(fs::is_regular_file(out / "error.json")) << listing(out) << context(r);
}

// The failure must also be recorded when the output directory did not exist before the run.
TEST_F(Cli, SolverErrorIntoNewOutDirRecordsErrorJson) {
  const fs::path out = root / "out_fresh";
  ASSERT_FALSE(fs::exists(out));
  const Result r = run_case_text("fresh", annular_small,
                                 {"--set", "case.mode=\"transient-to-steady\"", "--set", "solver.t_end=1e-3"});
  EXPECT_EQ(r.code, 3) << context(r);
  expect_no_results(out, r);
  EXPECT_TRUE(fs::is_regular_file(out / "error.json"))
      << "a solver failure into a new output directory leaves no error.json; " << listing(out) << context(r);
}

// A failing re-run into the directory of an earlier successful run removes the earlier results.
TEST_F(Cli, FailingRerunRemovesEarlierResults) {
  const fs::path c = write_case("rerun", planar_small);
  const fs::path out = root / "out_rerun";
  const Result ok = ngf({"run", c.string(), "--out", out.string()});
  ASSERT_EQ(ok.code, 0) << "the first (successful) run failed" << context(ok);
  ASSERT_TRUE(fs::exists(out / "rerun.h5") && fs::exists(out / "summary.json")) << listing(out);
  const Result bad = ngf({"run", c.string(), "--out", out.string(), "--set", "case.mode=\"transient-to-steady\"", "--set",
                          "solver.t_end=1e-3"});
  EXPECT_EQ(bad.code, 3) << context(bad);
  EXPECT_TRUE(contains(bad.err, "solver error")) << context(bad);
  EXPECT_FALSE(fs::exists(out / "rerun.h5")) << "stale result left behind; " << listing(out);
  EXPECT_FALSE(fs::exists(out / "summary.json")) << "stale summary left behind; " << listing(out);
  EXPECT_TRUE(fs::is_regular_file(out / "error.json")) << listing(out);

  // An input error found while building the scene (after the case loaded) also removes them.
  const Result ok2 = ngf({"run", c.string(), "--out", out.string()});
  ASSERT_EQ(ok2.code, 0) << context(ok2);
  const Result bad2 = ngf({"run", c.string(), "--out", out.string(), "--set", "material.d=-1e-3"});
  EXPECT_EQ(bad2.code, 2) << context(bad2);
  EXPECT_FALSE(fs::exists(out / "rerun.h5")) << listing(out);
  EXPECT_FALSE(fs::exists(out / "summary.json")) << listing(out);
}

TEST_F(Cli, InputAndSolverErrorsHaveDistinctExitCodes) {
  const Result in = run_case_text("codes", annular_small, {"--set", "material.mu_s=0"});
  const Result so = run_case_text("codes", annular_small, {"--set", "case.mode=\"transient\"", "--set", "solver.max_steps=3"});
  EXPECT_EQ(in.code, 2) << context(in);
  EXPECT_EQ(so.code, 3) << context(so);
  EXPECT_NE(in.code, so.code);
  EXPECT_TRUE(contains(in.err, "input error")) << context(in);
  EXPECT_TRUE(contains(so.err, "solver error")) << context(so);
  EXPECT_FALSE(contains(in.err, "solver error")) << context(in);
  EXPECT_FALSE(contains(so.err, "input error")) << context(so);
}

// ---------------------------------------------------------------- success

TEST_F(Cli, SuccessPathAnnular) { check_success("ann", "annular", annular_small); }

TEST_F(Cli, SuccessPathPlanarShear) { check_success("pla", "planar_shear", planar_small); }

TEST_F(Cli, SuccessPathChute) { check_success("chu", "chute", "[case]\nscene = \"chute\"\n[grid]\nn = 50\n"); }

TEST_F(Cli, RunWithoutCaseRunsTheBuiltinDefault) {
  const fs::path out = root / "out_default";
  const Result r = ngf({"run", "--out", out.string(), "--set", "grid.n=40"});
  ASSERT_EQ(r.code, 0) << "the built-in default case (grid.n = 40) should run" << context(r);
  EXPECT_TRUE(contains(r.out, "wall time")) << context(r);
  EXPECT_TRUE(fs::is_regular_file(out / "default_annular.h5")) << listing(out);
  EXPECT_TRUE(fs::is_regular_file(out / "summary.json")) << listing(out);
  EXPECT_TRUE(fs::is_regular_file(out / "default_annular.resolved.toml")) << listing(out);
  EXPECT_TRUE(fs::is_empty(work)) << "--out given, yet files appeared in the working directory; " << listing(work);
}

TEST_F(Cli, DescribePrintsResolvedCaseAndWritesNothing) {
  const fs::path c = write_case("desc", annular_small + "[material]\nmu_s = 0.2\n");
  const Result r = ngf({"describe", c.string()});
  ASSERT_EQ(r.code, 0) << context(r);
  for (const std::string s : {"[case]", "scene = \"annular\"", "[material]", "mu_s = 0.2", "[grid]", "n = 50", "[solver]",
                              "R_i = ", "# grid: 50 cells"})
    EXPECT_TRUE(contains(r.out, s)) << "describe should print '" << s << "'" << context(r);
  EXPECT_TRUE(fs::is_empty(work)) << "describe wrote files; " << listing(work);
  std::vector<std::string> case_files;
  for (const auto& e : fs::directory_iterator(root / "cases")) case_files.push_back(e.path().filename().string());
  EXPECT_EQ(case_files, std::vector<std::string>{"desc.toml"}) << listing(root / "cases");

  // the built-in default, with an override
  const Result r2 = ngf({"describe", "--set", "grid.n=40"});
  ASSERT_EQ(r2.code, 0) << context(r2);
  EXPECT_TRUE(contains(r2.out, "# grid: 40 cells")) << context(r2);
  EXPECT_TRUE(fs::is_empty(work)) << listing(work);
}

TEST_F(Cli, HelpListsTheCommands) {
  const Result r = ngf({"--help"});
  ASSERT_EQ(r.code, 0) << context(r);
  EXPECT_TRUE(std::regex_search(r.out, std::regex("\\brun\\b"))) << context(r);
  EXPECT_TRUE(contains(r.out, "describe")) << context(r);
  const Result r2 = ngf({"run", "--help"});
  EXPECT_EQ(r2.code, 0) << context(r2);
  EXPECT_TRUE(contains(r2.out, "--set") && contains(r2.out, "--out")) << context(r2);
}

TEST_F(Cli, ShippedCasesRun) {
  const fs::path dir = fs::path(NGF_SOURCE_DIR) / "cases";
  std::vector<fs::path> cases;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && e.path().extension() == ".toml") cases.push_back(e.path());
  std::sort(cases.begin(), cases.end());
  if (cases.empty()) GTEST_SKIP() << "no case files in " << dir;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.string());
    const fs::path out = root / ("shipped_" + c.stem().string());
    const std::string text = read_text(c);
    const bool two_d = contains(text, "scene = \"split_bottom\"");
    const bool series = contains(text, "[series]") && !contains(text, "key = \"\"");
    std::vector<std::string> args{"run", c.string(), "--out", out.string()};
    for (const char* s : two_d ? std::vector<const char*>{"grid.nr=32", "grid.nz=16"} : std::vector<const char*>{"grid.n=60"}) {
      args.push_back("--set");
      args.push_back(s);
    }
    const Result r = ngf(args);
    EXPECT_EQ(r.code, 0) << "shipped case " << c.filename() << " failed" << context(r);
    if (r.code == 0) {
      EXPECT_TRUE(fs::is_regular_file(out / (series ? "series.csv" : "summary.json"))) << listing(out);
      EXPECT_FALSE(fs::exists(out / "error.json")) << listing(out);
      if (two_d && !series) {
        EXPECT_TRUE(fs::is_regular_file(out / (c.stem().string() + ".xdmf"))) << listing(out);
      }
    }
  }
  EXPECT_TRUE(fs::is_empty(work)) << listing(work);
}

}  // namespace

// ---------------------------------------------------------------- no-flow states (g -> 0)

// A chute thinner than H_stop (4 mm < 4.9 mm for the default material and 11 degrees) has no
// flowing steady state: g = 0 is the only one. A steady solve must say so (solver error, no
// result), not report a flow.
TEST_F(Cli, SteadySolveBelowOnsetSaysNoFlow) {
  const fs::path out = root / "out_thin";
  const Result r = run_case_text("thin", "[case]\nscene = \"chute\"\n[geometry]\nH = 0.004\n[grid]\nn = 100\n");
  EXPECT_EQ(r.code, 3) << context(r);
  EXPECT_TRUE(contains(r.err, "no flowing steady state")) << context(r);
  EXPECT_TRUE(contains(r.err, "g = 0")) << context(r);
  expect_no_results(out, r);
}

// The same chute in time: the run ends as `arrested`, flowing = false, and is not called steady.
TEST_F(Cli, TransientBelowOnsetReportsArrest) {
  const fs::path out = root / "out_thin_t";
  const Result r = run_case_text("thin_t", "[case]\nscene = \"chute\"\nmode = \"transient-to-steady\"\n"
                                           "[geometry]\nH = 0.004\n[grid]\nn = 100\n");
  ASSERT_EQ(r.code, 0) << context(r);
  const nlohmann::json s = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_EQ(s["state"], "arrested") << s.dump(2);
  EXPECT_EQ(s["flowing"], false) << s.dump(2);
  EXPECT_EQ(s["converged"], false) << s.dump(2);
  EXPECT_TRUE(contains(r.out, "no flow")) << context(r);
  // and just above onset (5.2 mm) the steady solve finds the weak flow
  const Result r2 = run_case_text("thick", "[case]\nscene = \"chute\"\n[geometry]\nH = 0.0052\n[grid]\nn = 100\n");
  ASSERT_EQ(r2.code, 0) << context(r2);
  const nlohmann::json s2 = nlohmann::json::parse(read_text(root / "out_thick" / "summary.json"));
  EXPECT_EQ(s2["state"], "steady");
  EXPECT_GT(s2["max_g_per_s"].get<double>(), 1e-6);
}

// `ngf describe` works for every shipped case (1D, 2D, series) and writes nothing.
TEST_F(Cli, DescribeEveryShippedCase) {
  const fs::path dir = fs::path(NGF_SOURCE_DIR) / "cases";
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".toml") continue;
    ++n;
    const Result r = ngf({"describe", e.path().string()});
    EXPECT_EQ(r.code, 0) << e.path() << context(r);
    EXPECT_TRUE(contains(r.out, "# grid:")) << e.path() << context(r);
  }
  EXPECT_GT(n, 0);
  EXPECT_TRUE(fs::is_empty(work)) << listing(work);
}

// `ngf check`: exit 0 when the report passes, 1 when a threshold of the case is not met, and
// the report files (and, with Debian's python3, the figure) are written.
TEST_F(Cli, CheckExitCodesAndReport) {
  const fs::path c = write_case("chk", "[case]\nscene = \"annular\"\n[grid]\nn = 60\n[check]\nstability = false\n");
  const Result ok = ngf({"check", c.string(), "--out", (root / "chk_ok").string()});
  EXPECT_EQ(ok.code, 0) << context(ok);
  EXPECT_TRUE(fs::is_regular_file(root / "chk_ok" / "check.json")) << listing(root / "chk_ok");
  EXPECT_TRUE(fs::is_regular_file(root / "chk_ok" / "check_fields.h5")) << listing(root / "chk_ok");
  EXPECT_TRUE(contains(ok.out, "PASS")) << context(ok);
  // the annulus differs between the forms by ~1 % in w: a threshold of 1e-4 fails the check
  const Result bad = ngf({"check", c.string(), "--set", "check.max_dw_forms=1e-4", "--out", (root / "chk_bad").string()});
  EXPECT_EQ(bad.code, 1) << context(bad);
  EXPECT_TRUE(contains(bad.out, "FAIL")) << context(bad);
  const Result input = ngf({"check", c.string(), "--set", "material.d=-1"});
  EXPECT_EQ(input.code, 2) << context(input);
}

// `ngf onset`: exit 0 with the report and the mode file where the case fixes the stress ratio;
// exit 2 with the reason where it does not (a wall driven at a speed, the 2D cell), and no report.
TEST_F(Cli, OnsetExitCodesAndReport) {
  const fs::path c = write_case("ons", "[case]\nscene = \"chute\"\n[grid]\nn = 100\n");
  const Result ok = ngf({"onset", c.string(), "--out", (root / "ons_ok").string()});
  EXPECT_EQ(ok.code, 0) << context(ok);
  EXPECT_TRUE(fs::is_regular_file(root / "ons_ok" / "onset.json")) << listing(root / "ons_ok");
  EXPECT_TRUE(fs::is_regular_file(root / "ons_ok" / "onset.h5")) << listing(root / "ons_ok");
  EXPECT_TRUE(contains(ok.out, "onset on this grid")) << context(ok);
  EXPECT_TRUE(contains(ok.out, "closed form")) << context(ok);
  const nlohmann::json j = nlohmann::json::parse(read_text(root / "ons_ok" / "onset.json"));
  EXPECT_EQ(j["parameter"], "geometry.H");
  EXPECT_GT(j["critical"]["value"].get<double>(), 0.0);
  const fs::path speed = write_case("ons_speed", "[case]\nscene = \"annular\"\n[grid]\nn = 50\n");
  const Result no = ngf({"onset", speed.string(), "--out", (root / "ons_no").string()});
  EXPECT_EQ(no.code, 2) << context(no);
  EXPECT_TRUE(contains(no.err, "prescribed speed")) << context(no);
  EXPECT_FALSE(fs::exists(root / "ons_no" / "onset.json")) << listing(root / "ons_no");
  const Result sb = ngf({"onset", (fs::path(NGF_SOURCE_DIR) / "cases" / "split_bottom.toml").string(), "--out",
                         (root / "ons_sb").string()});
  EXPECT_EQ(sb.code, 2) << context(sb);
  EXPECT_TRUE(contains(sb.err, "split_bottom")) << context(sb);
}
