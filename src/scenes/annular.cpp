// Annular Couette flow (docs/model.md section 5): r in [R_i, R_o], the inner wall driven by a
// speed or a torque per unit height, the outer wall at rest, P = P_top uniform (no gravity), so
// that mu = mu_w (R_i/r)^2 and the material creeps beyond the yield radius.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "column_scene.hpp"
#include "factories.hpp"

namespace ngf {

namespace {

class Annular final : public detail::ColumnScene {
 public:
  explicit Annular(const CaseConfig& c) : ColumnScene(c, make_layout(c)) {}

 private:
  // A torque T per unit height fixes the stress ratio T / (2 pi R_i^2 P) at the inner wall, its
  // largest (mu falls as (R_i/r)^2).
  std::string onset_reason(const SceneGrid& sg) const override {
    if (c_.drive.kind != DriveKind::torque) return ColumnScene::onset_reason(sg);
    const double Ri = c_.geometry.R_i;
    const double P = c_.pressure.floor == PressureFloor::full ? std::max(c_.pressure.P_top, c_.pressure.P_min)
                                                              : c_.pressure.P_top;
    const double ratio = std::abs(c_.drive.inner_torque) / (2.0 * std::numbers::pi * Ri * Ri * P);
    return wall_drive_reason(sg, "the inner wall stress ratio |drive.inner_torque| / (2 pi R_i^2 P)", ratio,
                             "|drive.inner_torque|", c_.drive.inner_torque, "N m/m",
                             [](CaseConfig& c, double k) { c.drive.inner_torque *= k; });
  }

  std::string onset_parameter() const override { return c_.drive.kind == DriveKind::torque ? "drive.inner_torque" : ""; }

  static detail::ColumnLayout make_layout(const CaseConfig& c) {
    detail::ColumnLayout l;
    l.geometry = Geometry::axisymmetric;
    l.lo = c.geometry.R_i;
    l.hi = c.geometry.R_o;
    l.w_hi = {VelocityBC::velocity, 0.0};
    const double Ri = c.geometry.R_i;
    l.w_lo = c.drive.kind == DriveKind::speed
                 ? VelocityBC{VelocityBC::velocity, c.drive.inner_speed}
                 : VelocityBC{VelocityBC::traction, c.drive.inner_torque / (2.0 * std::numbers::pi * Ri * Ri)};
    l.drive_side = 0;
    return l;
  }
};

}  // namespace

std::unique_ptr<Scene> make_annular(const CaseConfig& c) { return std::make_unique<Annular>(c); }

}  // namespace ngf
