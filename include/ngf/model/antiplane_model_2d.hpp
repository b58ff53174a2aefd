// The anti-plane NGF system on a 2D structured cell-centred grid: planar (x, y) with w = v_z, or
// axisymmetric (r, z) with w = omega and torque balance div_rz(r^3 (P/g) grad omega) = 0. The same
// formulation as the 1D model (unknowns w and u = ln g, rows scaled the same way, stress ratio
// from the face momentum fluxes), with boundary conditions given per boundary face and a sparse
// Jacobian of fixed pattern (5-point stencil, 2x2 blocks).
#pragma once
#include <array>
#include <vector>

#include "ngf/mesh/grid.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/model/cell_pair_system.hpp"
#include "ngf/physics/rheology.hpp"

namespace ngf {

struct AntiPlane2DSpec {
  Geometry geometry = Geometry::axisymmetric;
  AxisSpec x_axis, y_axis;          // r and z for the axisymmetric geometry
  Material material;
  Form form = Form::dynamic;
  std::vector<double> P;            // per cell, index i + nx j, unfloored (Pa)
  double P_min = 0.0;               // floor in I only (Pa)
  std::vector<double> body_force;   // per cell (momentum source per plain volume); empty = none
  std::vector<double> g_source;     // per cell, extra source in t0 dg/dt (1/s); tests only
  // boundary conditions per boundary face: x_lo/x_hi have ny entries, y_lo/y_hi nx entries
  std::vector<VelocityBC> w_xlo, w_xhi, w_ylo, w_yhi;
  std::vector<FluidityBC> g_xlo, g_xhi, g_ylo, g_yhi;
  double mu_eps = 1e-9;
  double w_scale = 1.0;
};

class AntiPlaneModel2D final : public CellPairSystem {
 public:
  explicit AntiPlaneModel2D(AntiPlane2DSpec spec);
  // faces point into the model's own spec: not copyable or movable
  AntiPlaneModel2D(const AntiPlaneModel2D&) = delete;
  AntiPlaneModel2D& operator=(const AntiPlaneModel2D&) = delete;

  int lower_bandwidth() const override { return -1; }
  int upper_bandwidth() const override { return -1; }
  void sparsity(std::vector<long>& row_ptr, std::vector<long>& cols) const override;
  int residual(double t, const double* y, const double* yp, double* F) const override;
  int jacobian(double t, double cj, const double* y, const double* yp, JacobianSink& J) const override;
  void residual_scales(double* s) const override;
  bool is_transient() const override { return spec_.form == Form::dynamic; }

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int cells() const { return nc_; }
  const Axis& x_axis() const { return ax_; }
  const Axis& y_axis() const { return ay_; }
  const AntiPlane2DSpec& spec() const { return spec_; }
  int cell(int i, int j) const { return i + nx_ * j; }

  Fields fields(const double* y) const;  // per cell, index i + nx j

  // Momentum flux Phi through every boundary face, oriented along +x (x faces) or +y (y faces):
  // the torque through the face is 2 pi Phi (axisymmetric; N m), the force per unit length Phi
  // (planar). Vectors of ny (x_lo, x_hi) or nx (y_lo, y_hi) entries.
  struct BoundaryFluxes {
    std::vector<double> x_lo, x_hi, y_lo, y_hi;
  };
  BoundaryFluxes boundary_fluxes(const double* y) const;

 protected:
  int cell_count() const override { return nc_; }
  double velocity_scale() const override { return spec_.w_scale; }
  double time_scale() const override { return spec_.material.t0; }

 private:
  struct Face {
    int L = -1, R = -1;        // cells on the low and high side (-1: boundary)
    int dir = 0;               // 0: x face, 1: y face
    double G = 0;              // momentum factor incl. face length: x: r_f^3 dy (or dy); y: int r^3 dr (or dx)
    double dL = 0, dR = 0;     // distances from the cell centres to the face
    double ag = 0;             // fluidity factor incl. length: x: r_f dy (or dy); y: int r dr (or dx)
    double trac = 0;           // traction factor: x: r_f^2 dy (or dy); y: int r^2 dr (or dx)
    const VelocityBC* wbc = nullptr;
    const FluidityBC* gbc = nullptr;
  };
  struct FaceFlux {
    double phi = 0, c = 0;     // flux and coefficient (0 for traction/free boundaries)
    double dwL = 0, dwR = 0, duL = 0, duR = 0;  // derivatives of phi
    double dcL = 0, dcR = 0;   // derivatives of c wrt u_L, u_R
  };
  struct CellEval {
    double g = 0, mu = 0, I = 0, qx = 0, qy = 0;
  };
  void face_fluxes(const double* y, const std::vector<double>& g, std::vector<FaceFlux>& ff) const;
  void cell_mu(const std::vector<double>& g, const std::vector<FaceFlux>& ff, std::vector<CellEval>& e) const;
  double laplacian_over_g(const std::vector<double>& g, int c) const;
  // g, the face fluxes and (with_mu) the cell stress ratios of a state: what residual,
  // Jacobian and the derived fields all start from.
  struct State {
    std::vector<double> g;
    std::vector<FaceFlux> ff;
    std::vector<CellEval> e;
  };
  State evaluate(const double* y, bool with_mu = true) const;

  AntiPlane2DSpec spec_;
  Axis ax_, ay_;
  int nx_, ny_, nc_;
  std::vector<Face> faces_;
  std::vector<std::array<int, 4>> cell_faces_;  // W, E, S, N face indices of each cell
  std::vector<double> s_;    // sqrt(rho d^2 / max(P, P_min))
  std::vector<double> Vg_;   // fluidity volume: int r dr dz (or dx dy)
  std::vector<double> Vm_;   // momentum volume: dx dy
  std::vector<double> wx_, wy_;  // weights turning face fluxes into tau/P components at centres
};

}  // namespace ngf
