// The part shared by the 1D scenes (planar shear, annular Couette, inclined chute): one column of
// cells between two walls, the local-rheology estimate with non-local creep, and the wall
// diagnostics. A 1D scene says only what differs: axis, pressure, body force and walls.
// Internal to scenes/.
#pragma once
#include <string>
#include <vector>

#include "ngf/scenes/local_limit.hpp"
#include "ngf/scenes/scene.hpp"

namespace ngf::detail {

// The walls and loads of a 1D scene, independent of the grid. A scene sets the geometry, the
// domain, the velocity conditions and the loads; ColumnScene fills in the rest from the case.
struct ColumnLayout {
  Geometry geometry = Geometry::planar;
  double lo = 0.0, hi = 1.0;     // domain (m)
  VelocityBC w_lo, w_hi;
  std::string coordinate;        // "y" or "r"
  std::string w_name, w_unit;    // "v_x" m/s or "omega" rad/s
  FluidityBC g_lo, g_hi;         // from fluidity.bc_lo/hi
  double G_n = 0.0;              // gravity loading P (normal to the layer; 0: none) (m/s^2)
  double body_force = 0.0;       // momentum source per volume (N/m^3)
  int drive_side = 1;            // wall whose traction/torque is reported (0 low, 1 high)
};

// The fluidity condition of a wall from its case keys.
inline FluidityBC fluidity_bc(FluidityBCKind kind, double value) {
  return kind == FluidityBCKind::value ? FluidityBC{FluidityBC::dirichlet, value} : FluidityBC{};
}

class ColumnScene : public Scene {
 public:
  GridSize grid() const override { return {c_.grid.n, 0}; }
  std::optional<GridSize> coarser(const GridSize& g) const override;
  using Scene::discretize;
  SceneGrid discretize(const GridSize& g, Form form) const override;
  std::string w_name() const override { return layout_.w_name; }
  std::string w_unit() const override { return layout_.w_unit; }
  double w_wall(const AntiPlaneModel& m, const std::vector<double>& y) const override;
  std::vector<NamedScalar> series_scalars(const AntiPlaneModel& m, const double* y) const override;
  void report(const AntiPlaneModel& m, const std::vector<double>& y, const ReportContext& ctx,
              nlohmann::json& summary, ResultData& data) const override;
  std::string no_flow_advice(const std::string& fallback) const override;
  std::string describe() const override;

 protected:
  ColumnScene(CaseConfig c, ColumnLayout layout);
  // Scene-specific lines of `ngf describe` (a chute's H_stop).
  virtual std::string describe_extra() const { return {}; }
  // Scene-specific reason for no flowing state (chute: tan(theta) <= mu_s, H < H_stop).
  virtual std::string onset_reason() const { return {}; }

  const ColumnLayout& layout() const { return layout_; }
  double P_drive_wall() const;   // pressure at the reported wall (Pa)

 private:
  struct WallScalars {
    double w_wall = 0, tau = 0, ratio = 0, torque = 0, flow_rate = 0, max_g = 0;
  };
  WallScalars wall_scalars(const AntiPlaneModel& m, const double* y) const;
  std::vector<double> probes() const;  // positions (m)

  ColumnLayout layout_;
};

}  // namespace ngf::detail

