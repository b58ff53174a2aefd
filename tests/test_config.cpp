// Unit tests of the typed case configuration (config/config.hpp): shipped cases load, the
// resolved case loads back to the same values, overrides and enums, every validation rule names
// its key, and the "auto" keys resolve at load and again after overrides.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"
#include "ngf/errors.hpp"

using namespace ngf;
namespace fs = std::filesystem;

namespace {

std::vector<fs::path> shipped_cases() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator("cases"))
    if (e.path().extension() == ".toml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// The resolved text without the "# set" / "# default" markers (a reloaded case has every key set).
std::string without_markers(const std::string& text) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line)) {
    for (const char* m : {"  # set", "  # default"}) {
      const std::string mark(m);
      if (line.size() >= mark.size() && line.compare(line.size() - mark.size(), mark.size(), mark) == 0)
        line.resize(line.size() - mark.size());
    }
    out += line + "\n";
  }
  return out;
}

// The message of the InputError `f` throws ("" and a test failure if it throws none).
template <class F>
std::string input_error(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const double hydrogel_Pmin_factor = 0.5 * 0.64 * 2.0 * 2.4e-3;  // phi drho d / 2 of the hydrogel (P_min / G_n)

}  // namespace

TEST(Config, EveryShippedCaseLoads) {
  const auto files = shipped_cases();
  ASSERT_GE(files.size(), 10u);
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    CaseConfig c;
    ASSERT_NO_THROW(c = load_case_file(f.string()));
    EXPECT_EQ(c.name, f.stem().string());
    EXPECT_FALSE(c.initial.g.has_value()) << "initial.g = \"auto\" is left to the scene";
    EXPECT_TRUE(c.auto_keys.count("material.d"));
  }
}

TEST(Config, ResolvedCaseLoadsBackToTheSameValues) {
  std::vector<CaseConfig> cases;
  for (const auto& f : shipped_cases()) cases.push_back(load_case_file(f.string()));
  cases.push_back(builtin_case());
  cases.push_back(builtin_case({"case.scene=planar_shear", "drive.kind=stress", "drive.wall_stress=3",
                                "output.dir=\"out/with \\\"quote\\\" and \\\\ back\"", "solver.output_times=[0, 1.5, 7]"}));
  cases.push_back(builtin_case({"case.scene=chute", "case.mode=transient", "initial.g=0.5", "material.preset=glass_beads"}));
  for (const CaseConfig& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string text = resolved_toml(c, {{"initial.g", 0.125}});
    CaseConfig back;
    ASSERT_NO_THROW(back = load_case_text(text, c.name)) << text;
    EXPECT_EQ(without_markers(resolved_toml(back)), without_markers(text));
    EXPECT_EQ(back.name, c.name);
    EXPECT_EQ(back.scene, c.scene);
    EXPECT_EQ(back.material.d, c.material.d);
    EXPECT_EQ(back.pressure.P_min, c.pressure.P_min);
    EXPECT_EQ(back.solver.t_end, c.solver.t_end);
    EXPECT_EQ(back.output.dir, c.output.dir);
    EXPECT_EQ(back.initial.g.value_or(-1.0), c.initial.g.value_or(0.125));
    EXPECT_TRUE(back.auto_keys.empty()) << "every value is a number in the resolved case";
  }
  // without the scene's value, initial.g stays "auto" and still loads back
  const CaseConfig c = builtin_case();
  EXPECT_TRUE(contains(resolved_toml(c), "g = \"auto\"  # default"));
  EXPECT_FALSE(load_case_text(resolved_toml(c), "x").initial.g.has_value());
}

TEST(Config, ResolvedTextLayout) {
  const CaseConfig c = builtin_case({"grid.n=50"});
  const std::string t = resolved_toml(c);
  EXPECT_EQ(t.rfind("# Resolved case 'default_annular' (scene annular): every key the scene uses, with the value used.\n", 0), 0u)
      << t;
  EXPECT_TRUE(contains(t, "\n[grid]\n# number of cells (at least 3)\nn = 50  # set\n")) << t;
  EXPECT_TRUE(contains(t, "# particle diameter (hydrogel 2.4e-3) [m]\nd = 0.0024  # default\n")) << t;
  EXPECT_TRUE(contains(t, "inner_torque = nan  # default\n")) << t;
  EXPECT_FALSE(contains(t, "[gravity]")) << "the annular scene does not use gravity";
  EXPECT_FALSE(contains(t, "split_width"));
  const std::string tpl = template_toml(c);
  EXPECT_EQ(tpl.rfind("# Case 'default_annular' (scene annular): every key the scene uses, with its unit and default.\n", 0), 0u);
  EXPECT_TRUE(contains(tpl, "\nd = \"auto\"\n")) << tpl;
  EXPECT_TRUE(contains(tpl, "\nt_end = \"auto\"\n")) << tpl;
  EXPECT_TRUE(contains(tpl, "\nP_min = \"auto\"\n")) << tpl;
  EXPECT_TRUE(contains(tpl, "\nn = 50\n")) << tpl;
}

TEST(Config, OverridesParseAsTomlOrBareWords) {
  const CaseConfig c = builtin_case({"grid.n=50", "case.mode=transient", "case.mode = \"transient-to-steady\"",
                                     "solver.output_times=[0, 2, 3]", "solver.polish=false", "output.dir=results/x"});
  EXPECT_EQ(c.grid.n, 50);
  EXPECT_EQ(c.mode, Mode::transient_to_steady) << "the last override wins";
  EXPECT_EQ(c.solver.output_times, (std::vector<double>{0, 2, 3}));
  EXPECT_FALSE(c.solver.polish);
  EXPECT_EQ(c.output.dir, "results/x") << "a bare word is a string";
  EXPECT_TRUE(c.user_set.count("grid.n"));
  EXPECT_FALSE(c.user_set.count("grid.beta"));
  EXPECT_EQ(c.name, "default_annular");
  EXPECT_EQ(builtin_case({"case.scene=chute"}).name, "default_chute");
  EXPECT_EQ(builtin_case({"case.name=mine"}).name, "mine");
  // an integer is a number; a number is not an integer
  EXPECT_EQ(builtin_case({"pressure.P_top=7"}).pressure.P_top, 7.0);
  EXPECT_TRUE(contains(input_error([] { builtin_case({"grid.n=7.5"}); }), "grid.n"));
  EXPECT_TRUE(contains(input_error([] { builtin_case({"grid.n"}); }), "key=value"));
  EXPECT_TRUE(contains(input_error([] { builtin_case({"=3"}); }), "key=value"));
  EXPECT_TRUE(contains(input_error([] { builtin_case({"material.foo=1"}); }), "material.foo"));
  EXPECT_TRUE(contains(input_error([] { builtin_case({"grid.n=99999999999"}); }), "grid.n"));
  // with_overrides keeps the file's name and set keys
  const CaseConfig f = load_case_file("cases/annular.toml");
  const CaseConfig g = with_overrides(f, {"grid.n=60"});
  EXPECT_EQ(g.name, "annular");
  EXPECT_EQ(g.grid.n, 60);
  EXPECT_EQ(f.grid.n, 400);
  EXPECT_TRUE(contains(input_error([&] { with_overrides(f, {"geometry.L=0.1"}); }), "geometry.L"));
  // another scene through with_overrides: its defaults apply
  const CaseConfig s = with_overrides(builtin_case(), {"case.scene=split_bottom"});
  EXPECT_EQ(s.scene, SceneKind::split_bottom);
  EXPECT_EQ(s.geometry.H, 0.05);
  EXPECT_EQ(s.pressure.P_top, 0.0);
}

TEST(Config, EnumsAndTheirSpellings) {
  EXPECT_EQ(to_string(SceneKind::planar_shear), "planar_shear");
  EXPECT_EQ(to_string(SceneKind::split_bottom), "split_bottom");
  EXPECT_EQ(to_string(Mode::transient_to_steady), "transient-to-steady");
  EXPECT_EQ(to_string(Mode::steady), "steady");
  EXPECT_EQ(to_string(Form::reduced), "reduced");
  EXPECT_EQ(to_string(DriveKind::torque), "torque");
  EXPECT_TRUE(is_2d(SceneKind::split_bottom));
  for (SceneKind s : {SceneKind::planar_shear, SceneKind::annular, SceneKind::chute}) EXPECT_FALSE(is_2d(s));

  const CaseConfig a = builtin_case({"drive.kind=torque", "drive.inner_torque=1e-3", "grid.cluster=both", "grid.beta=2",
                                     "initial.kind=uniform", "solver.steady_method=ptc", "solver.reduced_start=estimate",
                                     "fluidity.bc_hi=value", "fluidity.g_hi=0.5"});
  EXPECT_EQ(a.drive.kind, DriveKind::torque);
  EXPECT_EQ(a.grid.cluster, Cluster::both);
  EXPECT_EQ(a.initial.kind, InitialKind::uniform);
  EXPECT_EQ(a.solver.steady_method, SteadyMethod::ptc);
  EXPECT_EQ(a.solver.reduced_start, ReducedStart::estimate);
  EXPECT_EQ(a.fluidity.bc_hi, FluidityBCKind::value);
  const CaseConfig d = builtin_case();
  EXPECT_EQ(d.initial.kind, InitialKind::automatic);
  EXPECT_EQ(d.solver.steady_method, SteadyMethod::automatic);
  EXPECT_EQ(builtin_case({"case.scene=chute"}).fluidity.bc_lo, FluidityBCKind::value) << "the chute's own default";
  EXPECT_EQ(builtin_case({"case.scene=split_bottom", "geometry.split_profile=smooth"}).geometry.split_profile,
            SplitProfile::smooth);
  // spelled back as in the file
  EXPECT_TRUE(contains(resolved_toml(a), "steady_method = \"ptc\"  # set"));
  EXPECT_TRUE(contains(resolved_toml(builtin_case({"case.mode=transient-to-steady"})), "mode = \"transient-to-steady\"  # set"));
}

// Each rule: overrides of the built-in case that break it, and words its message must contain.
struct Bad {
  std::vector<std::string> overrides;
  std::vector<std::string> words;
};

TEST(Config, EveryBadValueIsAnInputErrorNamingItsKey) {
  const std::string P = "case.scene=planar_shear", C = "case.scene=chute", S = "case.scene=split_bottom";
  const std::vector<Bad> table = {
      // strictness
      {{"material.mu_ss=0.2"}, {"material.mu_ss"}},
      {{P, "geometry.R_i=0.02"}, {"geometry.R_i", "planar_shear"}},
      {{"grid.nr=50"}, {"grid.nr", "annular"}},
      {{"case.mode=fast"}, {"case.mode", "steady, transient, transient-to-steady"}},
      {{"grid.cluster=interior"}, {"grid.cluster", "none, low, high, both"}},
      {{"grid.n=many"}, {"grid.n", "integer"}},
      {{"material.d=[1]"}, {"material.d", "number or \"auto\""}},
      {{"case.name=a/b"}, {"case.name", "letters"}},
      {{"case.name=.hidden"}, {"case.name", "start with '.'"}},
      {{"drive.kind=stress"}, {"drive.kind", "planar_shear"}},
      {{P, "drive.kind=torque"}, {"drive.kind", "annular"}},
      // material
      {{"material.d=-1e-3"}, {"material.d", "-0.001", "positive"}},
      {{"material.mu_s=0"}, {"material.mu_s"}},
      {{"material.b=nan"}, {"material.b", "nan"}},
      {{"material.alpha=inf"}, {"material.alpha", "inf"}},
      {{"material.rho=-1"}, {"material.rho"}},
      {{"material.t0=0"}, {"material.t0"}},
      {{"material.phi=1.2"}, {"material.phi", "1.2", "exceed 1"}},
      {{"material.A=0"}, {"material.A", "local limit"}},
      {{"material.drho=-2"}, {"material.drho", ">= 0"}},
      {{"solver.mu_eps=0.01"}, {"solver.mu_eps", "0.01"}},
      {{"solver.mu_eps=0"}, {"solver.mu_eps"}},
      // grids
      {{"grid.n=1"}, {"grid.n", "3 cells"}},
      {{"grid.n=2000000"}, {"grid.n", "2000000"}},
      {{"grid.beta=25"}, {"grid.beta", "25"}},
      {{"grid.beta=nan"}, {"grid.beta", "nan"}},
      {{"grid.n=100", "grid.cluster=both", "grid.beta=20"}, {"grid.beta", "stretching too strong"}},
      {{S, "grid.nr=2"}, {"grid.nr", "3 cells"}},
      {{S, "grid.nz=1"}, {"grid.nz", "3 cells"}},
      {{S, "grid.nr=2000", "grid.nz=1000"}, {"grid.nr x grid.nz", "2000000"}},
      {{S, "grid.r_beta=21"}, {"grid.r_beta", "21"}},
      {{S, "grid.z_beta=-1"}, {"grid.z_beta", "-1"}},
      {{S, "grid.r_wall_beta=11"}, {"grid.r_wall_beta", "11"}},
      // pressure
      {{"pressure.P_top=-1"}, {"pressure.P_top", "-1"}},
      {{"pressure.P_top=inf"}, {"pressure.P_top", "inf"}},
      {{"pressure.P_top=0"}, {"pressure.P_top", "zero everywhere"}},
      {{P, "pressure.P_top=0"}, {"pressure.P_top", "zero everywhere"}},
      {{P, "pressure.P_top=0", "pressure.gravity=true", "material.drho=0"}, {"zero everywhere"}},
      {{S, "material.drho=0"}, {"pressure.P_top", "zero everywhere"}},
      {{S, "gravity.G=0"}, {"pressure.P_top", "zero everywhere"}},
      {{"pressure.P_min=-1"}, {"pressure.P_min", "-1"}},
      // geometry
      {{P, "geometry.L=0"}, {"geometry.L"}},
      {{"geometry.R_i=-0.01"}, {"geometry.R_i"}},
      {{"geometry.R_o=0.01"}, {"geometry.R_o", "must exceed R_i"}},
      {{C, "geometry.H=nan"}, {"geometry.H", "nan"}},
      {{C, "geometry.theta_deg=90"}, {"geometry.theta_deg", "90"}},
      {{C, "geometry.theta_deg=0"}, {"geometry.theta_deg"}},
      {{C, "gravity.G=0"}, {"gravity.G", "gravity > 0"}},
      {{C, "material.drho=0"}, {"material.drho", "drho > 0"}},
      {{P, "gravity.G=-9.81"}, {"gravity.G"}},
      {{S, "geometry.R_shaft=0"}, {"geometry.R_shaft"}},
      {{S, "geometry.R_S=0.004"}, {"geometry.R_S", "R_shaft"}},
      {{S, "geometry.R_out=0.04"}, {"geometry.R_out", "R_S"}},
      {{S, "geometry.H=-0.05"}, {"geometry.H"}},
      {{S, "geometry.split_width=-0.001"}, {"geometry.split_width", "-0.001"}},
      {{S, "geometry.split_width=0.05"}, {"geometry.split_width", "nearest wall"}},
      {{S, "material.d=0.03"}, {"geometry.split_width", "auto"}},
      // drives
      {{"drive.inner_speed=0"}, {"drive.inner_speed", "non-zero"}},
      {{"drive.inner_torque=1"}, {"drive.inner_torque", "is set but drive.kind = \"speed\""}},
      {{"drive.kind=torque"}, {"drive.inner_torque", "non-zero torque"}},
      {{"drive.kind=torque", "drive.inner_torque=1", "drive.inner_speed=0.1"}, {"drive.inner_speed", "is set but"}},
      {{P, "drive.wall_speed=nan"}, {"drive.wall_speed", "non-zero"}},
      {{P, "drive.wall_stress=2"}, {"drive.wall_stress", "is set but"}},
      {{P, "drive.kind=stress"}, {"drive.wall_stress", "non-zero wall stress"}},
      {{P, "drive.kind=stress", "drive.wall_stress=2", "drive.wall_speed=1e-3"}, {"drive.wall_speed", "is set but"}},
      {{S, "drive.omega0=0"}, {"drive.omega0"}},
      // fluidity
      {{"fluidity.bc_lo=value", "fluidity.g_lo=-1"}, {"fluidity.g_lo", ">= 0"}},
      {{"fluidity.g_hi=1"}, {"fluidity.g_hi", "fluidity.bc_hi", "is set but"}},
      {{C, "fluidity.g_lo=nan"}, {"fluidity.g_lo", "nan"}},
      // initial state and solver
      {{"initial.g=0"}, {"initial.g", "positive"}},
      {{"initial.g=-inf"}, {"initial.g"}},
      {{"solver.ftol=1"}, {"solver.ftol", "(0, 1)"}},
      {{"solver.ftol=5e-324"}, {"solver.ftol", "round-off"}},
      {{"material.d=1e-300"}, {"material.d", "at least 1e-9"}},
      {{"material.A=1e-300"}, {"material.A", "at least 1e-6"}},
      {{P, "drive.wall_speed=-1e300"}, {"drive.wall_speed", "at most 1e6"}},
      {{S, "drive.omega0=1e300"}, {"drive.omega0", "at most 1e6"}},
      {{"solver.rtol=1e-16"}, {"solver.rtol", "round-off"}},
      {{"solver.max_iters=0"}, {"solver.max_iters"}},
      {{"solver.max_iters=200000"}, {"solver.max_iters", "200000"}},
      {{"solver.arrest_ratio=1"}, {"solver.arrest_ratio"}},
      {{"solver.rtol=0"}, {"solver.rtol"}},
      {{"solver.atol=-1e-8"}, {"solver.atol"}},
      {{"solver.atol=inf"}, {"solver.atol"}},
      {{"solver.t_end=0"}, {"solver.t_end"}},
      {{"solver.max_steps=0"}, {"solver.max_steps"}},
      {{"solver.n_out=1"}, {"solver.n_out"}},
      {{"solver.output_times=[0, 2, 1]"}, {"solver.output_times", "increase"}},
      {{"solver.output_times=[-1, 2]"}, {"solver.output_times"}},
      {{"solver.t_end=10", "solver.output_times=[0, 20]"}, {"solver.output_times", "20"}},
      {{"solver.ss_tol=0"}, {"solver.ss_tol"}},
      {{"case.form=reduced", "case.mode=transient"}, {"case.form", "case.mode", "transient"}},
      // outputs and checks
      {{"output.probes=[0.01]"}, {"output.probes", "0.01", "outside the domain"}},
      {{"output.probes=[0.07]"}, {"output.probes", "0.07"}},
      {{P, "output.probes=[nan]"}, {"output.probes", "nan"}},
      {{C, "output.probes=[0.05]"}, {"output.probes"}},
      {{S, "output.probes=[0.5]"}, {"output.probes", "pairs"}},
      {{S, "output.probes=[0.05, 0.5]"}, {"output.probes", "outside the cell"}},
      {{S, "output.probes=[0.5, 1.5]"}, {"output.probes", "outside the cell"}},
      {{S, "output.probes=[1.5, 0.5]"}, {"output.probes", "outside the cell"}},
      {{"check.perturbation=0"}, {"check.perturbation"}},
      {{"check.max_dw_forms=-0.1"}, {"check.max_dw_forms"}},
      {{"check.max_dg_forms=inf"}, {"check.max_dg_forms"}},
      // series
      {{"series.key=pressure.P_top"}, {"series.values", "empty"}},
      {{"series.key=material.dd", "series.values=[1]"}, {"series.key", "material.dd"}},
      {{"series.key=geometry.L", "series.values=[1]"}, {"series.key", "geometry.L", "annular"}},
      {{"series.key=series.values", "series.values=[1]"}, {"series.key", "series.*"}},
      {{"series.key=case.name", "series.values=[1]"}, {"series.key", "case.*"}},
      {{"series.key=solver.polish", "series.values=[1]"}, {"series.key", "not a number"}},
      {{"series.key=pressure.P_top", "series.values=[1, 2, 1]"}, {"series.values", "appears twice"}},
      {{"series.key=pressure.P_top", "series.values=[1, -2]"}, {"series.values", "pressure.P_top = -2"}},
      {{"series.key=grid.n", "series.values=[10, 10.5]"}, {"series.values", "grid.n"}},
      {{"series.key=pressure.P_top", "series.values=[1, inf]"}, {"series.values", "inf"}},
      // every key in every mode (steady is the default): nan is not a number, inf not finite
      {{"solver.rtol=nan"}, {"solver.rtol = nan", "must be a number"}},
      {{"solver.atol=inf"}, {"solver.atol = inf", "must be finite"}},
      {{"solver.ss_tol=-1"}, {"solver.ss_tol", "-1"}},
      {{"solver.max_steps=-5"}, {"solver.max_steps", "-5"}},
      {{"solver.t_end=inf"}, {"solver.t_end = inf", "must be finite"}},
      {{"solver.t_end=nan"}, {"solver.t_end = nan", "must be a number"}},
      {{"material.d=inf"}, {"material.d = inf", "must be finite"}},
      {{"grid.beta=inf"}, {"grid.beta = inf", "must be finite"}},
      {{"check.perturbation=-inf"}, {"check.perturbation = -inf", "must be finite"}},
      {{"solver.output_times=[0, inf]"}, {"solver.output_times[1] = inf", "finite"}},
      {{"case.mode=transient", "solver.t_end=1e-300"}, {"solver.t_end", "1e-300", "1e-12 material.t0"}},
      {{"material.t0=1e-70"}, {"solver.t_end", "auto: 1e4 material.t0", "1e-60"}},
      // names, lengths and sizes that would only fail after the solve, or overflow
      {{"case.name=" + std::string(240, 'a')}, {"case.name", "240 characters", "at most 200"}},
      {{"output.dir=\"a\\u0001b\""}, {"output.dir", "control character"}},
      {{"material.d=1"}, {"material.d = 1", "not smaller than the domain", "geometry.R_o - geometry.R_i"}},
      {{S, "material.d=1"}, {"material.d = 1", "not smaller than the domain"}},
      {{P, "geometry.L=0.001"}, {"material.d", "preset hydrogel", "geometry.L = 0.001"}},
      {{P, "geometry.L=1e308"}, {"geometry.L", "1e+308", "at most"}},
      {{"geometry.R_o=1e308"}, {"geometry.R_o", "at most"}},
      {{C, "geometry.H=1e300"}, {"geometry.H", "at most"}},
      {{S, "geometry.R_out=1e300"}, {"geometry.R_out", "at most"}},
      {{S, "grid.nr=4294967300", "grid.nz=4611686014132420612"}, {"grid.nr = 4294967300", "out of range", "2147483647"}},
      {{S, "grid.nr=100000", "grid.nz=100000"}, {"grid.nr x grid.nz", "10000000000", "limits.max_cells = 1000000"}},
      {{"grid.n=2000000"}, {"grid.n", "limits.max_cells"}},
      {{"limits.max_cells=2", "grid.n=3"}, {"limits.max_cells", "[3, 100000000]"}},
      {{"limits.max_cells=1000000000"}, {"limits.max_cells", "32 bits"}},
      {{"limits.max_outputs=1"}, {"limits.max_outputs"}},
      {{"limits.max_output_mb=0"}, {"limits.max_output_mb"}},
      {{"limits.max_output_mb=inf"}, {"limits.max_output_mb", "must be finite"}},
      {{"limits.max_series=0"}, {"limits.max_series"}},
      {{"solver.n_out=1000000000"}, {"solver.n_out", "limits.max_outputs = 10000"}},
      {{"limits.max_outputs=3", "solver.n_out=2", "solver.output_times=[0, 1, 2, 3]"},
       {"solver.output_times", "4 times", "limits.max_outputs"}},
      {{"case.mode=transient", "limits.max_outputs=100000000", "solver.n_out=10000000", "grid.n=8"},
       {"solver.n_out = 10000000", "8 cells", "limits.max_output_mb = 500", "output.snapshots = false"}},
      {{"case.mode=transient", "solver.n_out=10000", "grid.n=10000"}, {"solver.n_out", "1601 MB", "limits.max_output_mb"}},
      {{"series.key=pressure.P_top", "limits.max_series=2", "series.values=[1, 2, 3]"},
       {"series.values", "3 members", "limits.max_series = 2"}},
      {{"series.key=limits.max_cells", "series.values=[100]"}, {"series.key", "limits.*"}},
      {{"series.key=pressure.P_top", "series.values=[1, 2]", "case.name=" + std::string(195, 'a')},
       {"series.values", "the member pressure.P_top = 1", "case.name", "at most 200"}},
      // overrides: one line each, bounded nesting
      {{"grid.n=50\nsolver.rtol=nan"}, {"--set grid.n", "line break"}},
      {{"output.probes=" + std::string(100000, '[')}, {"--set output.probes", "nested more than 64 levels"}},
  };
  for (const Bad& b : table) {
    std::string label;
    for (const auto& o : b.overrides) label += o + " ";
    SCOPED_TRACE(label);
    const std::string msg = input_error([&] { builtin_case(b.overrides); });
    for (const auto& w : b.words) EXPECT_TRUE(contains(msg, w)) << "message: " << msg << "\nexpected: " << w;
  }
}

TEST(Config, FileLevelErrors) {
  EXPECT_TRUE(contains(input_error([] { load_case_text("[case\nscene = 'annular'\n", "broken"); }), "malformed TOML at line"));
  EXPECT_TRUE(contains(input_error([] { load_case_text("[case]\nmode = \"steady\"\n", "x"); }), "scene is required"));
  EXPECT_TRUE(contains(input_error([] { load_case_text("[case]\nscene = \"annular\"\n[mesh]\nn = 3\n", "x"); }), "[mesh]"));
  EXPECT_TRUE(contains(input_error([] { load_case_text("scene = \"annular\"\n", "x"); }), "'scene' is not a section"));
  EXPECT_TRUE(contains(input_error([] { load_case_text("[case]\nscene = \"annular\"\n[material]\nmu_ss = 0.2\n", "x"); }),
                       "material.mu_ss"));
  EXPECT_TRUE(contains(input_error([] { load_case_file("cases/no_such_case.toml"); }), "no_such_case.toml"));
  EXPECT_TRUE(contains(input_error([] { load_case_text("[case]\nscene = \"planar_shear\"\n[geometry]\nR_i = 0.02\n", "x"); }),
                       "geometry.R_i"));
}

// A case text whose output.probes nest `n` arrays; a dotted name of `n` parts.
std::string nested_arrays(int n) {
  return "[case]\nscene = \"annular\"\n[output]\nprobes = " + std::string(n, '[') + std::string(n, ']') + "\n";
}
std::string dotted(int n) {
  std::string k = "a";
  for (int i = 1; i < n; ++i) k += ".a";
  return k;
}

TEST(Config, PathologicalTextIsRefusedBeforeParsing) {
  // the parser would recurse once per level or part (and overflow its stack at 100 000)
  EXPECT_TRUE(contains(input_error([] { load_case_text(nested_arrays(100000), "deep"); }),
                       "case file deep: line 4: arrays or inline tables nested more than 64 levels deep"));
  std::string inline_tables = "x = ";
  for (int i = 0; i < 100000; ++i) inline_tables += "{a = ";
  EXPECT_TRUE(contains(input_error([&] { load_case_text(inline_tables, "deep"); }), "nested more than 64"));
  EXPECT_TRUE(contains(input_error([] { load_case_text("[case]\nscene = 'annular'\n[" + dotted(31000) + "]\n", "hdr"); }),
                       "case file hdr: line 3: a key or table header of more than 64 dotted parts"));
  EXPECT_TRUE(contains(input_error([] { load_case_text("[case]\n" + dotted(31000) + " = 1\n", "key"); }), "dotted parts"));
  EXPECT_TRUE(contains(input_error([] { load_case_text("x = {" + dotted(31000) + " = 1}\n", "inl"); }), "dotted parts"));
  EXPECT_TRUE(contains(input_error([] { load_case_text(std::string(2 << 20, '#'), "big"); }), "too large"));
  // 64 levels reach the parser (and fail as a case, not as a shape)
  const std::string at_limit = input_error([] { load_case_text(nested_arrays(64), "ok"); });
  EXPECT_TRUE(contains(at_limit, "output.probes")) << at_limit;
  // brackets, dots and quotes inside strings and comments are not structure
  const std::string quoted = "[case]\nscene = \"annular\" # [[[[ " + dotted(100) + "\n[output]\ndir = \"" +
                             std::string(100, '[') + dotted(100) + "\\\"{{\"\n[grid] # " + std::string(100, '{') +
                             "\nn = 50\n[\"series\"]\n\"key\" = '''\nx.y.z\n[[['''\n";
  const std::string msg = input_error([&] { load_case_text(quoted, "q"); });
  EXPECT_TRUE(contains(msg, "series.key")) << "the scan passes it; the case then fails on the key's value: " << msg;
  std::string many = "[case]\nscene = \"annular\"\n[series]\nkey = \"pressure.P_top\"\nvalues = [";
  for (int i = 1; i <= 900; ++i) many += fmt::format("{}, ", i + 0.5);
  many += "1000.5]\n";
  EXPECT_EQ(load_case_text(many, "many").series.values.size(), 901u) << "the dots of numbers are not key parts";
}

TEST(Config, CaseFilesThatAreNotRegularFilesAreRefused) {
  EXPECT_TRUE(contains(input_error([] { load_case_file("cases"); }), "case file 'cases' is not a regular file (a directory)"));
  EXPECT_TRUE(contains(input_error([] { load_case_file("/dev/null"); }), "(a character device)"));
  EXPECT_TRUE(contains(input_error([] { load_case_file("/proc/self/mem"); }), "cannot read case file '/proc/self/mem': "));
  EXPECT_TRUE(contains(input_error([] { load_case_file("cases/no_such_case.toml"); }), "No such file or directory"));
  const fs::path empty = fs::temp_directory_path() / ("ngf_test_config_empty_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(empty) << "\n  \n";
  EXPECT_TRUE(contains(input_error([&] { load_case_file(empty.string()); }), "is empty"));
  fs::remove(empty);
}

TEST(Config, SeriesMembersCostLinearTime) {
  // 20 000 values: each member is the base without the value list (copies of it took 3.3 GB)
  std::string values = "series.values=[";
  for (int i = 1; i <= 20000; ++i) values += std::to_string(i) + (i < 20000 ? ", " : "]");
  EXPECT_TRUE(contains(input_error([&] { builtin_case({"series.key=pressure.P_top", values}); }), "limits.max_series = 1000"));
  const CaseConfig c = builtin_case({"series.key=pressure.P_top", values, "limits.max_series=20000", "grid.n=10"});
  const std::vector<CaseConfig> m = series_members(c);
  ASSERT_EQ(m.size(), 20000u);
  EXPECT_EQ(m.back().pressure.P_top, 20000.0);
  EXPECT_EQ(m.back().name, "default_annular_P_top20000");
  EXPECT_FALSE(m.back().is_series());
  EXPECT_TRUE(m.back().series.values.empty()) << "a member holds no value list";
  EXPECT_EQ(series_members(builtin_case({"series.key=material.d", "series.values=[1e-05, 2e-3]"}))[0].name,
            "default_annular_d1em05");
}

TEST(Config, LimitsRaisedOnPurpose) {
  EXPECT_NO_THROW(builtin_case({"grid.n=1000000"}));
  EXPECT_NO_THROW(builtin_case({"grid.n=2000000", "limits.max_cells=2000000"}));
  EXPECT_NO_THROW(builtin_case({"case.scene=split_bottom", "grid.nr=2000", "grid.nz=1000", "limits.max_cells=2000000"}));
  EXPECT_NO_THROW(builtin_case({"case.mode=transient", "solver.n_out=10000", "grid.n=10000", "output.snapshots=false"}));
  EXPECT_NO_THROW(builtin_case({"case.mode=transient", "solver.n_out=10000", "grid.n=10000", "limits.max_output_mb=2000"}));
  EXPECT_NO_THROW(builtin_case({"solver.n_out=10000", "grid.n=10000"})) << "a steady run keeps no time series";
  EXPECT_NO_THROW(builtin_case({"solver.n_out=20000", "limits.max_outputs=20000"}));
  EXPECT_NO_THROW(builtin_case({"case.name=" + std::string(200, 'a')}));
  const std::string t = resolved_toml(builtin_case());
  EXPECT_TRUE(contains(t, "\n[limits]\n")) << t;
  EXPECT_TRUE(contains(t, "max_cells = 1000000  # default\n")) << t;
}

TEST(Config, GoodEdgeValuesLoad) {
  EXPECT_NO_THROW(builtin_case({"grid.n=3"}));
  EXPECT_NO_THROW(builtin_case({"material.phi=1"}));
  EXPECT_NO_THROW(builtin_case({"drive.kind=torque", "drive.inner_torque=-1e-3"}));
  EXPECT_NO_THROW(builtin_case({"drive.kind=torque", "drive.inner_torque=1e-3", "drive.inner_speed=nan"}));
  EXPECT_NO_THROW(builtin_case({"case.scene=planar_shear", "pressure.P_top=0", "pressure.gravity=true"}));
  EXPECT_NO_THROW(builtin_case({"case.scene=split_bottom", "geometry.split_width=0", "output.probes=[0.2, 0, 1.4, 1]"}));
  EXPECT_NO_THROW(builtin_case({"output.probes=[0.02, 0.06]", "solver.output_times=[0, 10000]"}));
  EXPECT_NO_THROW(builtin_case({"fluidity.bc_lo=value", "fluidity.g_lo=0.5"}));
  EXPECT_NO_THROW(builtin_case({"series.key=material.d", "series.values=[0.001, 0.002]"}));
}

TEST(Config, AutoKeysResolveAtLoad) {
  const double G = 9.81;
  EXPECT_EQ(builtin_case().pressure.P_min, 0.0) << "annular: no gravity";
  EXPECT_EQ(builtin_case({"case.scene=planar_shear"}).pressure.P_min, 0.0);
  EXPECT_DOUBLE_EQ(builtin_case({"case.scene=planar_shear", "pressure.gravity=true"}).pressure.P_min, hydrogel_Pmin_factor * G);
  EXPECT_DOUBLE_EQ(builtin_case({"case.scene=chute"}).pressure.P_min,
                   hydrogel_Pmin_factor * G * std::cos(11.0 * std::numbers::pi / 180.0));
  EXPECT_DOUBLE_EQ(builtin_case({"case.scene=split_bottom"}).pressure.P_min, hydrogel_Pmin_factor * G);
  EXPECT_DOUBLE_EQ(builtin_case({"case.scene=split_bottom", "gravity.G=2", "pressure.P_top=1"}).pressure.P_min,
                   hydrogel_Pmin_factor * 2.0);
  EXPECT_EQ(builtin_case({"pressure.P_min=3"}).pressure.P_min, 3.0);

  EXPECT_EQ(builtin_case().solver.t_end, 1e4);
  EXPECT_EQ(builtin_case({"material.t0=0.5"}).solver.t_end, 5e3);
  EXPECT_EQ(builtin_case({"solver.t_end=7"}).solver.t_end, 7.0);

  const CaseConfig s = builtin_case({"case.scene=split_bottom"});
  EXPECT_EQ(s.geometry.split_width, 2.4e-3);
  EXPECT_EQ(builtin_case({"case.scene=split_bottom", "material.d=1e-3"}).geometry.split_width, 1e-3);

  const CaseConfig g = builtin_case({"material.preset=glass_beads", "material.mu_s=0.3"});
  EXPECT_EQ(g.material.mu_s, 0.3) << "a given key beats the preset";
  EXPECT_EQ(g.material.d, 1e-3);
  EXPECT_EQ(g.material.rho, 2450.0);
  EXPECT_TRUE(g.auto_keys.count("material.d"));
  EXPECT_FALSE(g.auto_keys.count("material.mu_s"));
  EXPECT_TRUE(contains(template_toml(g), "\nd = \"auto\"\n"));
  EXPECT_TRUE(contains(resolved_toml(g), "\nd = 0.001  # default\n"));

  // initial.g: left to the scene, printed from its value
  const CaseConfig a = builtin_case();
  EXPECT_FALSE(a.initial.g.has_value());
  EXPECT_TRUE(a.auto_keys.count("initial.g"));
  EXPECT_TRUE(contains(resolved_toml(a, {{"initial.g", 2.5e-4}}), "\ng = 0.00025  # default\n"));
  EXPECT_EQ(builtin_case({"initial.g=0.5"}).initial.g.value_or(0.0), 0.5);
}

TEST(Config, WithOverridesResolvesAutoKeysAgain) {
  const CaseConfig s = load_case_file("cases/split_bottom.toml");
  ASSERT_EQ(s.geometry.split_width, 2.4e-3);
  const CaseConfig s2 = with_overrides(s, {"material.d=1e-3"});
  EXPECT_EQ(s2.geometry.split_width, 1e-3) << "split_width was auto: it follows d";
  EXPECT_DOUBLE_EQ(s2.pressure.P_min, 0.5 * 0.64 * 2.0 * 9.81 * 1e-3);
  EXPECT_EQ(s2.material.d, 1e-3);
  EXPECT_FALSE(s2.auto_keys.count("material.d"));
  EXPECT_TRUE(s2.auto_keys.count("geometry.split_width"));
  const CaseConfig s3 = with_overrides(with_overrides(s, {"geometry.split_width=0.002"}), {"material.d=1e-3"});
  EXPECT_EQ(s3.geometry.split_width, 0.002) << "a given split_width stays";
  const CaseConfig s4 = with_overrides(s3, {"geometry.split_width=auto"});
  EXPECT_EQ(s4.geometry.split_width, 1e-3) << "back to auto";

  const CaseConfig a = builtin_case({"case.mode=transient"});
  EXPECT_EQ(with_overrides(a, {"material.t0=2"}).solver.t_end, 2e4);
  const CaseConfig p = builtin_case({"case.scene=planar_shear", "pressure.gravity=true"});
  EXPECT_DOUBLE_EQ(with_overrides(p, {"material.drho=4"}).pressure.P_min, 0.5 * 0.64 * 4.0 * 9.81 * 2.4e-3);
  EXPECT_EQ(with_overrides(p, {"pressure.gravity=false"}).pressure.P_min, 0.0);
  const CaseConfig gb = with_overrides(builtin_case(), {"material.preset=glass_beads"});
  EXPECT_EQ(gb.material.mu_s, 0.3819);
  // a member of a series: the base with the swept key set and no series
  const CaseConfig series = load_case_file("cases/sbsc_unconfined.toml");
  ASSERT_TRUE(series.is_series());
  const CaseConfig m = with_overrides(series, {"geometry.H=0.02", "case.name=\"m1\"", "series.key=\"\""});
  EXPECT_FALSE(m.is_series());
  EXPECT_EQ(m.geometry.H, 0.02);
  EXPECT_EQ(m.name, "m1");
  // and every bad value is caught again
  EXPECT_TRUE(contains(input_error([&] { with_overrides(s, {"material.d=-1"}); }), "material.d"));
}

TEST(Config, SchemaDocumentsEveryKey) {
  const auto& keys = case_keys();
  ASSERT_EQ(keys.size(), 88u);  // the keys of the case files (output.fields is reserved)
  std::set<std::string> names;
  for (const KeyDoc& k : keys) {
    names.insert(k.key);
    EXPECT_FALSE(k.doc.empty()) << k.key;
    EXPECT_FALSE(k.type.empty()) << k.key;
  }
  EXPECT_EQ(names.size(), keys.size()) << "keys are unique";
  EXPECT_FALSE(names.count("output.fields")) << "reserved, not exposed";
  for (const auto& k : keys)
    if (k.key == "geometry.H") {
      EXPECT_EQ(k.default_text, "0.048; split_bottom: 0.05");
      EXPECT_EQ(k.scenes, (std::vector<std::string>{"chute", "split_bottom"}));
    }
}

// Every probe is a summary entry: their number is bounded (a fuzzed case with 50 000 probe pairs
// made ngf check run for minutes).
TEST(Config, ProbeCountIsBounded) {
  std::string list = "output.probes=[";
  for (int k = 0; k < 1001; ++k) list += std::string(k ? ", " : "") + "0.5, 0.5";
  list += "]";
  try {
    (void)load_case_file("cases/split_bottom.toml", {list});
    ADD_FAILURE() << "1001 probes accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("output.probes: 1001 points; at most 1000"), std::string::npos) << e.what();
  }
  std::string ok = "output.probes=[";
  for (int k = 0; k < 1000; ++k) ok += std::string(k ? ", " : "") + "0.5, 0.5";
  EXPECT_NO_THROW((void)load_case_file("cases/split_bottom.toml", {ok + "]"}));
}
