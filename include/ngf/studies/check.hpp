// `ngf check`: for one case, (1) the steady limit of the dynamic form reached by IDA from the
// case's initial state (transient-to-steady with KINSOL polish), (2) the direct KINSOL steady
// solve of the dynamic form, (3) the KINSOL solve of the reduced xi(mu) form, and optionally
// (4) a stability check (IDA restarted from the steady state, perturbed, must return to it).
// Compares 1 with 2 (a numerical pass/fail tied to the solver tolerances) and 1/2 with 3 (the
// physics of the linearisation: thresholds from the case's [check] section).
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "ngf/config/config.hpp"

namespace ngf {

struct CheckReport {
  nlohmann::ordered_json json;  // the full report (written as DIR/check.json)
  std::string text;             // a short table for the terminal
  bool passed = false;          // every assertion of the report holds
};

// Runs the check. Throws InputError for bad input; solver failures of a stage are reported in the
// JSON (stage failed) and make the check fail.
CheckReport run_check(const CaseConfig& c);

// Runs the check and writes DIR/check.json, DIR/check_fields.h5 (the three solutions' w and g and
// the validity field on the grid, for scripts/plot_check.py).
CheckReport run_check_and_write(const CaseConfig& c, const std::string& dir);

}  // namespace ngf
