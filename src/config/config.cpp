// Typed case configuration (see include/ngf/config/config.hpp): strict TOML and overrides are
// parsed into CaseConfig through the schema (schema.cpp), resolved and validated (validate.cpp),
// and printed back from the typed values as the resolved case.
#include "ngf/config/config.hpp"

#include <toml++/toml.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fmt/core.h>
#include <fmt/format.h>
#include <stdexcept>
#include <unordered_set>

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

// A case name becomes file and directory names (with suffixes such as ".resolved.toml.partial",
// and a series member's "_<key><value>"), so it is short and of portable characters.
void check_name(const std::string& name) {
  if (name.size() > max_name_length)
    throw InputError(fmt::format("case.name = \"{}...\": {} characters; at most {} (it names the output files)",
                                 name.substr(0, 40), name.size(), max_name_length));
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      throw InputError(fmt::format("case.name = \"{}\": use letters, digits, '_', '-', '.' only", name));
  if (name.empty() || name.front() == '.')
    throw InputError(fmt::format("case.name = \"{}\": must not be empty or start with '.'", name));
}

// Text for a message: at most 60 characters of `s`.
std::string shown(const std::string& s) { return s.size() <= 60 ? s : s.substr(0, 60) + "..."; }

// The shape of a TOML text, bounded before the parser sees it: toml++ recurses once per level of
// nested arrays and inline tables and once per part of a dotted key or table header, so 100 000
// levels, or a header of 31 000 parts, overflow the stack. One pass over the text, skipping
// strings and comments, finds the nesting depth and the parts of every key.
class TomlShape {
 public:
  TomlShape(const std::string& text, const std::string& where) : t_(text), where_(where) {}

  void check() {
    std::vector<char> open;  // '[' array, '{' inline table
    bool key = true, line_start = true;
    int parts = 1;
    while (i_ < t_.size()) {
      const char c = t_[i_];
      if (c == '"' || c == '\'') {
        skip_string();
        line_start = false;
      } else if (c == '#') {
        while (i_ < t_.size() && t_[i_] != '\n') ++i_;
      } else if (c == '\n') {
        ++line_;
        ++i_;
        if (open.empty()) key = line_start = true, parts = 1;
      } else if (c == ' ' || c == '\t' || c == '\r') {
        ++i_;
      } else if (key && line_start && open.empty() && c == '[') {
        header();
        line_start = false;
      } else if (key) {
        line_start = false;
        if (c == '.') count_part(parts);
        if (c == '=') key = false;
        if (c == '}' && !open.empty()) open.pop_back(), key = false;  // an empty inline table
        ++i_;
      } else {
        value_char(c, open, key, parts);
        ++i_;
      }
    }
  }

 private:
  const std::string& t_;
  const std::string& where_;
  std::size_t i_ = 0;
  int line_ = 1;

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(fmt::format("{}: line {}: {}", where_, line_, what));
  }
  void count_part(int& parts) const {
    if (++parts > max_key_parts)
      fail(fmt::format("a key or table header of more than {} dotted parts (case keys have two)", max_key_parts));
  }
  bool at(const char* s) const { return t_.compare(i_, std::strlen(s), s) == 0; }

  // One character of a value: brackets open and close, a comma in an inline table starts a key.
  void value_char(char c, std::vector<char>& open, bool& key, int& parts) const {
    if (c == '[' || c == '{') {
      open.push_back(c);
      if (open.size() > static_cast<std::size_t>(max_toml_nesting))
        fail(fmt::format("arrays or inline tables nested more than {} levels deep", max_toml_nesting));
      key = c == '{';
      parts = 1;
    } else if ((c == ']' || c == '}') && !open.empty()) {
      open.pop_back();
    } else if (c == ',' && !open.empty() && open.back() == '{') {
      key = true;
      parts = 1;
    }
  }

  // [a.b] or [[a.b]]: the parts up to the closing bracket; the rest of the line is the caller's.
  void header() {
    int parts = 1;
    for (++i_; i_ < t_.size() && t_[i_] != '\n' && t_[i_] != ']';) {
      if (t_[i_] == '"' || t_[i_] == '\'') {
        skip_string();
        continue;
      }
      if (t_[i_] == '.') count_part(parts);
      ++i_;
    }
  }

  // A basic or literal string, one line or multi-line; ends after its closing quotes.
  void skip_string() {
    const char q = t_[i_];
    const char* triple = q == '"' ? "\"\"\"" : "'''";
    const bool multi = at(triple);
    i_ += multi ? 3 : 1;
    while (i_ < t_.size()) {
      const char c = t_[i_];
      if (c == '\n') {
        if (!multi) return;  // unterminated: the parser says so
        ++line_;
      }
      if (q == '"' && c == '\\' && i_ + 1 < t_.size()) {
        if (t_[i_ + 1] == '\n') ++line_;
        i_ += 2;
        continue;
      }
      if (c == q && (!multi || at(triple))) {
        i_ += multi ? 3 : 1;
        return;
      }
      ++i_;
    }
  }
};

void add_from_table(const toml::table& tbl, Given& given) {
  for (auto&& [section_key, section] : tbl) {
    const std::string section_name(section_key.str());
    if (section_name == "schedule") continue;  // not flat keys: parse_schedule
    const toml::table* sec = section.as_table();
    if (!sec)
      throw InputError(fmt::format("case file: top-level key '{}' is not a section; keys live in sections "
                                   "such as [material] or [grid]", section_name));
    const bool known_section = std::any_of(config_detail::schema().begin(), config_detail::schema().end(),
                                           [&](const Entry& e) { return e.key.rfind(section_name + ".", 0) == 0; });
    if (!known_section)
      throw InputError(fmt::format("case file: unknown section [{}] (sections: case, material, gravity, geometry, "
                                   "drive, pressure, fluidity, grid, initial, solver, output, check, series, onset, limits, schedule)",
                                   section_name));
    for (auto&& [key, node] : *sec) {
      const std::string full = section_name + "." + std::string(key.str());
      const Entry* k = config_detail::find_entry(full);
      if (!k) throw InputError(fmt::format("case file: unknown key '{}' (see `ngf describe` or cases/*.toml for the keys)", full));
      given.emplace_back(k, convert(*k, node));
    }
  }
}

// [[schedule.stage]] tables and [schedule.stepwise] (docs/cases.md): the keys a stage sets are
// checked against the scene in validate (check_schedule); here only their shape.
CaseConfig::Schedule parse_schedule(const toml::node& node) {
  CaseConfig::Schedule out;
  const toml::table* sec = node.as_table();
  if (!sec) throw InputError("case file: 'schedule' must be a section ([[schedule.stage]] tables, [schedule.stepwise])");
  auto number = [](const toml::node& n, const std::string& what) {
    if (auto v = number_of(n)) return *v;
    throw InputError(fmt::format("{} must be a number", what));
  };
  for (auto&& [key, value] : *sec) {
    const std::string k(key.str());
    if (k == "stage") {
      const toml::array* arr = value.as_array();
      if (!arr || !arr->is_array_of_tables())
        throw InputError("schedule.stage: write each stage as a [[schedule.stage]] table");
      for (std::size_t i = 0; i < arr->size(); ++i) {
        const toml::table& t = *arr->get(i)->as_table();
        const std::string where = fmt::format("schedule stage {}", i + 1);
        CaseConfig::Schedule::Stage st;
        bool has_duration = false;
        for (auto&& [sk, sv] : t) {
          const std::string name(sk.str());
          if (name == "name") {
            if (!sv.is_string()) throw InputError(where + ".name must be a string");
            st.name = *sv.value<std::string>();
          } else if (name == "duration") {
            st.duration = number(sv, where + ".duration (s)");
            has_duration = true;
          } else if (name == "until") {
            if (!sv.is_string() || *sv.value<std::string>() != "steady")
              throw InputError(where + ".until: the only choice is \"steady\" (the stage ends early once steady; "
                                       "its duration is the cap)");
            st.until_steady = true;
          } else if (const toml::table* keys = sv.as_table()) {
            // dotted keys: drive.omega0 = 0.02, pressure.P_top = { ramp_to = 240.7 }
            for (auto&& [kk, kv] : *keys) {
              CaseConfig::Schedule::Setting set;
              set.key = name + "." + std::string(kk.str());
              const std::string what = where + "." + set.key;
              if (const toml::table* ramp = kv.as_table()) {
                const toml::node* to = ramp->get("ramp_to");
                if (!to || ramp->size() != 1)
                  throw InputError(what + ": a table here is { ramp_to = value } (a linear ramp over the stage)");
                set.value = number(*to, what + ".ramp_to");
                set.ramp = true;
              } else {
                set.value = number(kv, what);
              }
              if (std::any_of(st.settings.begin(), st.settings.end(), [&](const auto& o) { return o.key == set.key; }))
                throw InputError(what + ": set twice in one stage");
              st.settings.push_back(set);
            }
          } else {
            throw InputError(fmt::format("{}: unknown key '{}' (a stage has name, duration, until and the keys it sets, "
                                         "e.g. drive.omega0 = 0.02)", where, name));
          }
        }
        if (!has_duration) throw InputError(where + ": duration is required (s; the cap of an until = \"steady\" stage)");
        if (st.name.empty()) st.name = fmt::format("stage {}", i + 1);
        out.stages.push_back(std::move(st));
      }
    } else if (k == "stepwise") {
      const toml::table* t = value.as_table();
      if (!t) throw InputError("schedule.stepwise must be a table: [schedule.stepwise] with speed, travel, pause, count");
      auto& w = out.stepwise;
      bool got[4] = {false, false, false, false};
      for (auto&& [sk, sv] : *t) {
        const std::string name(sk.str());
        const std::string what = "schedule.stepwise." + name;
        if (name == "speed") w.speed = number(sv, what), got[0] = true;
        else if (name == "travel") w.travel = number(sv, what + " (rad or m)"), got[1] = true;
        else if (name == "pause") w.pause = number(sv, what + " (s)"), got[2] = true;
        else if (name == "count") {
          if (!sv.is_integer()) throw InputError(what + " must be an integer");
          w.count = static_cast<long>(*sv.value<int64_t>());
          got[3] = true;
        } else
          throw InputError(fmt::format("schedule.stepwise: unknown key '{}' (speed, travel, pause, count)", name));
      }
      if (!(got[0] && got[1] && got[2] && got[3]))
        throw InputError("schedule.stepwise: speed, travel, pause and count are all required");
      if (w.count < 1) throw InputError(fmt::format("schedule.stepwise.count = {}: must be at least 1", w.count));
    } else {
      throw InputError(fmt::format("schedule: unknown key '{}' ([[schedule.stage]] tables and [schedule.stepwise])", k));
    }
  }
  return out;
}

// "key=value": the value in TOML syntax, or a bare word taken as a string.
std::pair<const Entry*, Value> parse_override(const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(fmt::format("--set '{}': expected key=value, e.g. --set material.mu_s=0.2", shown(kv)));
  std::string key = kv.substr(0, eq), val = kv.substr(eq + 1);
  auto trim = [](std::string& s) {
    s.erase(0, s.find_first_not_of(" \t"));
    s.erase(s.find_last_not_of(" \t") + 1);
  };
  trim(key);
  trim(val);
  const Entry* k = config_detail::find_entry(key);
  if (!k && key.rfind("schedule.", 0) == 0)
    throw InputError(fmt::format("--set {}: a schedule is written in the case file ([[schedule.stage]], [schedule.stepwise])",
                                 shown(key)));
  if (!k) throw InputError(fmt::format("--set: unknown key '{}'", shown(key)));
  // one value on one line: what follows a line break would be parsed as more keys, and ignored
  if (std::any_of(val.begin(), val.end(), [](char ch) { return static_cast<unsigned char>(ch) < 0x20 && ch != '\t'; }))
    throw InputError(fmt::format("--set {}: the value contains a line break or another control character "
                                 "(one key=value per --set, on one line)", key));
  const std::string text = "v = " + val;
  TomlShape(text, fmt::format("--set {}", key)).check();
  toml::table t;
  try {
    t = toml::parse(text);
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
  } catch (const std::out_of_range& e) {
    throw InputError(fmt::format("{} = {}: out of range ({})", k.key, config_detail::format_value(v), e.what()));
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
CaseConfig build(const Given& given, const std::string& name, const CaseConfig::Schedule& schedule = {}) {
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
  c.schedule = schedule;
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

// What a file that is not a regular file is, for the message.
std::string file_kind(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a plain file";
}

[[noreturn]] void read_failed(const std::string& path, int err) {
  throw InputError(fmt::format("cannot read case file '{}': {}", path, std::strerror(err)));
}

// The text of a case file: a regular file (a FIFO would block, a device never end) of at most
// max_case_bytes, read with every failure reported with its cause. The path is checked before
// it is opened (without blocking) and the open file again.
std::string read_case_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) read_failed(path, errno);
  const auto refuse_kind = [&](const struct stat& s) {
    if (!S_ISREG(s.st_mode)) throw InputError(fmt::format("case file '{}' is not a regular file ({})", path, file_kind(s.st_mode)));
    if (static_cast<std::size_t>(s.st_size) > max_case_bytes)
      throw InputError(fmt::format("case file '{}' is too large ({} bytes; at most {})", path, s.st_size, max_case_bytes));
  };
  refuse_kind(st);
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) read_failed(path, errno);
  std::string text;
  int err = ::fstat(fd, &st) != 0 ? errno : 0;
  if (err == 0) {
    try {
      refuse_kind(st);
    } catch (...) {
      ::close(fd);
      throw;
    }
  }
  // files of /proc report size 0: read up to one byte past the bound, whatever the size says
  char buf[65536];
  while (err == 0 && text.size() <= max_case_bytes) {
    const ssize_t k = ::read(fd, buf, sizeof buf);
    if (k < 0 && errno == EINTR) continue;
    if (k < 0) err = errno;
    if (k <= 0) break;
    text.append(buf, static_cast<std::size_t>(k));
  }
  ::close(fd);
  if (err != 0) read_failed(path, err);
  if (text.size() > max_case_bytes)
    throw InputError(fmt::format("case file '{}' is too large (more than {} bytes)", path, max_case_bytes));
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw InputError(fmt::format("case file '{}' is empty (a case needs at least [case] scene = ...)", path));
  return text;
}

}  // namespace

CaseConfig load_case_text(const std::string& text, const std::string& name, const std::vector<std::string>& overrides) {
  if (text.size() > max_case_bytes)
    throw InputError(fmt::format("case {}: too large ({} bytes; a case file has at most {} bytes)", name, text.size(),
                                 max_case_bytes));
  TomlShape(text, "case file " + name).check();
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
  CaseConfig::Schedule schedule;
  if (const toml::node* sch = tbl.get("schedule")) schedule = parse_schedule(*sch);
  return build(given, name, schedule);
}

CaseConfig load_case_file(const std::string& path, const std::vector<std::string>& overrides) {
  return load_case_text(read_case_file(path), std::filesystem::path(path).stem().string(), overrides);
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
    return build(all, c.name, c.schedule);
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

double numeric_value(const CaseConfig& c, const std::string& key, const std::string& what) {
  const config_detail::Entry* k = config_detail::find_entry(key);
  if (!k) throw InputError(fmt::format("{} = \"{}\": unknown key", what, key));
  if (!config_detail::applies(*k, c.scene))
    throw InputError(fmt::format("{} = \"{}\": the key is not used by scene '{}'", what, key, to_string(c.scene)));
  const config_detail::Value v = k->bind.get(c);
  if (const double* d = std::get_if<double>(&v)) return *d;
  if (const long* l = std::get_if<long>(&v)) return static_cast<double>(*l);
  throw InputError(fmt::format("{} = \"{}\": the key is not a number", what, key));
}

std::string schedule_speed_key(const CaseConfig& c) {
  switch (c.scene) {
    case SceneKind::planar_shear: return c.drive.kind == DriveKind::speed ? "drive.wall_speed" : "";
    case SceneKind::annular: return c.drive.kind == DriveKind::speed ? "drive.inner_speed" : "";
    case SceneKind::split_bottom: return "drive.omega0";
    case SceneKind::chute: return "";
  }
  return "";
}

std::vector<std::string> schedule_keys(const CaseConfig& c) {
  std::vector<std::string> keys;
  switch (c.scene) {
    case SceneKind::planar_shear:
      keys.push_back(c.drive.kind == DriveKind::speed ? "drive.wall_speed" : "drive.wall_stress");
      break;
    case SceneKind::annular:
      keys.push_back(c.drive.kind == DriveKind::speed ? "drive.inner_speed" : "drive.inner_torque");
      break;
    case SceneKind::chute: keys.push_back("geometry.theta_deg"); break;
    case SceneKind::split_bottom: keys.push_back("drive.omega0"); break;
  }
  keys.push_back("pressure.P_top");
  return keys;
}

double schedule_value(const CaseConfig& c, const std::string& key) { return numeric_value(c, key, "schedule key"); }

CaseConfig with_schedule_values(const CaseConfig& c, const std::map<std::string, double>& values) {
  CaseConfig out = c;
  for (const auto& [key, v] : values) {
    const Entry* k = config_detail::find_entry(key);
    if (!k) throw std::logic_error("with_schedule_values: unknown key " + key);
    k->bind.set(out, Value(v));
  }
  return out;
}

std::vector<CaseConfig::Schedule::Stage> schedule_stages(const CaseConfig& c) {
  std::vector<CaseConfig::Schedule::Stage> out = c.schedule.stages;
  const auto& w = c.schedule.stepwise;
  const std::string key = schedule_speed_key(c);
  for (long k = 1; k <= w.count && !key.empty(); ++k) {
    out.push_back({fmt::format("step {}", k), w.travel / std::abs(w.speed), false, {{key, w.speed, false}}});
    if (w.pause > 0.0) out.push_back({fmt::format("pause {}", k), w.pause, false, {{key, 0.0, false}}});
  }
  return out;
}

double schedule_duration(const CaseConfig& c) {
  double t = 0.0;
  for (const auto& st : schedule_stages(c)) t += st.duration;
  return t;
}

namespace {

// A value as it appears in a member's name: "-" and "+" spelled m and p (1e-05 -> 1em05).
std::string value_tag(const std::string& text) {
  std::string s = text;
  for (char& ch : s) {
    if (ch == '-') ch = 'm';
    if (ch == '+') ch = 'p';
  }
  return s;
}

}  // namespace

std::vector<CaseConfig> series_members(const CaseConfig& base) {
  // the member's base: the case without its series, copied once (a member copies no value list)
  CaseConfig plain = base;
  plain.series = {};
  plain.user_set.erase("series.key");
  plain.user_set.erase("series.values");
  const std::string& key = base.series.key;
  const std::string short_key = key.substr(key.find('.') + 1);
  std::unordered_set<std::string> seen;
  std::vector<CaseConfig> members;
  members.reserve(base.series.values.size());
  for (double v : base.series.values) {
    const std::string text = fmt::format("{}", v);
    if (!seen.insert(text).second) throw InputError(fmt::format("series.values: {} appears twice (members must differ)", text));
    const std::string name = fmt::format("{}_{}{}", base.name, short_key, value_tag(text));
    try {
      members.push_back(with_overrides(plain, {key + "=" + text, "case.name=\"" + name + "\""}));
    } catch (const InputError& e) {
      throw InputError(fmt::format("series.values: the member {} = {}: {}", key, text, e.what()));
    }
  }
  return members;
}

namespace {

std::string quoted(const std::string& s) { return config_detail::format_value(Value(s)); }

// The schedule as the case file writes it (loads back to the same stages).
std::string schedule_toml(const CaseConfig::Schedule& sch) {
  if (sch.empty()) return {};
  std::string out = "\n# The protocol: stages one after another from t = 0; a key set to a number is stepped to at the\n"
                    "# stage start, { ramp_to = v } ramps linearly to v over the stage.\n";
  for (const auto& st : sch.stages) {
    out += fmt::format("\n[[schedule.stage]]\nname = {}\nduration = {}\n", quoted(st.name), config_detail::format_value(Value(st.duration)));
    if (st.until_steady) out += "until = \"steady\"\n";
    for (const auto& set : st.settings) {
      const std::string v = config_detail::format_value(Value(set.value));
      out += set.ramp ? fmt::format("{} = {{ ramp_to = {} }}\n", set.key, v) : fmt::format("{} = {}\n", set.key, v);
    }
  }
  if (sch.stepwise.count > 0) {
    const auto& w = sch.stepwise;
    out += fmt::format("\n[schedule.stepwise]\nspeed = {}\ntravel = {}\npause = {}\ncount = {}\n",
                       config_detail::format_value(Value(w.speed)), config_detail::format_value(Value(w.travel)),
                       config_detail::format_value(Value(w.pause)), w.count);
  }
  return out;
}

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
  out += schedule_toml(c.schedule);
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
