// Planar shear (docs/model.md section 5): y in [0, L], the wall y = 0 at rest, the wall y = L
// driven by a speed or a shear stress; P = P_top, plus the weight phi drho G (L - y) of the layer
// with pressure.gravity (a creeping zone below the sheared layer).
#include <algorithm>
#include <cmath>

#include "column_scene.hpp"
#include "factories.hpp"

namespace ngf {

namespace {

class PlanarShear final : public detail::ColumnScene {
 public:
  explicit PlanarShear(const CaseConfig& c) : ColumnScene(c, make_layout(c)) {}

 private:
  // A stress drive fixes the stress ratio |wall_stress| / P at the driving wall (its largest).
  // the pressure of the stress ratio at the driving wall (floored under pressure.floor = full)
  double P_ratio() const {
    const double P = P_drive_wall();
    return c_.pressure.floor == PressureFloor::full ? std::max(P, c_.pressure.P_min) : P;
  }
  std::string onset_reason(const SceneGrid& sg) const override {
    const double P = P_ratio();
    if (c_.drive.kind != DriveKind::stress || !(P > 0.0)) return ColumnScene::onset_reason(sg);
    return wall_drive_reason(sg, "the wall stress ratio |drive.wall_stress| / P", std::abs(c_.drive.wall_stress) / P,
                             "|drive.wall_stress|", c_.drive.wall_stress, "Pa",
                             [](CaseConfig& c, double k) { c.drive.wall_stress *= k; });
  }

  std::string onset_parameter() const override { return c_.drive.kind == DriveKind::stress ? "drive.wall_stress" : ""; }
  // Without gravity and with zero fluidity flux at both walls mu = |wall_stress| / P_top is uniform
  // (P_top floored at P_min under the full floor) and the leading mode is uniform too
  // (lambda = mu - mu_s, exactly on any grid): onset at mu_s P_top.
  std::optional<double> onset_closed_form(const std::string& parameter) const override {
    if (parameter != "drive.wall_stress" || c_.drive.kind != DriveKind::stress || c_.pressure.gravity ||
        layout().g_lo.kind != FluidityBC::zero_flux || layout().g_hi.kind != FluidityBC::zero_flux)
      return std::nullopt;
    return std::copysign(c_.material.mu_s * P_ratio(), c_.drive.wall_stress);
  }

  static detail::ColumnLayout make_layout(const CaseConfig& c) {
    detail::ColumnLayout l;
    l.geometry = Geometry::planar;
    l.lo = 0.0;
    l.hi = c.geometry.L;
    l.w_lo = {VelocityBC::velocity, 0.0};
    l.w_hi = c.drive.kind == DriveKind::speed ? VelocityBC{VelocityBC::velocity, c.drive.wall_speed}
                                              : VelocityBC{VelocityBC::traction, c.drive.wall_stress};
    l.G_n = c.pressure.gravity ? c.G : 0.0;
    l.drive_side = 1;
    return l;
  }
};

}  // namespace

std::unique_ptr<Scene> make_planar_shear(const CaseConfig& c) { return std::make_unique<PlanarShear>(c); }

}  // namespace ngf
