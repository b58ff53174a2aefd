// Scalar diagnostics of a 1D state: wall stress, torque, flow rate, probes.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "ngf/sim/runner.hpp"

namespace ngf {

Diagnostics diagnose(const SceneSetup& scene, const AntiPlaneModel& model, const std::vector<double>& y) {
  Diagnostics d;
  const Axis& ax = model.x_axis();
  const int n = model.nx();
  const bool axi = model.spec().geometry == Geometry::axisymmetric;
  d.wall_shear_stress = model.boundary_shear_stress(y.data(), scene.drive_side == 0 ? Boundary::x_lo : Boundary::x_hi, 0);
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
  const VelocityBC &w_lo = model.spec().w_bc.x_lo[0], &w_hi = model.spec().w_bc.x_hi[0];
  if (w_lo.kind == VelocityBC::velocity && w_lo.value != 0.0) d.w_wall = w_lo.value;
  else if (w_hi.kind == VelocityBC::velocity && w_hi.value != 0.0) d.w_wall = w_hi.value;
  else {
    for (int i = 0; i < n; ++i) {
      const double w = y[AntiPlaneModel::iw(i)];
      if (std::abs(w) > std::abs(d.w_wall)) d.w_wall = w;
    }
  }
  return d;
}

}  // namespace ngf
