// The short text form of a run summary printed by `ngf run`.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

namespace ngf {
std::string summary_text(const nlohmann::json& summary);
}
