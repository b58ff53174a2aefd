// Private to src/config: the case schema (one entry per key, bound to its field of CaseConfig),
// the enum spellings, and the checks run at load. config.hpp is the public face.
#pragma once
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "ngf/config/config.hpp"

namespace ngf::config_detail {

// A value as a case file spells it; "auto" is the string "auto".
using Value = std::variant<double, long, bool, std::string, std::vector<double>>;

enum class Type { number, integer, boolean, string, list, number_or_auto };

// How a key reaches its field: `set` takes a value of the key's type (a choice already checked;
// "auto" leaves a number untouched, the resolution fills it later) and throws std::out_of_range
// for an integer its field cannot hold; `get` gives the field back ("auto" for an unset initial.g).
struct Binding {
  std::function<void(CaseConfig&, const Value&)> set;
  std::function<Value(const CaseConfig&)> get;
};

struct Entry {
  std::string key;  // dotted: "material.mu_s"
  Type type;
  Value def;        // "auto" for number_or_auto keys resolved at load or by the scene
  std::string unit, doc;
  std::vector<std::string> scenes;   // scenes that use it; empty = all
  std::vector<std::string> choices;  // allowed strings; empty = any
  std::map<std::string, Value> scene_defaults;
  Binding bind;
};

const std::vector<Entry>& schema();
const Entry* find_entry(const std::string& key);  // nullptr for an unknown key
bool applies(const Entry& e, SceneKind s);
const Value& default_for(const Entry& e, SceneKind s);
bool is_numeric(Type t);  // number, integer or number_or_auto: what a series can sweep

// Spellings of the enums in case files, in the order the schema lists the choices.
template <class E>
using Names = std::vector<std::pair<E, std::string>>;
const Names<SceneKind>& scene_names();
const Names<Mode>& mode_names();
const Names<Form>& form_names();
const Names<DriveKind>& drive_names();
const Names<InitialKind>& initial_names();
const Names<SteadyMethod>& steady_method_names();
const Names<ReducedStart>& reduced_start_names();
const Names<SplitProfile>& split_profile_names();
const Names<PressureFloor>& pressure_floor_names();
const Names<FluidityBCKind>& fluidity_bc_names();
const Names<Cluster>& cluster_names();  // without Cluster::interior, which only split_bottom derives

template <class E>
const std::string& name_of(const Names<E>& names, E e) {
  for (const auto& [v, s] : names)
    if (v == e) return s;
  return names.front().second;  // unreachable: every enumerator has a name
}

// Values in the case-file syntax: numbers shortest round-trip, strings quoted and escaped.
std::string format_value(const Value& v);

// Fills the "auto" keys that the configuration alone decides (auto_keys).
void resolve_auto(CaseConfig& c);
// Every value, range and cross-key rule; throws InputError naming the key and the value.
void validate(const CaseConfig& c);

}  // namespace ngf::config_detail
