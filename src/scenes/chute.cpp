// The inclined chute (docs/model.md section 5): y in [0, H] normal to a rough base tilted by
// theta; the base at rest with g = 0 (the default fluidity condition there), the free surface
// traction-free with zero fluidity flux; body force phi drho G sin(theta) and
// P = P_top + phi drho G cos(theta) (H - y). With P_top = 0 and g = 0 at the base, g = 0 loses
// stability at H_stop = (pi/2) A d / sqrt(tan(theta) - mu_s).
#include <cmath>
#include <fmt/core.h>
#include <numbers>
#include <optional>

#include "column_scene.hpp"
#include "factories.hpp"

namespace ngf {

namespace {

class Chute final : public detail::ColumnScene {
 public:
  explicit Chute(const CaseConfig& c) : ColumnScene(c, make_layout(c)) {}

 private:
  double tan_theta() const { return std::tan(c_.geometry.theta_deg * std::numbers::pi / 180.0); }
  bool h_stop_applies() const {
    // g = 0 at the base, zero flux at the free surface (the mode sin(pi y / (2H))); with the full
    // floor tau/max(P, P_min) falls below tan(theta) within P_min of the surface
    return c_.pressure.P_top == 0.0 && layout().g_lo.kind == FluidityBC::dirichlet && layout().g_lo.value == 0.0 &&
           layout().g_hi.kind == FluidityBC::zero_flux &&
           (c_.pressure.floor == PressureFloor::inertial || c_.pressure.P_min == 0.0);
  }
  double h_stop() const {
    const Material& m = c_.material;
    return 0.5 * std::numbers::pi * m.A * m.d / std::sqrt(tan_theta() - m.mu_s);
  }

  std::string onset_parameter() const override { return "geometry.H"; }
  // H_stop = (pi/2) A d / sqrt(tan(theta) - mu_s), and the critical tilt and mu_s of the layer,
  // tan(theta_c) = mu_s + (pi A d / (2 H))^2, where the formula holds (P_top = 0, g = 0 at the base).
  std::optional<double> onset_closed_form(const std::string& parameter) const override {
    if (!h_stop_applies()) return std::nullopt;
    const Material& m = c_.material;
    if (parameter == "geometry.H") return tan_theta() > m.mu_s ? std::optional<double>(h_stop()) : std::nullopt;
    if (parameter == "geometry.theta_deg") {
      const double k = 0.5 * std::numbers::pi * m.A * m.d / c_.geometry.H;
      return std::atan(m.mu_s + k * k) * 180.0 / std::numbers::pi;
    }
    if (parameter == "material.mu_s") {
      const double k = 0.5 * std::numbers::pi * m.A * m.d / c_.geometry.H;
      return tan_theta() - k * k;
    }
    return std::nullopt;
  }

  // tan(theta) <= mu_s, or H below the discrete onset of this grid (against the continuous H_stop
  // where its formula holds).
  std::string onset_reason(const SceneGrid& /*sg*/) const override {
    const Material& m = c_.material;
    if (tan_theta() <= m.mu_s)
      return fmt::format("tan(theta) = {:.4g} <= mu_s = {:.4g}: the stress ratio stays below yield in a layer of any "
                         "thickness, g = 0 is the only steady state; tilt the chute beyond atan(mu_s) = {:.4g} deg",
                         tan_theta(), m.mu_s, std::atan(m.mu_s) * 180.0 / std::numbers::pi);
    const double H = c_.geometry.H;
    const std::optional<double> k = onset_factor([](CaseConfig& c, double f) { c.geometry.H *= f; });
    const std::string onset = k ? fmt::format("on this grid ({} cells) the onset of flow is at H = {:.6g} m", grid().nx, *k * H)
                                : std::string("no onset of flow found on this grid");
    if (!h_stop_applies())
      return fmt::format("H = {:.6g} m is below the onset of flow: {} (H_stop has no closed form {}); g = 0 "
                         "is the only steady state; a thicker layer or a steeper chute flows",
                         H, onset, c_.pressure.P_top > 0.0 ? "with P_top > 0" : "with pressure.floor = \"full\"");
    if (H < h_stop())
      return fmt::format("H = {:.6g} m is below H_stop = (pi/2) A d / sqrt(tan(theta) - mu_s) = {:.6g} m ({}): the "
                         "layer arrests, g = 0 is the only steady state; a thicker layer or a steeper chute flows",
                         H, h_stop(), onset);
    return fmt::format("{} (the continuous H_stop = (pi/2) A d / sqrt(tan(theta) - mu_s) = {:.6g} m); H = {:.6g} m "
                       "(H/H_stop - 1 = {:.3g}) is within the discretisation error of onset: g = 0 is the only steady "
                       "state on this grid; refine the grid (the discrete onset moves as h^2) or thicken the layer",
                       onset, h_stop(), H, H / h_stop() - 1.0);
  }

  std::string describe_extra() const override {
    if (c_.pressure.P_top > 0.0)
      return "# H_stop: the formula (pi/2) A d / sqrt(tan(theta) - mu_s) holds for P_top = 0 only "
             "(with a top load mu = tau/P is below tan(theta) near the surface)\n";
    if (!h_stop_applies())
      return "# H_stop: the formula (pi/2) A d / sqrt(tan(theta) - mu_s) does not hold with pressure.floor = \"full\" "
             "(mu = tau/max(P, P_min) is below tan(theta) within P_min of the surface); ngf onset computes it\n";
    if (tan_theta() > c_.material.mu_s)
      return fmt::format("# H_stop = (pi/2) A d / sqrt(tan(theta) - mu_s) = {:.6g} m (with g = 0 at the base)\n", h_stop());
    return "# tan(theta) <= mu_s: no flow at any thickness\n";
  }

  static detail::ColumnLayout make_layout(const CaseConfig& c) {
    const Material& m = c.material;
    const double theta = c.geometry.theta_deg * std::numbers::pi / 180.0;
    detail::ColumnLayout l;
    l.geometry = Geometry::planar;
    l.lo = 0.0;
    l.hi = c.geometry.H;
    l.G_n = c.G * std::cos(theta);
    l.body_force = m.phi * m.drho * c.G * std::sin(theta);
    l.w_lo = {VelocityBC::velocity, 0.0};
    l.w_hi = {VelocityBC::free, 0.0};
    l.drive_side = 0;
    return l;
  }
};

}  // namespace

std::unique_ptr<Scene> make_chute(const CaseConfig& c) { return std::make_unique<Chute>(c); }

}  // namespace ngf
