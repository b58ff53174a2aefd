// The anti-plane NGF system on a 1D cell-centred grid: velocity w (algebraic, quasi-static
// momentum balance) and fluidity g (differential, Ginzburg-Landau form, or the steady reduced
// form). The fluidity unknown is u = ln g: g > 0 holds by construction, the fluidity residual is
// scaled by g (it reads as a relative rate), and Newton stays robust while g spans many decades.
#pragma once
#include <vector>

#include "ngf/mesh/grid.hpp"
#include "ngf/model/cell_pair_system.hpp"
#include "ngf/physics/rheology.hpp"

namespace ngf {

// Velocity boundary condition. `traction` is the shear traction the wall applies to the
// material in the +w direction (Pa); `free` is traction-free.
struct VelocityBC {
  enum Kind { velocity, traction, free } kind = velocity;
  double value = 0.0;  // wall velocity (w units) or traction (Pa)
};

// Fluidity boundary condition: zero flux, or a prescribed value (g = value, 1/s; 0 for a
// rough base that stops fluidity).
struct FluidityBC {
  enum Kind { zero_flux, dirichlet } kind = zero_flux;
  double value = 0.0;
};

struct AntiPlaneSpec {
  Geometry geometry = Geometry::planar;
  AxisSpec axis;
  Material material;
  Form form = Form::dynamic;
  std::vector<double> P;           // pressure at cell centres, unfloored (Pa)
  double P_min = 0.0;              // pressure floor; enters I (and so g_loc) only (Pa)
  std::vector<double> body_force;  // momentum source per plain volume, added as f dx to each row (planar: N/m^3); empty = none
  std::vector<double> g_source;    // extra source in t0 dg/dt per cell (1/s); tests only
  VelocityBC w_lo, w_hi;
  FluidityBC g_lo, g_hi;
  double mu_eps = 1e-9;            // stress-ratio regularisation: mu = sqrt((m|grad w|/g)^2 + mu_eps^2)
  double w_scale = 1.0;            // typical velocity (scales the momentum residual)
};

// Derived fields at the cell centres.
struct Fields {
  std::vector<double> w, g, mu, gdot, I, xi, g_loc;
};

class AntiPlaneModel final : public CellPairSystem {
 public:
  explicit AntiPlaneModel(AntiPlaneSpec spec);

  int lower_bandwidth() const override { return 3; }
  int upper_bandwidth() const override { return 3; }
  int residual(double t, const double* y, const double* yp, double* F) const override;
  int jacobian(double t, double cj, const double* y, const double* yp, JacobianSink& J) const override;
  void residual_scales(double* s) const override;
  bool is_transient() const override { return spec_.form == Form::dynamic; }

  int n() const { return n_; }
  const Axis& axis() const { return axis_; }
  const AntiPlaneSpec& spec() const { return spec_; }

  // Fields (w, g, mu, ...) of a state vector.
  Fields fields(const double* y) const;
  // Shear stress tau_xy (planar) or tau_r_theta (axisymmetric) on the wall at the low (side 0) or
  // high (side 1) end, evaluated from the discrete flux (Pa).
  double wall_shear_stress(const double* y, int side) const;
  // Momentum flux through a wall: tau (planar, Pa) or r^2 tau (axisymmetric, N/m); the torque per
  // unit height is 2 pi times the latter.
  double wall_flux(const double* y, int side) const;
  // Overwrites the velocities of y with the solution of the momentum balance for the fluidity
  // of y (linear in w: one tridiagonal solve). Makes a state consistent: mu = tau/P everywhere.
  void solve_momentum(double* y) const;
  // Pressure seen by the rate terms: max(P, P_min).
  double P_rate(int i) const { return P_eff_[i]; }

 protected:
  int cell_count() const override { return n_; }
  double velocity_scale() const override { return spec_.w_scale; }
  double time_scale() const override { return spec_.material.t0; }

 private:
  struct Eval;  // per-cell intermediate values
  void evaluate(const double* y, std::vector<Eval>& e) const;

  AntiPlaneSpec spec_;
  Axis axis_;
  int n_;
  std::vector<double> x_;       // centres
  std::vector<double> P_eff_;   // floored pressure for I
  std::vector<double> s_;       // sqrt(rho d^2 / P_eff)
  std::vector<double> metric_;  // m at centres (1 or r)
  std::vector<double> am_;      // momentum face factor: 1 or r_f^3
  std::vector<double> at_;      // traction face factor: 1 or r_f^2
  std::vector<double> ag_;      // fluidity face factor: 1 or r_f
  std::vector<double> Vg_;      // fluidity cell volume: dx or (r_hi^2 - r_lo^2)/2
  std::vector<double> Vm_;      // momentum cell volume: dx
};

}  // namespace ngf
