// Scene recipes: from a case, build the grid, pressure, body force, boundary conditions, scales
// and initial state of one of the 1D scenes (planar shear, annular Couette, inclined chute).
#pragma once
#include <string>
#include <vector>

#include "ngf/config/case.hpp"
#include "ngf/model/antiplane_model.hpp"

namespace ngf {

struct SceneSetup {
  std::string scene;          // planar_shear | annular | chute
  ModelSpec spec;            // a 1D grid: no y axis, one boundary face at each end
  std::string coordinate;     // "y" or "r"
  std::string w_name, w_unit; // "v_x" m/s or "omega" rad/s
  int drive_side = 1;         // wall whose traction/torque is reported (0 low, 1 high)
  double P_drive_wall = 0.0;  // pressure at that wall (Pa)
  double w_wall_nominal = 1;  // velocity scale known before the solve
  double g_nominal = 1;       // fluidity scale of the drive (1/s)
  std::vector<double> y0;     // initial state (guess for a steady solve)
  // The scene's estimate (initial.kind = "estimate"): local solution with non-local creep,
  // velocities consistent with it. Equal to y0 unless initial.kind = "uniform".
  std::vector<double> y_estimate;
  std::string initial_desc;   // what y0 is, for the solve path ("uniform g = 1e-12 1/s")
  std::vector<double> probes; // probe positions (m)
};

// The material of a case (preset filled in, values validated; "auto" keys resolved in the case).
Material scene_material(Case& c);

// Builds the scene and records computed "auto" values in the case (for the resolved case).
SceneSetup build_scene(Case& c);

// Local (A = 0) solution of a 1D scene: the stress profile follows from momentum balance, the
// shear rate from the inverted local rheology, the velocity from integrating it from the fixed
// wall; for a speed-driven wall the wall stress is found by bisection to match the wall speed.
struct LocalSolution {
  std::vector<double> w, g, mu, gdot;
  double wall_flux = 0.0;  // a tau at the high end (1 or r^2 times tau_xy)
};
LocalSolution local_solution(const ModelSpec& spec);

}  // namespace ngf
