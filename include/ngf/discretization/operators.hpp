// The finite-volume operators of the anti-plane model on a FaceGrid (docs/model.md): the
// harmonic face average of P/g (with the face pressure), the one-sided wall coefficient and the
// Laplacian of the fluidity over g, with their derivatives with respect to ln g. Header-only:
// they are evaluated per face and per cell inside the model's loops.
#pragma once
#include <array>
#include <vector>

#include "ngf/discretization/boundary.hpp"
#include "ngf/discretization/face_grid.hpp"

namespace ngf {

// A face coefficient and its derivatives with respect to ln g of the cells L and R.
struct FaceCoefficient {
  double c = 0, dcL = 0, dcR = 0;
};

// G / (tL + tR): with G the face factor times the face pressure and t = d g on each side, the
// harmonic face average of P/g, exact for a piecewise-constant g and right across still zones
// where g is tiny (dt/d ln g = t).
inline FaceCoefficient harmonic_coefficient(double G, double tL, double tR) {
  const double S = tL + tR, c = G / S;
  return {c, -c * tL / S, -c * tR / S};
}

// G P / (g d) of a wall face, P the pressure at the wall and d the distance of the cell centre
// from the wall (the one-sided difference); its derivative with respect to ln g is minus itself.
inline double wall_coefficient(double G, double P, double g, double d) { return G * P / (g * d); }

// lap(g)/g at the centre of cell c, and its derivatives with respect to ln g of c and of the
// neighbour across each face slot (W, E, S, N). Boundary faces hold zero flux or a prescribed g
// (gbc indexed by Face::bnd).
struct LaplacianRow {
  double value = 0, d_self = 0;
  std::array<double, 4> d_nb{};
};
// (Inline: the residual, which needs the value only, lets the compiler drop the derivatives.)
inline LaplacianRow laplacian_over_g(const FaceGrid& grid, const std::vector<FluidityBC>& gbc, const double* g, int c) {
  LaplacianRow L;
  const auto& faces = grid.faces();
  const auto& cf = grid.cell_faces(c);
  // divisions only once per cell: the residual and the Jacobian call this for every cell
  const double inv_V = 1.0 / grid.fluidity_volume(c), inv_g = 1.0 / g[c];
  for (int k = 0; k < grid.faces_per_cell(); ++k) {
    const Face& F = faces[cf[k]];
    double ratio;  // g across the face over g_c
    if (F.interior()) {
      ratio = g[F.other(c)] * inv_g;
      L.d_nb[k] = F.ag_h * ratio * inv_V;
    } else if (gbc[F.bnd].kind == FluidityBC::dirichlet) {
      ratio = gbc[F.bnd].value * inv_g;
    } else {
      continue;  // zero flux
    }
    L.d_self -= F.ag_h * ratio * inv_V;
    L.value += F.ag_h * (ratio - 1.0);
  }
  L.value *= inv_V;
  return L;
}

// The diagonal coefficient of that Laplacian, sum_f ag_f / (h_f V): the size of the terms that
// cancel in the row, which the row's tolerance must be measured against.
inline double laplacian_diagonal(const FaceGrid& grid, const std::vector<FluidityBC>& gbc, int c) {
  double diag = 0.0;
  const auto& faces = grid.faces();
  const auto& cf = grid.cell_faces(c);
  for (int k = 0; k < grid.faces_per_cell(); ++k) {
    const Face& F = faces[cf[k]];
    if (F.interior() || gbc[F.bnd].kind == FluidityBC::dirichlet) diag += F.ag_h;
  }
  return diag / grid.fluidity_volume(c);
}

}  // namespace ngf
