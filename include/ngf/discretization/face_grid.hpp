// The faces of a structured cell-centred grid with their geometry factors (planar or
// axisymmetric metric), the cell volumes and the cell -> face map: what the finite-volume
// operators of the anti-plane model (docs/model.md) are built from.
#pragma once
#include <array>
#include <optional>
#include <vector>

#include "ngf/discretization/boundary.hpp"
#include "ngf/mesh/grid.hpp"

namespace ngf {

// One face between cell L (low side) and cell R (high side); -1 stands for the outside.
struct Face {
  int L = -1, R = -1;
  int dir = 0;            // 0: normal along x, 1: normal along y
  double G = 0;           // momentum factor incl. extent: x faces r_f^3 dy (planar dy), y faces int r^3 dr (dx)
  double ag = 0;          // fluidity factor: x faces r_f dy (dy), y faces int r dr (dx)
  double trac = 0;        // traction factor: x faces r_f^2 dy (dy), y faces int r^2 dr (dx)
  double dL = 0, dR = 0;  // distances from the centres of L and R to the face (0 on a missing side)
  double h = 0;           // dL + dR: centre to centre, or centre to wall on a boundary face
  double ag_h = 0;        // ag / h: the face coefficient of the fluidity Laplacian
  int bnd = -1;           // boundary faces: index into the flattened boundary data (FaceGrid::flatten)
  int id = -1;            // index in FaceGrid::faces (and in per-face data such as face_values)
  bool interior() const { return L >= 0 && R >= 0; }
  int other(int c) const { return L == c ? R : L; }  // the cell across the face from c (-1: outside)
};

// Face slots of a cell: W, E (normal along x), S, N (along y). A flux oriented along +x or +y
// leaves the cell through E and N and enters it through W and S.
inline constexpr double slot_sign[4] = {-1.0, 1.0, -1.0, 1.0};

class FaceGrid {
 public:
  // Without a y axis the grid is one row of cells of unit depth (dy = 1) and has no faces along
  // y: a 1D scene pays nothing for the second direction.
  FaceGrid(Geometry geometry, const AxisSpec& x, const std::optional<AxisSpec>& y);

  Geometry geometry() const { return geometry_; }
  bool one_dimensional() const { return one_d_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int cells() const { return nx_ * ny_; }
  int cell(int i, int j) const { return i + nx_ * j; }
  const Axis& x_axis() const { return ax_; }
  const Axis& y_axis() const { return ay_; }

  const std::vector<Face>& faces() const { return faces_; }
  int faces_per_cell() const { return one_d_ ? 2 : 4; }
  // Face indices W, E, S, N of cell c (S and N are -1 on a 1D grid).
  const std::array<int, 4>& cell_faces(int c) const { return cell_faces_[c]; }
  double fluidity_volume(int c) const { return Vg_[c]; }  // int r dr dy (planar dx dy)
  double momentum_volume(int c) const { return Vm_[c]; }  // dx dy
  // tau_x = (Phi_W + Phi_E) sx, tau_y = (Phi_S + Phi_N) sy at the centre of c: the mean of the
  // two face fluxes per direction over r_c^2 dy (planar dy) and over int r^3 dr / r_c (dx).
  double stress_weight_x(int c) const { return sx_[c]; }
  double stress_weight_y(int c) const { return sy_[c]; }

  int boundary_size(Boundary b) const;        // ny for x_lo/x_hi, nx for y_lo/y_hi (0 on a 1D grid)
  int boundary_face(Boundary b, int k) const  // face index of the k-th face of side b
  {
    return bface_[offset(b) + k];
  }
  // Boundary data in the order of Face::bnd; the sizes must match boundary_size.
  template <class T>
  std::vector<T> flatten(const BoundaryData<T>& d) const {
    std::vector<T> out;
    out.reserve(bface_.size());
    for (Boundary b : all_boundaries) out.insert(out.end(), d[b].begin(), d[b].end());
    return out;
  }

 private:
  int offset(Boundary b) const;
  void add_face(Face f, int slot_lo, int slot_hi);

  Geometry geometry_;
  bool one_d_;
  Axis ax_, ay_;
  int nx_, ny_;
  std::vector<Face> faces_;
  std::vector<std::array<int, 4>> cell_faces_;
  std::vector<int> bface_;  // flattened boundary index -> face
  std::vector<double> Vg_, Vm_, sx_, sy_;
};

// A cell field (index i + nx j) at every face, in the order of FaceGrid::faces: interior faces
// by linear interpolation between the two centres, boundary faces by linear extrapolation from
// the boundary cell and its neighbour across the opposite face (the cell value when there is
// none). Exact for a field linear along the face normal, on any grid.
std::vector<double> face_values(const FaceGrid& grid, const std::vector<double>& f);

}  // namespace ngf
