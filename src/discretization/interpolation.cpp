// Interpolation of cell-centred fields (see include/ngf/discretization/interpolation.hpp).
#include "ngf/discretization/interpolation.hpp"

#include <algorithm>

namespace ngf {

double interpolate(const std::vector<double>& x, const std::vector<double>& f, double xq, bool extrapolate) {
  if (!extrapolate && xq <= x.front()) return f.front();
  if (!extrapolate && xq >= x.back()) return f.back();
  const auto it = std::upper_bound(x.begin(), x.end(), xq);
  const std::size_t j = std::clamp<std::size_t>(static_cast<std::size_t>(it - x.begin()), 1, x.size() - 1);
  const double t = (xq - x[j - 1]) / (x[j] - x[j - 1]);
  return (1.0 - t) * f[j - 1] + t * f[j];
}

double bilinear(const std::vector<double>& xc, const std::vector<double>& yc, const std::vector<double>& f,
                double x, double y, bool extrapolate) {
  // interpolate the two rows around y at x, then between them (only those rows are touched)
  const int nx = static_cast<int>(xc.size()), ny = static_cast<int>(yc.size());
  auto row_at = [&](int j) {
    const std::vector<double> row(f.begin() + static_cast<long>(j) * nx, f.begin() + static_cast<long>(j + 1) * nx);
    return interpolate(xc, row, x, extrapolate);
  };
  if (ny == 1) return row_at(0);
  int j = static_cast<int>(std::upper_bound(yc.begin(), yc.end(), y) - yc.begin());
  j = std::clamp(j, 1, ny - 1);
  const std::vector<double> ys{yc[j - 1], yc[j]}, vs{row_at(j - 1), row_at(j)};
  return interpolate(ys, vs, y, extrapolate);
}

}  // namespace ngf
