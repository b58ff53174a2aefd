// The split-bottom shear cell (model.md section 5): r in [R_shaft, R_out], z in [0, H] up from
// the bottom plate. Shaft and disk r < R_S rotate at omega0 (the bottom speed falls linearly over
// the split width), the ring beyond R_S and the outer wall are still; the top is traction-free
// (free surface, or a top plate carrying P_top without shear traction); zero fluidity flux on
// every boundary. P = P_top + phi drho G (H - z).
#pragma once
#include <string>
#include <vector>

#include "ngf/config/case.hpp"
#include "ngf/model/antiplane_model.hpp"

namespace ngf {

struct SplitBottomSetup {
  ModelSpec spec;
  double R_S = 0, R_shaft = 0, R_out = 0, H = 0, split_width = 0, omega0 = 0, P_top = 0;
  double g_nominal = 1;        // fluidity scale of the drive (1/s)
  std::vector<double> y0;      // first guess / initial state
  std::vector<double> y_estimate;  // the built-in guess (initial.kind = "estimate"); = y0 unless "uniform"
  std::string initial_desc;    // what y0 is, for the solve path
  std::vector<double> probes;  // pairs (r/R_S, z/H)
};

// Builds the scene; records computed "auto" values in the case.
SplitBottomSetup build_split_bottom(Case& c);

// Mean of the bottom speed profile (omega0 inside, a linear or smooth (C1) fall over the split,
// 0 outside) over [a, b]: the prescribed speed of a bottom face.
double bottom_speed(double a, double b, double R_S, double width, double omega0, bool smooth = false);

}  // namespace ngf
