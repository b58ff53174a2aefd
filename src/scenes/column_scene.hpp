// The part shared by the 1D scenes (planar shear, annular Couette, inclined chute): one column of
// cells between two walls, the local-rheology estimate with non-local creep, and the wall
// diagnostics. A 1D scene says only what differs: axis, pressure, body force and walls.
// Internal to scenes/.
#pragma once
#include <functional>
#include <optional>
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
  SceneGrid specify(const GridSize& g, Form form) const override;
  void set_loads(ModelSpec& s) const override;
  void add_first_guess(SceneGrid& s) const override;
  std::string w_name() const override { return layout_.w_name; }
  std::string w_unit() const override { return layout_.w_unit; }
  double w_wall(const AntiPlaneModel& m, const std::vector<double>& y) const override;
  double drive_velocity(const AntiPlaneModel& m, const double* y) const override;
  std::vector<NamedScalar> series_scalars(const AntiPlaneModel& m, const double* y) const override;
  void report(const AntiPlaneModel& m, const std::vector<double>& y, const ReportContext& ctx,
              nlohmann::json& summary, ResultData& data) const override;
  std::string no_flow_advice(const std::string& fallback) const override;
  std::string describe() const override;
  OnsetAnalysis onset_analysis(const GridSize& g) const override;

 protected:
  ColumnScene(CaseConfig c, ColumnLayout layout);
  // Scene-specific lines of `ngf describe` (a chute's H_stop).
  virtual std::string describe_extra() const { return {}; }
  // The case fixes the stress ratio: no velocity wall moves, so mu follows from momentum balance
  // alone, whatever g is; and g = 0 is a steady state (no prescribed g > 0). Then the linear
  // stability of g = 0 (model/linear_stability.hpp) tells before any solve whether it flows.
  bool stress_fixed() const;
  // The leading eigenvalue of the linearised fluidity equation about g = 0 on grid g (as
  // SceneGrid::onset_lambda, 0 within its round-off bound), without the first guess.
  double onset_lambda(const GridSize& g) const;
  // Why a stress-fixed scene has no flowing steady state on grid `sg` (its onset_lambda <= 0), in
  // terms of what sets its stress ratio (chute: H against the discrete and continuous H_stop;
  // planar shear and annulus: the wall stress ratio of the drive). The default names the largest
  // stress ratio.
  virtual std::string onset_reason(const SceneGrid& sg) const;
  // The factor k >= 1 by which `scale` (applied to a copy of the case) must multiply the drive
  // for g = 0 to lose stability on the case's grid (bisection; nullopt if none below 2^30).
  std::optional<double> onset_factor(const std::function<void(CaseConfig&, double)>& scale) const;
  // onset_reason of a scene driven by a stress at a wall: `ratio_name` (its value `ratio`) against
  // mu_s, and the drive (`drive_name` = `drive` `unit`) that flows on this grid.
  std::string wall_drive_reason(const SceneGrid& sg, const std::string& ratio_name, double ratio,
                                const std::string& drive_name, double drive, const std::string& unit,
                                const std::function<void(CaseConfig&, double)>& scale) const;

  const ColumnLayout& layout() const { return layout_; }
  double P_drive_wall() const;   // pressure at the reported wall (Pa)

 private:
  struct WallScalars {
    double w_wall = 0, tau = 0, ratio = 0, torque = 0, flow_rate = 0, max_g = 0;
  };
  WallScalars wall_scalars(const AntiPlaneModel& m, const double* y) const;
  std::vector<double> probes() const;  // positions (m)
  // onset_lambda of `out`, and above the onset the first guess from the leading mode where it is
  // the better start.
  void onset_start(SceneGrid& out, const AntiPlaneModel& model, const LocalSolution& loc, Form form) const;

  ColumnLayout layout_;
};

}  // namespace ngf::detail

