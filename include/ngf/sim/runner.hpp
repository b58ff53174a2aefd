// The run loop: builds the scene, runs the mode (steady, transient, transient-to-steady),
// verifies the final state (own residual check, finite values, not collapsed to g = 0), and
// collects fields, diagnostics and the summary.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ngf/config/case.hpp"
#include "ngf/discretization/interpolation.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/solvers/ida_driver.hpp"

namespace ngf {

struct RunOutput {
  nlohmann::json summary;
  ResultData data;
  std::vector<double> y;     // final state vector
  bool converged = false;
  std::string state;         // steady | transient | arrested
};

// Runs a case (any scene). Throws InputError / SolverError.
RunOutput run_case(Case& c);
// The split-bottom cell (called by run_case).
RunOutput run_split_bottom(Case& c);

// Runs a case and writes DIR/<name>.h5, DIR/summary.json, DIR/<name>.resolved.toml.
RunOutput run_and_write(Case& c, const std::string& dir);

// After a failure: removes the results of an earlier run of case `name` in `dir` (result file,
// XDMF, resolved case, summary), so that nothing valid-looking remains, and records the failure
// in DIR/error.json. `name` may be empty when the case could not be loaded (then only the summary
// is removed).
void record_run_failure(const std::string& dir, const std::string& name, const std::string& kind,
                        const std::string& message);

// Scalar diagnostics of a state of a scene.
struct Diagnostics {
  double w_wall = 0;            // normalising velocity
  double wall_shear_stress = 0; // tau at the driving wall (Pa)
  double wall_stress_ratio = 0; // |tau| / max(P, P_min) at the driving wall
  double torque_per_height = 0; // annular: 2 pi R^2 tau (N m/m)
  double flow_rate = 0;         // int w dy (m^2/s) or int omega r dr (m^2/s)
  double max_g = 0;
};
Diagnostics diagnose(const SceneSetup& scene, const AntiPlaneModel& model, const std::vector<double>& y);

}  // namespace ngf
