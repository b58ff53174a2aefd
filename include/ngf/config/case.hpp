// Case files: strict TOML (unknown keys and keys a scene does not use are errors), typed keys
// with units and defaults, command-line overrides, and the resolved case text every run writes.
#pragma once
#include <map>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

namespace ngf {

using CaseValue = std::variant<double, long, bool, std::string, std::vector<double>>;

enum class KeyType { number, integer, boolean, string, list, number_or_auto };

// One key of the case schema.
struct KeyInfo {
  std::string key;        // dotted: "material.mu_s"
  KeyType type;
  CaseValue def;          // default ("auto" for number_or_auto keys computed by the scene)
  std::string unit;       // "" if dimensionless
  std::string doc;
  std::vector<std::string> scenes;   // scenes that use it; empty = all
  std::vector<std::string> choices;  // allowed strings; empty = any
  std::map<std::string, CaseValue> scene_defaults;  // per-scene default overriding `def`
};

const std::vector<KeyInfo>& case_schema();
const std::vector<std::string>& scene_names();

class Case {
 public:
  // Loads a TOML file; `overrides` are "key=value" strings (value in TOML syntax, or a bare word).
  static Case load_file(const std::string& path, const std::vector<std::string>& overrides = {});
  static Case from_string(const std::string& toml_text, const std::string& name,
                          const std::vector<std::string>& overrides = {});
  // The built-in default case (the annular Couette scene) with overrides.
  static Case builtin_default(const std::vector<std::string>& overrides = {});

  // A copy with one more override ("key=value").
  Case with(const std::string& kv) const {
    Case c = *this;
    c.apply_override(kv);
    return c;
  }

  const std::string& name() const { return name_; }
  const std::string& scene() const { return scene_; }

  double number(const std::string& key) const;
  long integer(const std::string& key) const;
  bool flag(const std::string& key) const;
  const std::string& str(const std::string& key) const;
  const std::vector<double>& list(const std::string& key) const;
  bool is_auto(const std::string& key) const;   // number_or_auto key left at "auto"
  bool user_set(const std::string& key) const;  // given in the file or by an override

  // Records the value a scene computed for an "auto" key (shown in the resolved case).
  void resolve(const std::string& key, double value);

  // The resolved case as TOML: every key the scene uses, with its value, unit and doc.
  std::string resolved_toml() const;
  // The case as a documented template: like resolved_toml, but "auto" keys stay "auto".
  std::string template_toml() const { return to_toml(false); }

 private:
  std::string to_toml(bool resolved) const;
  void set_from_toml(const void* table);  // toml::table*
  void apply_override(const std::string& kv);
  void finish();  // fills defaults, validates
  const KeyInfo& info(const std::string& key) const;
  const CaseValue& value(const std::string& key) const;

  std::string name_, scene_;
  std::map<std::string, CaseValue> values_;
  std::set<std::string> user_set_;
  std::map<std::string, double> resolved_;
};

}  // namespace ngf
