// Strict case files (see include/ngf/config/case.hpp). The schema below is the single list of keys:
// their types, units, defaults and the scenes that use them; `ngf describe` and the resolved
// case are generated from it.
#include "ngf/config/case.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <fmt/format.h>
#include <fstream>
#include <sstream>

#include "ngf/errors.hpp"

namespace ngf {

namespace {

const double nan_ = std::numeric_limits<double>::quiet_NaN();
using V = std::vector<std::string>;

std::vector<KeyInfo> make_schema() {
  const V planar{"planar_shear"}, annular{"annular"}, chute{"chute"}, sbsc{"split_bottom"};
  const V one_d{"planar_shear", "annular", "chute"};
  std::vector<KeyInfo> s = {
      {"case.name", KeyType::string, std::string(""), "", "name of the case; default: the file name without .toml", {}, {}, {}},
      {"case.scene", KeyType::string, std::string(""), "", "scene to simulate (required)", {}, scene_names(), {}},
      {"case.mode", KeyType::string, std::string("steady"), "",
       "steady: direct KINSOL solve; transient: IDA to solver.t_end; transient-to-steady: IDA until the "
       "steady-state detector fires, then a KINSOL polish", {}, {"steady", "transient", "transient-to-steady"}, {}},
      {"case.form", KeyType::string, std::string("dynamic"), "",
       "dynamic: dg/dt = 0 of the Ginzburg-Landau equation; reduced: the linearised xi(mu) form (steady only)",
       {}, {"dynamic", "reduced"}, {}},

      {"material.preset", KeyType::string, std::string("hydrogel"), "",
       "parameter set filling the material keys not given: hydrogel (the paper's suspension) or glass_beads",
       {}, {"hydrogel", "glass_beads"}, {}},
      {"material.mu_s", KeyType::number_or_auto, std::string("auto"), "", "static yield stress ratio (preset: hydrogel 0.1)", {}, {}, {}},
      {"material.A", KeyType::number_or_auto, std::string("auto"), "", "non-local amplitude (hydrogel 0.4)", {}, {}, {}},
      {"material.b", KeyType::number_or_auto, std::string("auto"), "", "local rheology coefficient in mu = mu_s + b I^alpha (hydrogel 0.52)", {}, {}, {}},
      {"material.alpha", KeyType::number_or_auto, std::string("auto"), "", "local rheology exponent (hydrogel 0.37)", {}, {}, {}},
      {"material.d", KeyType::number_or_auto, std::string("auto"), "m", "particle diameter (hydrogel 2.4e-3)", {}, {}, {}},
      {"material.rho", KeyType::number_or_auto, std::string("auto"), "kg/m^3", "particle material density, enters I (hydrogel 999)", {}, {}, {}},
      {"material.drho", KeyType::number_or_auto, std::string("auto"), "kg/m^3", "particle minus fluid density, enters the weight (hydrogel 2)", {}, {}, {}},
      {"material.phi", KeyType::number_or_auto, std::string("auto"), "", "solid fraction (hydrogel 0.64)", {}, {}, {}},
      {"material.t0", KeyType::number, 1.0, "s", "fluidity time scale; sets transient times only", {}, {}, {}},

      {"gravity.G", KeyType::number, 9.81, "m/s^2", "gravitational acceleration", {"planar_shear", "chute", "split_bottom"}, {}, {}},

      {"geometry.L", KeyType::number, 0.048, "m", "gap between the fixed wall (y = 0) and the driving wall (y = L)", planar, {}, {}},
      {"geometry.R_i", KeyType::number, 0.02, "m", "inner (driving) cylinder radius", annular, {}, {}},
      {"geometry.R_o", KeyType::number, 0.06, "m", "outer (fixed) cylinder radius", annular, {}, {}},
      {"geometry.H", KeyType::number, 0.048, "m", "layer thickness normal to the base (chute); fill height (split_bottom)",
       {"chute", "split_bottom"}, {}, {{"split_bottom", 0.05}}},
      {"geometry.R_S", KeyType::number, 0.0475, "m", "split radius: the bottom disk r < R_S rotates, the ring beyond is still", sbsc, {}, {}},
      {"geometry.R_shaft", KeyType::number, 0.005, "m",
       "radius of the central shaft, rotating with the disk (an assumption: the paper does not give it)", sbsc, {}, {}},
      {"geometry.R_out", KeyType::number, 0.07, "m", "radius of the still outer wall (an assumption: the paper does not give it)", sbsc, {}, {}},
      {"geometry.split_width", KeyType::number_or_auto, std::string("auto"), "m",
       "the bottom speed falls linearly from omega0 to 0 over [R_S - w/2, R_S + w/2]; auto: one particle diameter d; "
       "0: the sharp split (stress singular there: velocities converge with the grid, the torque does not)", sbsc, {}, {}},
      {"geometry.split_profile", KeyType::string, std::string("linear"), "",
       "shape of the fall of the bottom speed over the split: linear (model.md) or smooth (3s^2 - 2s^3, C1: "
       "no kinks, so the wall stress stays bounded and the torque converges at second order)", sbsc,
       {"linear", "smooth"}, {}},
      {"drive.omega0", KeyType::number, 0.02, "rad/s", "angular speed of the disk and shaft", sbsc, {}, {}},
      {"geometry.theta_deg", KeyType::number, 11.0, "deg", "inclination of the base", chute, {}, {}},

      {"drive.kind", KeyType::string, std::string("speed"), "",
       "planar_shear: speed | stress (top wall); annular: speed | torque (inner wall)",
       {"planar_shear", "annular"}, {"speed", "stress", "torque"}, {}},
      {"drive.wall_speed", KeyType::number, 1e-3, "m/s", "speed of the top wall (drive.kind = speed)", planar, {}, {}},
      {"drive.wall_stress", KeyType::number, nan_, "Pa", "shear stress applied by the top wall (drive.kind = stress)", planar, {}, {}},
      {"drive.inner_speed", KeyType::number, 0.01, "rad/s", "angular speed of the inner wall (drive.kind = speed)", annular, {}, {}},
      {"drive.inner_torque", KeyType::number, nan_, "N m/m",
       "torque per unit height applied by the inner wall (drive.kind = torque)", annular, {}, {}},

      {"pressure.P_top", KeyType::number, 100.0, "Pa",
       "confining pressure at the top (planar, chute), uniform (annular), of the top plate (split_bottom; 0: free surface)", {}, {},
       {{"chute", 0.0}, {"split_bottom", 0.0}}},
      {"pressure.gravity", KeyType::boolean, false, "", "add the weight of the layer to P (planar_shear; depth measured from the top wall)", planar, {}, {}},
      {"pressure.P_min", KeyType::number_or_auto, std::string("auto"), "Pa",
       "pressure floor in the inertial number I (and so in g_loc); the stress ratio uses the unfloored P. "
       "auto: weight of half a particle layer, phi drho G_n d / 2 (0 without gravity)", {}, {}, {}},

      {"fluidity.bc_lo", KeyType::string, std::string("zero_flux"), "",  // 1D scenes only
       "fluidity condition at the low end (y = 0 or r = R_i): zero_flux | value", one_d, {"zero_flux", "value"},
       {{"chute", std::string("value")}}},
      {"fluidity.bc_hi", KeyType::string, std::string("zero_flux"), "", "fluidity condition at the high end: zero_flux | value", one_d,
       {"zero_flux", "value"}, {}},
      {"fluidity.g_lo", KeyType::number, 0.0, "1/s", "g at the low end when bc_lo = value (chute: 0, a rough base)", one_d, {}, {}},
      {"fluidity.g_hi", KeyType::number, 0.0, "1/s", "g at the high end when bc_hi = value", one_d, {}, {}},

      {"grid.n", KeyType::integer, 400L, "", "number of cells (at least 3)", one_d, {}, {}},
      {"grid.nr", KeyType::integer, 120L, "", "cells along r", sbsc, {}, {}},
      {"grid.nz", KeyType::integer, 60L, "", "cells along z", sbsc, {}, {}},
      {"grid.r_beta", KeyType::number, 3.0, "", "sinh clustering of the r cells about the split radius R_S (0 = uniform)", sbsc, {}, {}},
      {"grid.z_beta", KeyType::number, 1.5, "", "tanh clustering of the z cells towards the bottom (0 = uniform)", sbsc, {}, {}},
      {"grid.r_wall_beta", KeyType::number, 0.0, "",
       "additional tanh clustering of the r cells towards the shaft and the outer wall (0 = none)", sbsc, {}, {}},
      {"grid.cluster", KeyType::string, std::string("none"), "", "where stretching puts small cells: none | low | high | both", one_d,
       {"none", "low", "high", "both"}, {}},
      {"grid.beta", KeyType::number, 0.0, "", "tanh stretching strength (0 = uniform, up to 20; the largest cell may be at most 1e6 times the smallest)", one_d, {}, {}},

      {"initial.kind", KeyType::string, std::string("auto"), "",
       "initial state (the start of a transient, the first guess of a steady solve): estimate = local-rheology "
       "estimate with a floor; uniform = g = initial.g everywhere; auto = estimate for steady, uniform for transients",
       {}, {"auto", "estimate", "uniform"}, {}},
      {"initial.g", KeyType::number_or_auto, std::string("auto"), "1/s",
       "uniform initial fluidity; auto: 1e-3 times the nominal fluidity of the drive", {}, {}, {}},

      {"solver.rtol", KeyType::number, 1e-6, "",
       "IDA error tolerance: relative on g (absolute on ln g) and on w relative to the wall speed", {}, {}, {}},
      {"solver.atol", KeyType::number, 1e-8, "", "added to solver.rtol in the same scaling", {}, {}, {}},
      {"solver.ftol", KeyType::number, 1e-10, "",
       "steady residual max-norm target (momentum in units of w_wall, fluidity as a relative rate)", {}, {}, {}},
      {"solver.max_iters", KeyType::integer, 100L, "", "Newton iterations per KINSOL solve", {}, {}, {}},
      {"solver.t_end", KeyType::number_or_auto, std::string("auto"), "s", "end time of a transient (auto: 1e4 t0)", {}, {}, {}},
      {"solver.n_out", KeyType::integer, 40L, "", "number of log-spaced output times when solver.output_times is empty", {}, {}, {}},
      {"solver.output_times", KeyType::list, std::vector<double>{}, "s", "output times of a transient", {}, {}, {}},
      {"solver.max_steps", KeyType::integer, 100000L, "", "cap on IDA steps", {}, {}, {}},
      {"solver.ss_tol", KeyType::number, 1e-6, "",
       "steady-state detector: max over cells of |t0 dg/dt| / g below this ends a transient-to-steady run", {}, {}, {}},
      {"solver.polish", KeyType::boolean, true, "", "polish the detected steady state with KINSOL (without it the end state of IDA is accepted if its residual is within 2 ss_tol + rtol + atol: keep rtol at ss_tol / 10 or below)", {}, {}, {}},
      {"solver.reduced_start", KeyType::string, std::string("dynamic"), "",
       "first guess of a reduced-form solve: dynamic = the dynamic steady state (the forms differ at second "
       "order), estimate = the local-rheology estimate", {}, {"dynamic", "estimate"}, {}},
      {"solver.steady_method", KeyType::string, std::string("auto"), "",
       "steady solver: auto = exact Newton, pseudo-transient continuation if Newton fails, and both again from the "
       "scene's estimate if a uniform first guess (initial.kind = uniform) fails; newton = Newton only; "
       "ptc = pseudo-transient continuation from the first guess, then Newton", {}, {"auto", "newton", "ptc"}, {}},
      {"solver.sequencing", KeyType::boolean, true, "",
       "steady solves on more than 100 cells start from the solution on a 4 times coarser grid (recursively)", {}, {}, {}},
      {"solver.mu_eps", KeyType::number, 1e-9, "", "stress-ratio regularisation: mu = sqrt((gdot/g)^2 + mu_eps^2)", {}, {}, {}},
      {"solver.arrest_ratio", KeyType::number, 1e-12, "",
       "a state whose max g is below this times the nominal fluidity counts as arrested (g -> 0)", {}, {}, {}},

      {"output.dir", KeyType::string, std::string(""), "", "output directory; default out/<case name> (--out overrides)", {}, {}, {}},
      {"output.probes", KeyType::list, std::vector<double>{}, "m",
       "1D: positions (y or r) where w/w_wall, g, mu are reported, default the quarter points; split_bottom: "
       "pairs (r/R_S, z/H) flattened, default [0.5, 0.5, 0.8, 0.5, 0.8, 0.9, 1.0, 0.5] (then dimensionless)", {}, {}, {}},
      {"output.fields", KeyType::list, std::vector<double>{}, "", "(reserved)", {}, {}, {}},
      {"output.local_solution", KeyType::boolean, false, "", "also write the local (A = 0) solution of the scene", {}, {}, {}},
      {"output.snapshots", KeyType::boolean, true, "", "write field snapshots of transient runs at the output times", {}, {}, {}},
      {"check.max_dw_forms", KeyType::number, 0.05, "",
       "ngf check: largest allowed max |w_dynamic - w_reduced| / w_wall (physics: the forms differ at second order)", {}, {}, {}},
      {"check.max_dg_forms", KeyType::number, 0.2, "",
       "ngf check: largest allowed max |g_dynamic - g_reduced| / max g", {}, {}, {}},
      {"check.stability", KeyType::boolean, true, "", "ngf check: restart IDA from the perturbed steady state", {}, {}, {}},
      {"check.perturbation", KeyType::number, 1e-3, "", "ngf check: relative perturbation of g for the stability check", {}, {}, {}},
      {"series.key", KeyType::string, std::string(""), "",
       "a case key to sweep (e.g. geometry.H or pressure.P_top); empty: a single run", {}, {}, {}},
      {"series.values", KeyType::list, std::vector<double>{}, "",
       "values of series.key, one run each (in parallel on the available cores), in the key's unit", {}, {}, {}},
  };
  // output.fields is reserved and not exposed.
  s.erase(std::remove_if(s.begin(), s.end(), [](const KeyInfo& k) { return k.key == "output.fields"; }), s.end());
  return s;
}

std::string type_name(KeyType t) {
  switch (t) {
    case KeyType::number: return "a number";
    case KeyType::integer: return "an integer";
    case KeyType::boolean: return "true or false";
    case KeyType::string: return "a string";
    case KeyType::list: return "a list of numbers";
    case KeyType::number_or_auto: return "a number or \"auto\"";
  }
  return "?";
}

bool applies(const KeyInfo& k, const std::string& scene) {
  return k.scenes.empty() || std::find(k.scenes.begin(), k.scenes.end(), scene) != k.scenes.end();
}

std::string format_value(const CaseValue& v) {
  struct Visitor {
    std::string operator()(double d) const {
      if (std::isnan(d)) return "nan";
      return fmt::format("{}", d);
    }
    std::string operator()(long l) const { return std::to_string(l); }
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(const std::string& s) const { return "\"" + s + "\""; }
    std::string operator()(const std::vector<double>& l) const {
      std::vector<std::string> p;
      for (double d : l) p.push_back(fmt::format("{}", d));
      return "[" + fmt::format("{}", fmt::join(p, ", ")) + "]";
    }
  };
  return std::visit(Visitor{}, v);
}

// Converts a TOML node to a value of the key's type, or throws InputError naming the key.
CaseValue convert(const KeyInfo& k, const toml::node& node) {
  auto bad = [&]() {
    return InputError(fmt::format("case key '{}' must be {}{}", k.key, type_name(k.type),
                                  k.unit.empty() ? "" : " (unit " + k.unit + ")"));
  };
  switch (k.type) {
    case KeyType::number:
      if (auto v = node.value<double>(); v && (node.is_floating_point() || node.is_integer())) return *v;
      throw bad();
    case KeyType::number_or_auto:
      if (node.is_string() && *node.value<std::string>() == "auto") return std::string("auto");
      if (auto v = node.value<double>(); v && (node.is_floating_point() || node.is_integer())) return *v;
      throw bad();
    case KeyType::integer:
      if (node.is_integer()) return static_cast<long>(*node.value<int64_t>());
      throw bad();
    case KeyType::boolean:
      if (node.is_boolean()) return *node.value<bool>();
      throw bad();
    case KeyType::string:
      if (node.is_string()) {
        std::string s = *node.value<std::string>();
        if (!k.choices.empty() && std::find(k.choices.begin(), k.choices.end(), s) == k.choices.end())
          throw InputError(fmt::format("case key '{}' = \"{}\": must be one of {}", k.key, s,
                                       fmt::join(k.choices, ", ")));
        return s;
      }
      throw bad();
    case KeyType::list:
      if (const toml::array* a = node.as_array()) {
        std::vector<double> out;
        for (const auto& e : *a) {
          if (!(e.is_floating_point() || e.is_integer())) throw bad();
          out.push_back(*e.value<double>());
        }
        return out;
      }
      throw bad();
  }
  throw bad();
}

// A case name becomes file and directory names.
void check_name(const std::string& name) {
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      throw InputError(fmt::format("case.name = \"{}\": use letters, digits, '_', '-', '.' only", name));
  if (name.empty() || name.front() == '.')
    throw InputError(fmt::format("case.name = \"{}\": must not be empty or start with '.'", name));
}

}  // namespace

const std::vector<std::string>& scene_names() {
  static const std::vector<std::string> names{"planar_shear", "annular", "chute", "split_bottom"};
  return names;
}

const std::vector<KeyInfo>& case_schema() {
  static const std::vector<KeyInfo> schema = make_schema();
  return schema;
}

const KeyInfo& Case::info(const std::string& key) const {
  for (const auto& k : case_schema())
    if (k.key == key) return k;
  throw std::logic_error("unknown case key requested by the program: " + key);
}

void Case::set_from_toml(const void* tbl_ptr) {
  const auto& tbl = *static_cast<const toml::table*>(tbl_ptr);
  for (auto&& [section_key, section] : tbl) {
    const std::string section_name(section_key.str());
    const toml::table* sec = section.as_table();
    if (!sec)
      throw InputError(fmt::format("case file: top-level key '{}' is not a section; keys live in sections "
                                   "such as [material] or [grid]", section_name));
    bool known_section = false;
    for (const auto& ki : case_schema())
      if (ki.key.rfind(section_name + ".", 0) == 0) known_section = true;
    if (!known_section)
      throw InputError(fmt::format("case file: unknown section [{}] (sections: case, material, gravity, geometry, "
                                   "drive, pressure, fluidity, grid, initial, solver, output, check, series)",
                                   section_name));
    for (auto&& [key, node] : *sec) {
      const std::string full = section_name + "." + std::string(key.str());
      const KeyInfo* k = nullptr;
      for (const auto& ki : case_schema())
        if (ki.key == full) k = &ki;
      if (!k) throw InputError(fmt::format("case file: unknown key '{}' (see `ngf describe` or cases/*.toml for the keys)", full));
      values_[full] = convert(*k, node);
      user_set_.insert(full);
    }
  }
}

void Case::apply_override(const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(fmt::format("--set '{}': expected key=value, e.g. --set material.mu_s=0.2", kv));
  std::string key = kv.substr(0, eq), val = kv.substr(eq + 1);
  auto trim = [](std::string& s) {
    s.erase(0, s.find_first_not_of(" \t"));
    s.erase(s.find_last_not_of(" \t") + 1);
  };
  trim(key);
  trim(val);
  const KeyInfo* k = nullptr;
  for (const auto& ki : case_schema())
    if (ki.key == key) k = &ki;
  if (!k) throw InputError(fmt::format("--set: unknown key '{}'", key));
  // Parse the value as TOML; a bare word is taken as a string.
  toml::table t;
  try {
    t = toml::parse("v = " + val);
  } catch (const toml::parse_error&) {
    t = toml::table{{"v", val}};
  }
  values_[key] = convert(*k, *t.get("v"));
  user_set_.insert(key);
  // an override of a finished case (Case::with) is checked as finish() checks a file
  if (!scene_.empty() && !applies(*k, scene_))
    throw InputError(fmt::format("case key '{}' is not used by scene '{}' (it applies to {})", key, scene_,
                                 fmt::join(k->scenes, ", ")));
  if (key == "case.name" && !std::get<std::string>(values_[key]).empty()) {
    name_ = std::get<std::string>(values_[key]);
    if (!scene_.empty()) check_name(name_);
  }
}

void Case::finish() {
  scene_ = std::get<std::string>(values_.count("case.scene") ? values_["case.scene"] : CaseValue(std::string()));
  if (scene_.empty())
    throw InputError(fmt::format("case: [case] scene is required (one of {})", fmt::join(scene_names(), ", ")));
  for (const auto& key : user_set_) {
    const KeyInfo& k = info(key);
    if (!applies(k, scene_))
      throw InputError(fmt::format("case key '{}' is not used by scene '{}' (it applies to {})", key, scene_,
                                   fmt::join(k.scenes, ", ")));
  }
  for (const auto& k : case_schema()) {
    if (!applies(k, scene_) || values_.count(k.key)) continue;
    auto it = k.scene_defaults.find(scene_);
    values_[k.key] = it != k.scene_defaults.end() ? it->second : k.def;
  }
  const std::string given = std::get<std::string>(values_["case.name"]);
  if (!given.empty()) name_ = given;
  if (name_.empty()) name_ = scene_;
  check_name(name_);
  values_["case.name"] = name_;
  // drive.kind must suit the scene
  if (values_.count("drive.kind")) {
    const std::string& kind = std::get<std::string>(values_["drive.kind"]);
    if (scene_ == "planar_shear" && kind == "torque")
      throw InputError("drive.kind = \"torque\" is for the annular scene; planar_shear takes speed or stress");
    if (scene_ == "annular" && kind == "stress")
      throw InputError("drive.kind = \"stress\" is for planar_shear; the annular scene takes speed or torque");
  }
}

Case Case::from_string(const std::string& text, const std::string& name, const std::vector<std::string>& overrides) {
  Case c;
  c.name_ = name;
  toml::table tbl;
  try {
    tbl = toml::parse(text);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("case file {}: malformed TOML at line {}, column {}: {}", name,
                                 e.source().begin.line, e.source().begin.column, e.description()));
  }
  c.set_from_toml(&tbl);
  for (const auto& o : overrides) c.apply_override(o);
  c.finish();
  return c;
}

Case Case::load_file(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot read case file '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return from_string(ss.str(), std::filesystem::path(path).stem().string(), overrides);
}

Case Case::builtin_default(const std::vector<std::string>& overrides) {
  // named after its scene unless overridden: default_annular, or default_chute with --set case.scene=chute
  Case c = from_string("[case]\nscene = \"annular\"\n", "", overrides);
  if (!c.user_set("case.name")) {
    c.name_ = "default_" + c.scene_;
    c.values_["case.name"] = c.name_;
  }
  return c;
}

const CaseValue& Case::value(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end())
    throw InputError(fmt::format("case key '{}' is not available for scene '{}'", key, scene_));
  return it->second;
}

double Case::number(const std::string& key) const {
  const CaseValue& v = value(key);
  if (auto it = resolved_.find(key); it != resolved_.end()) return it->second;
  if (const double* d = std::get_if<double>(&v)) return *d;
  throw std::logic_error("case key " + key + " is \"auto\" and was not resolved");
}
long Case::integer(const std::string& key) const { return std::get<long>(value(key)); }
bool Case::flag(const std::string& key) const { return std::get<bool>(value(key)); }
const std::string& Case::str(const std::string& key) const { return std::get<std::string>(value(key)); }
const std::vector<double>& Case::list(const std::string& key) const { return std::get<std::vector<double>>(value(key)); }
bool Case::is_auto(const std::string& key) const {
  const CaseValue& v = value(key);
  return std::holds_alternative<std::string>(v) && !resolved_.count(key);
}
bool Case::user_set(const std::string& key) const { return user_set_.count(key) > 0; }
void Case::resolve(const std::string& key, double v) { resolved_[key] = v; }

std::string Case::resolved_toml() const { return to_toml(true); }

std::string Case::to_toml(bool resolved) const {
  std::string out = resolved ? fmt::format("# Resolved case '{}' (scene {}): every key the scene uses, with the value used.\n", name_, scene_)
                             : fmt::format("# Case '{}' (scene {}): every key the scene uses, with its unit and default.\n", name_, scene_);
  std::string section;
  for (const auto& k : case_schema()) {
    if (!applies(k, scene_)) continue;
    const std::string sec = k.key.substr(0, k.key.find('.'));
    if (sec != section) {
      out += fmt::format("\n[{}]\n", sec);
      section = sec;
    }
    CaseValue v = values_.at(k.key);
    if (auto it = resolved_.find(k.key); resolved && it != resolved_.end()) v = it->second;
    std::string val = format_value(v);
    if (val == "nan") val = "nan";  // TOML's not-a-number: the key is not set
    out += fmt::format("# {}{}\n", k.doc, k.unit.empty() ? "" : " [" + k.unit + "]");
    out += fmt::format("{} = {}", k.key.substr(k.key.find('.') + 1), val);
    out += resolved ? fmt::format("  # {}\n", user_set(k.key) ? "set" : "default") : "\n";
  }
  return out;
}

}  // namespace ngf
