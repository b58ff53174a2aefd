// Interpolation of cell-centred fields (see include/ngf/discretization/interpolation.hpp).
#include "ngf/discretization/interpolation.hpp"

#include <algorithm>

namespace ngf {

namespace {

// interpolate() on n centres x and values f, read in place: bilinear() reads rows of a field
// without copying them (prolong calls it for every cell of a fine grid).
double interpolate_n(const double* x, const double* f, std::size_t n, double xq, bool extrapolate) {
  if (!extrapolate && xq <= x[0]) return f[0];
  if (!extrapolate && xq >= x[n - 1]) return f[n - 1];
  const double* it = std::upper_bound(x, x + n, xq);
  const std::size_t j = std::clamp<std::size_t>(static_cast<std::size_t>(it - x), 1, n - 1);
  const double t = (xq - x[j - 1]) / (x[j] - x[j - 1]);
  return (1.0 - t) * f[j - 1] + t * f[j];
}

// The first of the 4 centres about xq (of n >= 4) and their Lagrange weights.
std::size_t lagrange4(const double* x, std::size_t n, double xq, double w[4]) {
  const std::size_t j = static_cast<std::size_t>(std::upper_bound(x, x + n, xq) - x);  // x[j-1] <= xq < x[j]
  const std::size_t lo = std::min(n - 4, j < 2 ? 0 : j - 2);
  for (int a = 0; a < 4; ++a) {
    w[a] = 1.0;
    for (int b = 0; b < 4; ++b)
      if (a != b) w[a] *= (xq - x[lo + b]) / (x[lo + a] - x[lo + b]);
  }
  return lo;
}

}  // namespace

double bicubic(const std::vector<double>& xc, const std::vector<double>& yc, const std::vector<double>& f, double x,
               double y) {
  const std::size_t nx = xc.size(), ny = yc.size();
  if (nx < 4 || ny < 4 || !(x >= xc.front() && x <= xc.back() && y >= yc.front() && y <= yc.back()))
    return bilinear(xc, yc, f, x, y, false);
  double wx[4], wy[4];
  const std::size_t i0 = lagrange4(xc.data(), nx, x, wx), j0 = lagrange4(yc.data(), ny, y, wy);
  double v = 0.0;
  for (int b = 0; b < 4; ++b)
    for (int a = 0; a < 4; ++a) v += wx[a] * wy[b] * f[(j0 + b) * nx + i0 + a];
  return v;
}

double interpolate(const std::vector<double>& x, const std::vector<double>& f, double xq, bool extrapolate) {
  return interpolate_n(x.data(), f.data(), x.size(), xq, extrapolate);
}

double bilinear(const std::vector<double>& xc, const std::vector<double>& yc, const std::vector<double>& f,
                double x, double y, bool extrapolate) {
  // interpolate the two rows around y at x, then between them (only those rows are touched)
  const std::size_t nx = xc.size(), ny = yc.size();
  auto row_at = [&](std::size_t j) { return interpolate_n(xc.data(), f.data() + j * nx, nx, x, extrapolate); };
  if (ny == 1) return row_at(0);
  std::size_t j = static_cast<std::size_t>(std::upper_bound(yc.begin(), yc.end(), y) - yc.begin());
  j = std::clamp<std::size_t>(j, 1, ny - 1);
  const double ys[2] = {yc[j - 1], yc[j]}, vs[2] = {row_at(j - 1), row_at(j)};
  return interpolate_n(ys, vs, 2, y, extrapolate);
}

}  // namespace ngf
