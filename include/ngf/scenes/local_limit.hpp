// Local (A = 0) solution of a 1D scene: in 1D anti-plane flow momentum balance fixes the stress
// profile up to one constant, the shear rate follows from the inverted local rheology and the
// velocity from integrating it from the fixed wall; for a speed-driven wall the wall stress is
// found by bisection to match the wall speed.
#pragma once
#include <vector>

#include "ngf/model/antiplane_model.hpp"

namespace ngf {

struct LocalSolution {
  std::vector<double> w, g, mu, gdot;
  double wall_flux = 0.0;  // a tau at the high end (1 or r^2 times tau_xy)
};
// `spec` must describe one column of cells (no y axis).
LocalSolution local_solution(const ModelSpec& spec);

}  // namespace ngf
