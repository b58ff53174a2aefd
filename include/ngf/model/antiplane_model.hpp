// The anti-plane NGF system (docs/model.md) on a structured cell-centred grid: one row of cells
// along x (a 1D scene: planar y or annular r), or x by y (planar (x, y), or axisymmetric (r, z)
// with w = omega). Velocity w (algebraic, quasi-static momentum balance) and fluidity g
// (differential, Ginzburg-Landau form, or the steady reduced form). The fluidity unknown is
// u = ln g: g > 0 holds by construction, the fluidity residual is scaled by g (it reads as a
// relative rate), and Newton stays robust while g spans many decades.
#pragma once
#include <optional>
#include <vector>

#include "ngf/discretization/boundary.hpp"
#include "ngf/discretization/face_grid.hpp"
#include "ngf/discretization/operators.hpp"
#include "ngf/mesh/grid.hpp"
#include "ngf/model/cell_pair_system.hpp"
#include "ngf/physics/rheology.hpp"

namespace ngf {

struct ModelSpec {
  Geometry geometry = Geometry::planar;
  AxisSpec x_axis;                  // y (planar 1D), x (planar 2D) or r (axisymmetric)
  std::optional<AxisSpec> y_axis;   // none: one row of cells along x (a 1D scene); z of the split-bottom cell
  Material material;
  Form form = Form::dynamic;
  std::vector<double> P;            // per cell (index i + nx j), unfloored (Pa)
  double P_min = 0.0;               // pressure floor max(P, P_min): in I (and so g_loc), and with
                                    // floor_everywhere also in P/g and mu = tau/P (Pa)
  bool floor_everywhere = false;    // pressure.floor = "full" (docs/model.md section 3)
  std::vector<double> body_force;   // per cell, momentum source per plain volume, added as f dx dy (planar: N/m^3); empty = none
  std::vector<double> g_source;     // per cell, extra source in t0 dg/dt (1/s); tests only
  BoundaryData<VelocityBC> w_bc;    // x_lo/x_hi: ny entries (1 in 1D); y_lo/y_hi: nx entries (none in 1D)
  BoundaryData<FluidityBC> g_bc;
  double mu_eps = 1e-9;             // stress-ratio regularisation: mu = sqrt((tau/P)^2 + mu_eps^2)
  double w_scale = 1.0;             // typical velocity (scales the momentum residual)
};

// Derived fields at the cell centres (index i + nx j).
struct Fields {
  std::vector<double> w, g, mu, gdot, I, xi, g_loc;
};

class AntiPlaneModel final : public CellPairSystem {
 public:
  // Validates sizes, P > 0, a velocity condition somewhere, r > 0 (axisymmetric).
  explicit AntiPlaneModel(ModelSpec spec);
  AntiPlaneModel(const AntiPlaneModel&) = delete;
  AntiPlaneModel& operator=(const AntiPlaneModel&) = delete;

  // Band (lower = upper = 3) on a 1D grid; sparse (-1) with a fixed pattern of 2x2 blocks on
  // the 5-point stencil in 2D.
  int lower_bandwidth() const override { return grid_.one_dimensional() ? 3 : -1; }
  int upper_bandwidth() const override { return grid_.one_dimensional() ? 3 : -1; }
  void sparsity(std::vector<long>& row_ptr, std::vector<long>& cols) const override;
  int residual(double t, const double* y, const double* yp, double* F) const override;
  int jacobian(double t, double cj, const double* y, const double* yp, JacobianSink& J) const override;
  void residual_scales(double* s) const override;
  bool is_transient() const override { return spec_.form == Form::dynamic; }

  bool one_dimensional() const { return grid_.one_dimensional(); }
  int nx() const { return grid_.nx(); }
  int ny() const { return grid_.ny(); }  // 1 on a 1D grid
  int cells() const { return grid_.cells(); }
  int cell(int i, int j) const { return grid_.cell(i, j); }
  const Axis& x_axis() const { return grid_.x_axis(); }
  const Axis& y_axis() const { return grid_.y_axis(); }  // 1D: one cell [0, 1] (unit depth), no faces along y
  const FaceGrid& grid() const { return grid_; }
  const ModelSpec& spec() const { return spec_; }
  double P_rate(int c) const { return P_eff_[c]; }  // max(P, P_min): the pressure of the rate terms

  // The loads of `s` in place of the current ones: wall velocities and tractions, P and the body
  // force (the grid, the kinds of conditions and everything else stay). How a schedule moves a
  // drive or a load in time; O(cells).
  void set_loads(const ModelSpec& s);

  Fields fields(const double* y) const;
  // Momentum flux Phi through every boundary face, oriented along +x or +y: (axisymmetric) the
  // torque through the face is 2 pi Phi; (planar) the force per unit length (1D: per unit area).
  // 1D: carried by the momentum balance from the best-determined face (see balanced_fluxes_1d).
  BoundaryData<double> boundary_fluxes(const double* y) const;
  // Shear stress on boundary face k of side b: Phi over its traction factor (r_f^2 dy or the
  // face extent), evaluated from the discrete flux (Pa).
  double boundary_shear_stress(const double* y, Boundary b, int k) const;
  // Overwrites the velocities of y with the solution of the momentum balance for the fluidity of
  // y (linear in w): a consistent state, mu = tau/P everywhere. 1D: one tridiagonal solve.
  void solve_momentum(double* y) const;

 protected:
  int cell_count() const override { return grid_.cells(); }
  double velocity_scale() const override { return spec_.w_scale; }
  double time_scale() const override { return spec_.material.t0; }

 private:
  // Flux Phi = c dw of a face with its coefficient (0 at traction and free walls) and their
  // derivatives with respect to w and u = ln g of the cells L and R.
  struct FaceFlux {
    double phi = 0, c = 0;
    double dwL = 0, dwR = 0, duL = 0, duR = 0;
    double dcL = 0, dcR = 0;
  };
  struct CellEval {
    double g = 0, mu = 0, I = 0, qx = 0, qy = 0;  // qx, qy: signed tau/P components
  };
  // g, the face fluxes and (with_mu) the cell stress ratios of a state: what residual,
  // Jacobian and the derived fields all start from.
  struct State {
    std::vector<double> g;
    std::vector<FaceFlux> ff;
    std::vector<CellEval> e;
  };
  void evaluate(const double* y, State& s, bool with_mu = true) const;
  void set_face_pressures();
  void derive_loads();
  BoundaryData<double> balanced_fluxes_1d(const double* y) const;
  FaceCoefficient coefficient(const Face& F, double gL, double gR) const;
  FaceFlux face_flux(const Face& F, const double* y, double gL, double gR) const;
  void validate() const;

  ModelSpec spec_;
  FaceGrid grid_;
  std::vector<VelocityBC> wbc_;  // per boundary face (Face::bnd)
  std::vector<FluidityBC> gbc_;
  std::vector<double> P_eff_;    // max(P, P_min)
  std::vector<double> P_face_;   // per face (Face::id): the pressure of the momentum coefficients
  std::vector<double> s_;        // sqrt(rho d^2 / P_eff)
  std::vector<double> wx_, wy_;  // face fluxes -> tau/P components at the centres
};

// A state of `coarse` carried to the cells of `fine`: w and ln g (bi)linearly (1D: linearly),
// extrapolated at walls. The first guess of a grid-sequenced steady solve.
std::vector<double> prolong(const AntiPlaneModel& coarse, const std::vector<double>& y, const AntiPlaneModel& fine);

}  // namespace ngf
