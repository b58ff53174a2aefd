// Shear-band diagnostics of the split-bottom cell: the paper's erf fit of a radial profile
// omega/omega0 = (A0/2) [erf((R_c - r)/delta) + 1], and the height where a vertical profile
// crosses a level (the dome height).
#pragma once
#include <vector>

namespace ngf {

struct ErfFit {
  double R_c = 0.0;     // band centre (m)
  double delta = 0.0;   // band width (m)
  double A0 = 0.0;      // amplitude (1)
  double rms = 0.0;     // RMS of the fit residual over the points (1)
  bool ok = false;      // converged to a well-posed minimum
  bool ill_conditioned = false;  // e.g. the band is not crossed by the profile (dome below), delta
                                 // or R_c outside the data range, singular normal equations
  int iterations = 0;
};

// Least-squares fit of (r_i, v_i), v = omega/omega0, by Levenberg-Marquardt from a first guess
// taken from the data (R_c where v crosses half its maximum, delta from the 25 %-75 % width,
// A0 = max v). Never throws on bad data: reports ok = false and/or ill_conditioned instead.
ErfFit fit_erf_band(const std::vector<double>& r, const std::vector<double>& v);

// The z where a profile v(z) (z increasing) first crosses `level` going up from the bottom, by
// linear interpolation; NaN if it does not cross.
double crossing_height(const std::vector<double>& z, const std::vector<double>& v, double level);

}  // namespace ngf
