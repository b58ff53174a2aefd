// Planar shear (docs/model.md section 5): y in [0, L], the wall y = 0 at rest, the wall y = L
// driven by a speed or a shear stress; P = P_top, plus the weight phi drho G (L - y) of the layer
// with pressure.gravity (a creeping zone below the sheared layer).
#include "column_scene.hpp"
#include "factories.hpp"

namespace ngf {

namespace {

class PlanarShear final : public detail::ColumnScene {
 public:
  explicit PlanarShear(const CaseConfig& c) : ColumnScene(c, make_layout(c)) {}

 private:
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
