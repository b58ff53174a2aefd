// Annular Couette flow (docs/model.md section 5): r in [R_i, R_o], the inner wall driven by a
// speed or a torque per unit height, the outer wall at rest, P = P_top uniform (no gravity), so
// that mu = mu_w (R_i/r)^2 and the material creeps beyond the yield radius.
#include <numbers>

#include "column_scene.hpp"
#include "factories.hpp"

namespace ngf {

namespace {

class Annular final : public detail::ColumnScene {
 public:
  explicit Annular(const CaseConfig& c) : ColumnScene(c, make_layout(c)) {}

 private:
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
