// Scalar diagnostics of a 1D state: wall stress, torque, flow rate, probes.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "ngf/sim/runner.hpp"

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

Diagnostics diagnose(const SceneSetup& scene, const AntiPlaneModel& model, const std::vector<double>& y) {
  Diagnostics d;
  const Axis& ax = model.axis();
  const int n = model.n();
  const bool axi = model.spec().geometry == Geometry::axisymmetric;
  d.wall_shear_stress = model.wall_shear_stress(y.data(), scene.drive_side);
  // the floored pressure: a driving wall may carry P = 0 (a top wall without confinement)
  d.wall_stress_ratio = std::abs(d.wall_shear_stress) / std::max(scene.P_drive_wall, model.spec().P_min);
  if (axi) {
    const double R = scene.drive_side == 0 ? ax.lo() : ax.hi();
    d.torque_per_height = 2.0 * std::numbers::pi * R * R * std::abs(d.wall_shear_stress);
  }
  for (int i = 0; i < n; ++i) {
    const double w = y[AntiPlaneModel::iw(i)];
    d.flow_rate += w * (axi ? ax.centres()[i] : 1.0) * ax.width(i);
    d.max_g = std::max(d.max_g, std::exp(y[AntiPlaneModel::iu(i)]));
  }
  // normalising velocity: the driving wall speed, else the largest speed in the layer
  const auto& s = model.spec();
  if (s.w_lo.kind == VelocityBC::velocity && s.w_lo.value != 0.0) d.w_wall = s.w_lo.value;
  else if (s.w_hi.kind == VelocityBC::velocity && s.w_hi.value != 0.0) d.w_wall = s.w_hi.value;
  else {
    for (int i = 0; i < n; ++i) {
      const double w = y[AntiPlaneModel::iw(i)];
      if (std::abs(w) > std::abs(d.w_wall)) d.w_wall = w;
    }
  }
  return d;
}

}  // namespace ngf
