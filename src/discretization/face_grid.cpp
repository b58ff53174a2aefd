// Faces, geometry factors and volumes of a structured grid (see include/ngf/discretization/face_grid.hpp).
#include "ngf/discretization/face_grid.hpp"

#include <algorithm>
#include <cmath>

namespace ngf {

FaceGrid::FaceGrid(Geometry geometry, const AxisSpec& x, const std::optional<AxisSpec>& y)
    : geometry_(geometry), one_d_(!y), ax_(x), ay_(y ? Axis(*y) : Axis::unit_depth()) {
  nx_ = ax_.n();
  ny_ = ay_.n();
  const bool axi = geometry_ == Geometry::axisymmetric;
  const auto& xf = ax_.faces();
  const auto& yf = ay_.faces();
  const auto& xc = ax_.centres();
  const auto& yc = ay_.centres();
  // integrals over the r-extent of column i, int r^k dr for k = 1, 2, 3 (dx in the planar case),
  // once per column: the y faces of every row use them; a 1D grid needs k = 1 only (the volume),
  // and (b^2 - a^2)/2 spares it the pow calls
  std::vector<std::array<double, 4>> r_int(nx_);
  for (int i = 0; i < nx_; ++i) {
    const double a = xf[i], b = xf[i + 1];
    r_int[i][1] = axi ? 0.5 * (b * b - a * a) : b - a;
    for (int k = 2; k <= 3 && !one_d_; ++k) r_int[i][k] = axi ? (std::pow(b, k + 1) - std::pow(a, k + 1)) / (k + 1) : b - a;
  }
  auto rint = [&](int i, int k) { return r_int[i][k]; };
  cell_faces_.assign(cells(), {-1, -1, -1, -1});
  bface_.assign(2 * ny_ + (one_d_ ? 0 : 2 * nx_), -1);
  faces_.reserve((nx_ + 1) * ny_ + (one_d_ ? 0 : nx_ * (ny_ + 1)));
  // x faces: factors r_f^3 dy, r_f dy, r_f^2 dy (or dy)
  for (int j = 0; j < ny_; ++j) {
    const double dy = yf[j + 1] - yf[j];
    for (int f = 0; f <= nx_; ++f) {
      const double r = xf[f];
      const bool lo = f == 0, hi = f == nx_;
      Face F;
      F.dir = 0;
      F.L = lo ? -1 : cell(f - 1, j);
      F.R = hi ? -1 : cell(f, j);
      F.dL = lo ? 0.0 : xf[f] - xc[f - 1];
      F.dR = hi ? 0.0 : xc[f] - xf[f];
      F.G = (axi ? r * r * r : 1.0) * dy;
      F.ag = (axi ? r : 1.0) * dy;
      F.trac = (axi ? r * r : 1.0) * dy;
      F.bnd = lo ? offset(Boundary::x_lo) + j : hi ? offset(Boundary::x_hi) + j : -1;
      add_face(F, 0, 1);
    }
  }
  // y faces (2D only): factors int r^3 dr, int r dr, int r^2 dr (or dx)
  for (int f = 0; !one_d_ && f <= ny_; ++f) {
    for (int i = 0; i < nx_; ++i) {
      const bool lo = f == 0, hi = f == ny_;
      Face F;
      F.dir = 1;
      F.L = lo ? -1 : cell(i, f - 1);
      F.R = hi ? -1 : cell(i, f);
      F.dL = lo ? 0.0 : yf[f] - yc[f - 1];
      F.dR = hi ? 0.0 : yc[f] - yf[f];
      F.G = rint(i, 3);
      F.ag = rint(i, 1);
      F.trac = rint(i, 2);
      F.bnd = lo ? offset(Boundary::y_lo) + i : hi ? offset(Boundary::y_hi) + i : -1;
      add_face(F, 2, 3);
    }
  }
  Vg_.resize(cells());
  Vm_.resize(cells());
  sx_.resize(cells());
  sy_.resize(cells());
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i) {
      const int c = cell(i, j);
      const double dy = yf[j + 1] - yf[j], dx = xf[i + 1] - xf[i];
      Vg_[c] = rint(i, 1) * dy;
      Vm_[c] = dx * dy;
      const double r = xc[i];
      sx_[c] = 1.0 / (2.0 * (axi ? r * r : 1.0) * dy);
      sy_[c] = one_d_ ? 0.0 : (axi ? r : 1.0) / (2.0 * rint(i, 3));
    }
}

void FaceGrid::add_face(Face f, int slot_lo, int slot_hi) {
  f.h = f.dL + f.dR;
  f.ag_h = f.ag / f.h;
  const int id = static_cast<int>(faces_.size());
  f.id = id;
  if (f.L >= 0) cell_faces_[f.L][slot_hi] = id;
  if (f.R >= 0) cell_faces_[f.R][slot_lo] = id;
  if (f.bnd >= 0) bface_[f.bnd] = id;
  faces_.push_back(f);
}

int FaceGrid::boundary_size(Boundary b) const {
  if (b == Boundary::x_lo || b == Boundary::x_hi) return ny_;
  return one_d_ ? 0 : nx_;
}

int FaceGrid::offset(Boundary b) const {
  switch (b) {
    case Boundary::x_lo: return 0;
    case Boundary::x_hi: return ny_;
    case Boundary::y_lo: return 2 * ny_;
    case Boundary::y_hi: return 2 * ny_ + (one_d_ ? 0 : nx_);
  }
  return 0;
}

std::vector<double> face_values(const FaceGrid& grid, const std::vector<double>& f) {
  const auto& faces = grid.faces();
  std::vector<double> out(faces.size());
  for (std::size_t k = 0; k < faces.size(); ++k) {
    const Face& F = faces[k];
    if (F.interior()) {
      out[k] = (F.dR * f[F.L] + F.dL * f[F.R]) / F.h;
      continue;
    }
    const int c = F.L >= 0 ? F.L : F.R;
    const auto& cf = grid.cell_faces(c);
    const int slot = static_cast<int>(std::find(cf.begin(), cf.end(), F.id) - cf.begin());
    const Face& O = faces[cf[slot ^ 1]];  // the opposite face of the cell (W <-> E, S <-> N)
    const int o = O.other(c);
    out[k] = o < 0 ? f[c] : f[c] + (f[c] - f[o]) * F.h / O.h;
  }
  return out;
}

}  // namespace ngf
