// The finite-volume Laplacian over g (see include/ngf/discretization/operators.hpp).
#include "ngf/discretization/operators.hpp"

namespace ngf {

LaplacianRow laplacian_over_g(const FaceGrid& grid, const std::vector<FluidityBC>& gbc, const double* g, int c) {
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

double laplacian_diagonal(const FaceGrid& grid, const std::vector<FluidityBC>& gbc, int c) {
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
