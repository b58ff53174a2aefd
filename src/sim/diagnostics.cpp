// Scalar diagnostics of a 1D state: wall stress, torque, flow rate, probes.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "ngf/sim/runner.hpp"

namespace ngf {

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
