// Typed case configuration (see include/ngf/config/config.hpp): strict TOML and overrides are
// parsed into CaseConfig through the schema (schema.cpp), resolved and validated (validate.cpp),
// and printed back from the typed values as the resolved case.
#include "ngf/config/config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fmt/core.h>
#include <fmt/format.h>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "ngf/errors.hpp"
#include "schema.hpp"

namespace ngf {

using config_detail::Entry;
using config_detail::Type;
using config_detail::Value;

std::string to_string(SceneKind s) { return config_detail::name_of(config_detail::scene_names(), s); }
std::string to_string(Mode m) { return config_detail::name_of(config_detail::mode_names(), m); }
std::string to_string(Form f) { return config_detail::name_of(config_detail::form_names(), f); }
std::string to_string(DriveKind d) { return config_detail::name_of(config_detail::drive_names(), d); }
bool is_2d(SceneKind s) { return s == SceneKind::split_bottom; }

namespace {

// Keys with the values given for them (file, then overrides in order), before the scene is known.
using Given = std::vector<std::pair<const Entry*, Value>>;

std::string type_name(Type t) {
  switch (t) {
    case Type::number: return "a number";
    case Type::integer: return "an integer";
    case Type::boolean: return "true or false";
    case Type::string: return "a string";
    case Type::list: return "a list of numbers";
    case Type::number_or_auto: return "a number or \"auto\"";
  }
  return "?";
}

std::optional<double> number_of(const toml::node& node) {
  if (node.is_floating_point() || node.is_integer()) return node.value<double>();
  return std::nullopt;
}

// Converts a TOML node to a value of the key's type, or throws InputError naming the key.
Value convert(const Entry& k, const toml::node& node) {
  auto bad = [&]() {
    return InputError(fmt::format("case key '{}' must be {}{}", k.key, type_name(k.type),
                                  k.unit.empty() ? "" : " (unit " + k.unit + ")"));
  };
  switch (k.type) {
    case Type::number:
      if (auto v = number_of(node)) return *v;
      throw bad();
    case Type::number_or_auto:
      if (node.is_string() && *node.value<std::string>() == "auto") return std::string("auto");
      if (auto v = number_of(node)) return *v;
      throw bad();
    case Type::integer:
      if (node.is_integer()) return static_cast<long>(*node.value<int64_t>());
      throw bad();
    case Type::boolean:
      if (node.is_boolean()) return *node.value<bool>();
      throw bad();
    case Type::string:
      if (node.is_string()) {
        std::string s = *node.value<std::string>();
        if (!k.choices.empty() && std::find(k.choices.begin(), k.choices.end(), s) == k.choices.end())
          throw InputError(fmt::format("case key '{}' = \"{}\": must be one of {}", k.key, s, fmt::join(k.choices, ", ")));
        return s;
      }
      throw bad();
    case Type::list:
      if (const toml::array* a = node.as_array()) {
        std::vector<double> out;
        for (const auto& e : *a) {
          auto v = number_of(e);
          if (!v) throw bad();
          out.push_back(*v);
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

void add_from_table(const toml::table& tbl, Given& given) {
  for (auto&& [section_key, section] : tbl) {
    const std::string section_name(section_key.str());
    const toml::table* sec = section.as_table();
    if (!sec)
      throw InputError(fmt::format("case file: top-level key '{}' is not a section; keys live in sections "
                                   "such as [material] or [grid]", section_name));
    const bool known_section = std::any_of(config_detail::schema().begin(), config_detail::schema().end(),
                                           [&](const Entry& e) { return e.key.rfind(section_name + ".", 0) == 0; });
    if (!known_section)
      throw InputError(fmt::format("case file: unknown section [{}] (sections: case, material, gravity, geometry, "
                                   "drive, pressure, fluidity, grid, initial, solver, output, check, series)",
                                   section_name));
    for (auto&& [key, node] : *sec) {
      const std::string full = section_name + "." + std::string(key.str());
      const Entry* k = config_detail::find_entry(full);
      if (!k) throw InputError(fmt::format("case file: unknown key '{}' (see `ngf describe` or cases/*.toml for the keys)", full));
      given.emplace_back(k, convert(*k, node));
    }
  }
}

// "key=value": the value in TOML syntax, or a bare word taken as a string.
std::pair<const Entry*, Value> parse_override(const std::string& kv) {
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
  const Entry* k = config_detail::find_entry(key);
  if (!k) throw InputError(fmt::format("--set: unknown key '{}'", key));
  toml::table t;
  try {
    t = toml::parse("v = " + val);
  } catch (const toml::parse_error&) {
    t = toml::table{{"v", val}};
  }
  return {k, convert(*k, *t.get("v"))};
}

void not_used(const Entry& k, SceneKind scene) {
  throw InputError(fmt::format("case key '{}' is not used by scene '{}' (it applies to {})", k.key, to_string(scene),
                               fmt::join(k.scenes, ", ")));
}

// Sets one key's field and the bookkeeping of "auto" keys.
void assign(CaseConfig& c, const Entry& k, const Value& v) {
  try {
    k.bind.set(c, v);
  } catch (const std::out_of_range&) {
    throw InputError(fmt::format("{} = {}: out of range for an integer of this key", k.key, config_detail::format_value(v)));
  }
  const auto* s = std::get_if<std::string>(&v);
  if (k.type == Type::number_or_auto && s && *s == "auto") c.auto_keys.insert(k.key);
  else c.auto_keys.erase(k.key);
}

// A configuration of `scene` with every key at its default ("auto" keys not yet resolved).
CaseConfig defaults(SceneKind scene, const std::string& name) {
  CaseConfig c;
  c.scene = scene;
  c.name = name;
  for (const Entry& k : config_detail::schema()) {
    if (k.key == "case.scene") continue;
    assign(c, k, config_detail::default_for(k, scene));
    if (!config_detail::applies(k, scene)) c.auto_keys.erase(k.key);  // never printed, never resolved
  }
  return c;
}

// Scene-level rules that need no values: keys the scene uses, a name, a drive that suits it.
void check_keys(const CaseConfig& c) {
  for (const std::string& key : c.user_set) {
    const Entry* k = config_detail::find_entry(key);
    if (k && !config_detail::applies(*k, c.scene)) not_used(*k, c.scene);
  }
  check_name(c.name);
  if (c.scene == SceneKind::planar_shear && c.drive.kind == DriveKind::torque)
    throw InputError("drive.kind = \"torque\" is for the annular scene; planar_shear takes speed or stress");
  if (c.scene == SceneKind::annular && c.drive.kind == DriveKind::stress)
    throw InputError("drive.kind = \"stress\" is for planar_shear; the annular scene takes speed or torque");
}

void finish(CaseConfig& c) {
  check_keys(c);
  config_detail::resolve_auto(c);
  config_detail::validate(c);
}

// The configuration from given values; `name` is the default name (file stem; "" = the scene).
CaseConfig build(const Given& given, const std::string& name) {
  std::string scene_text;
  for (const auto& [k, v] : given)
    if (k->key == "case.scene") scene_text = std::get<std::string>(v);
  if (scene_text.empty()) {
    std::vector<std::string> names;
    for (const auto& [s, n] : config_detail::scene_names()) names.push_back(n);
    throw InputError(fmt::format("case: [case] scene is required (one of {})", fmt::join(names, ", ")));
  }
  SceneKind scene = SceneKind::annular;
  for (const auto& [s, n] : config_detail::scene_names())
    if (n == scene_text) scene = s;
  CaseConfig c = defaults(scene, name.empty() ? scene_text : name);
  for (const auto& [k, v] : given) {
    if (k->key != "case.scene") assign(c, *k, v);
    c.user_set.insert(k->key);
  }
  finish(c);
  return c;
}

// The given values that reproduce `c`: its set keys ("auto" where the user wrote it).
Given given_of(const CaseConfig& c) {
  Given g;
  for (const std::string& key : c.user_set) {
    const Entry* k = config_detail::find_entry(key);
    if (!k) continue;
    g.emplace_back(k, c.auto_keys.count(key) ? Value(std::string("auto")) : k->bind.get(c));
  }
  return g;
}

}  // namespace

CaseConfig load_case_text(const std::string& text, const std::string& name, const std::vector<std::string>& overrides) {
  toml::table tbl;
  try {
    tbl = toml::parse(text);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("case file {}: malformed TOML at line {}, column {}: {}", name, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
  Given given;
  add_from_table(tbl, given);
  for (const std::string& o : overrides) given.push_back(parse_override(o));
  return build(given, name);
}

CaseConfig load_case_file(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot read case file '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return load_case_text(ss.str(), std::filesystem::path(path).stem().string(), overrides);
}

CaseConfig builtin_case(const std::vector<std::string>& overrides) {
  // named after its scene unless overridden: default_annular, or default_chute with --set case.scene=chute
  CaseConfig c = load_case_text("[case]\nscene = \"annular\"\n", "", overrides);
  if (!c.user_set.count("case.name")) c.name = "default_" + to_string(c.scene);
  return c;
}

CaseConfig with_overrides(const CaseConfig& c, const std::vector<std::string>& overrides) {
  Given more;
  for (const std::string& o : overrides) more.push_back(parse_override(o));
  const auto scene_change = std::find_if(more.begin(), more.end(), [&](const auto& kv) {
    return kv.first->key == "case.scene" && std::get<std::string>(kv.second) != to_string(c.scene);
  });
  if (scene_change != more.end()) {
    // another scene has other keys and defaults: rebuild from the keys that were set
    Given all = given_of(c);
    all.insert(all.end(), more.begin(), more.end());
    return build(all, c.name);
  }
  // The same scene: patch the typed values (fields changed in code survive), then resolve the
  // "auto" keys again from the new values and check everything again.
  CaseConfig out = c;
  for (const auto& [k, v] : more) {
    if (k->key != "case.scene") assign(out, *k, v);
    out.user_set.insert(k->key);
  }
  finish(out);
  return out;
}

namespace {

std::string to_toml(const CaseConfig& c, bool resolved, const ResolvedValues& scene_values) {
  const std::string scene = to_string(c.scene);
  std::string out =
      resolved ? fmt::format("# Resolved case '{}' (scene {}): every key the scene uses, with the value used.\n", c.name, scene)
               : fmt::format("# Case '{}' (scene {}): every key the scene uses, with its unit and default.\n", c.name, scene);
  std::string section;
  for (const Entry& k : config_detail::schema()) {
    if (!config_detail::applies(k, c.scene)) continue;
    const std::string sec = k.key.substr(0, k.key.find('.'));
    if (sec != section) {
      out += fmt::format("\n[{}]\n", sec);
      section = sec;
    }
    Value v = k.bind.get(c);
    if (!resolved && c.auto_keys.count(k.key)) v = std::string("auto");
    // a scene value fills an "auto" key only: a value given in the case is the value used
    if (auto it = scene_values.find(k.key); resolved && it != scene_values.end() && c.auto_keys.count(k.key)) v = it->second;
    out += fmt::format("# {}{}\n", k.doc, k.unit.empty() ? "" : " [" + k.unit + "]");
    out += fmt::format("{} = {}", k.key.substr(k.key.find('.') + 1), config_detail::format_value(v));
    out += resolved ? fmt::format("  # {}\n", c.user_set.count(k.key) ? "set" : "default") : "\n";
  }
  return out;
}

std::string type_doc(Type t) {
  switch (t) {
    case Type::number: return "number";
    case Type::integer: return "integer";
    case Type::boolean: return "boolean";
    case Type::string: return "string";
    case Type::list: return "list of numbers";
    case Type::number_or_auto: return "number or \"auto\"";
  }
  return "?";
}

}  // namespace

std::string resolved_toml(const CaseConfig& c, const ResolvedValues& scene_values) { return to_toml(c, true, scene_values); }

std::string template_toml(const CaseConfig& c) { return to_toml(c, false, {}); }

const std::vector<KeyDoc>& case_keys() {
  static const std::vector<KeyDoc> docs = [] {
    std::vector<KeyDoc> d;
    for (const Entry& k : config_detail::schema()) {
      std::string def = config_detail::format_value(k.def);
      for (const auto& [scene, v] : k.scene_defaults) def += fmt::format("; {}: {}", scene, config_detail::format_value(v));
      d.push_back({k.key, type_doc(k.type), k.unit, k.doc, def, k.scenes, k.choices});
    }
    return d;
  }();
  return docs;
}

}  // namespace ngf
