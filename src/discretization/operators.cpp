// The finite-volume Laplacian over g (see include/ngf/discretization/operators.hpp).
#include "ngf/discretization/operators.hpp"

namespace ngf {

LaplacianRow laplacian_over_g(const FaceGrid& grid, const std::vector<FluidityBC>& gbc, const double* g, int c) {
  LaplacianRow L;
  const auto& faces = grid.faces();
  const auto& cf = grid.cell_faces(c);
  const double V = grid.fluidity_volume(c);
  for (int k = 0; k < grid.faces_per_cell(); ++k) {
    const Face& F = faces[cf[k]];
    double ratio;  // g across the face over g_c
    if (F.interior()) {
      ratio = g[F.other(c)] / g[c];
      const double d = F.ag * ratio / F.h / V;
      L.d_nb[k] = d;
      L.d_self -= d;
    } else if (gbc[F.bnd].kind == FluidityBC::dirichlet) {
      ratio = gbc[F.bnd].value / g[c];
      L.d_self -= F.ag * ratio / F.h / V;
    } else {
      continue;  // zero flux
    }
    L.value += F.ag * (ratio - 1.0) / F.h;
  }
  L.value /= V;
  return L;
}

double laplacian_diagonal(const FaceGrid& grid, const std::vector<FluidityBC>& gbc, int c) {
  double diag = 0.0;
  const auto& faces = grid.faces();
  const auto& cf = grid.cell_faces(c);
  for (int k = 0; k < grid.faces_per_cell(); ++k) {
    const Face& F = faces[cf[k]];
    if (F.interior() || gbc[F.bnd].kind == FluidityBC::dirichlet) diag += F.ag / F.h;
  }
  return diag / grid.fluidity_volume(c);
}

}  // namespace ngf
