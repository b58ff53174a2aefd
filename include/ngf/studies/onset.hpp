// `ngf onset`: the onset of flow as a computed quantity (docs/model.md section 6). Where the case
// fixes the stress ratio, the no-flow state g = 0 loses stability where the leading eigenvalue
// lambda of A^2 d^2 lap + (mu - mu_s) (the fluidity equation linearised about g = 0, with the
// scene's fluidity conditions, on the stress field that momentum balance fixes) crosses zero.
// The study reports lambda and its mode at the case, and the critical value of a load parameter
// (the scene's, or onset.parameter) found by root finding on lambda, on the case's grid and on
// the grid of half the cells (a Richardson value and error estimate), with the closed form where
// the scene has one.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "ngf/config/config.hpp"

namespace ngf {

struct OnsetReport {
  nlohmann::ordered_json json;  // the full report (written as DIR/onset.json)
  std::string text;             // a short table for the terminal
};

// Runs the analysis. Throws InputError where the onset is not defined for the case (a velocity-
// driven scene) or the parameter or bracket is unusable (no sign change in a given bracket).
OnsetReport run_onset(const CaseConfig& c);

// Runs it and writes DIR/onset.json and DIR/onset.h5 (the mode, its log and mu per cell, for
// scripts/plot_onset.py).
OnsetReport run_onset_and_write(const CaseConfig& c, const std::string& dir);

}  // namespace ngf
