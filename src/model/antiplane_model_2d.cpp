// The anti-plane NGF residual and analytic sparse Jacobian on a 2D structured grid.
//
// Unknowns interleaved per cell c = i + nx j: y[2c] = w_c, y[2c+1] = u_c = ln g_c.
// Face flux Phi_f = G_f (P/g)_f dw/dn along +x or +y, with the harmonic face average of P/g;
// G_f = r_f^3 dz (x faces) or int r^3 dr (y faces) in the axisymmetric torque balance, the face
// length in the planar case. Momentum row: (sum of oriented fluxes + f dx dy) / sum of the
// coefficients, in velocity units. Fluidity row as in 1D: t0 u' - A^2 d^2 lap(g)/g + local term,
// with the finite-volume Laplacian of volume int r dr dz. The shear stress components at a cell
// centre are the means of the two face fluxes per direction, over r_c^2 dz (x) and over
// int r^3 dr / r_c (y): mu = sqrt((tau_x/P)^2 + (tau_y/P)^2 + mu_eps^2).
#include "ngf/model/antiplane_model_2d.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "ngf/errors.hpp"

namespace ngf {

AntiPlaneModel2D::AntiPlaneModel2D(AntiPlane2DSpec spec)
    : spec_(std::move(spec)), ax_(spec_.x_axis), ay_(spec_.y_axis) {
  nx_ = ax_.n();
  ny_ = ay_.n();
  nc_ = nx_ * ny_;
  const bool axi = spec_.geometry == Geometry::axisymmetric;
  if (axi && ax_.lo() <= 0.0) throw InputError("axisymmetric grid must start at r > 0 (a shaft or inner wall)");
  auto need = [&](std::size_t got, std::size_t want, const char* what) {
    if (got != want) throw std::invalid_argument(std::string("AntiPlaneModel2D: wrong size of ") + what);
  };
  need(spec_.P.size(), nc_, "P");
  if (!spec_.body_force.empty()) need(spec_.body_force.size(), nc_, "body_force");
  if (!spec_.g_source.empty()) need(spec_.g_source.size(), nc_, "g_source");
  need(spec_.w_xlo.size(), ny_, "w_xlo");
  need(spec_.w_xhi.size(), ny_, "w_xhi");
  need(spec_.w_ylo.size(), nx_, "w_ylo");
  need(spec_.w_yhi.size(), nx_, "w_yhi");
  need(spec_.g_xlo.size(), ny_, "g_xlo");
  need(spec_.g_xhi.size(), ny_, "g_xhi");
  need(spec_.g_ylo.size(), nx_, "g_ylo");
  need(spec_.g_yhi.size(), nx_, "g_yhi");
  const auto& xf = ax_.faces();
  const auto& yf = ay_.faces();
  const auto& xc = ax_.centres();
  const auto& yc = ay_.centres();
  s_.resize(nc_);
  for (int c = 0; c < nc_; ++c) {
    if (!(spec_.P[c] > 0.0) || !std::isfinite(spec_.P[c]))
      throw InputError("pressure must be positive in every cell (a cell has P = " + std::to_string(spec_.P[c]) + " Pa)");
    s_[c] = rheology::rate_to_inertial(spec_.material, std::max(spec_.P[c], spec_.P_min));
  }
  // integrals over a cell's r-extent: int r dr, int r^2 dr, int r^3 dr (or dx in the planar case)
  auto rint = [&](int i, int k) {
    const double a = xf[i], b = xf[i + 1];
    if (!axi) return b - a;
    return (std::pow(b, k + 1) - std::pow(a, k + 1)) / (k + 1);
  };
  cell_faces_.assign(nc_, {-1, -1, -1, -1});
  // One face between cells L (low side) and R (high side), either of them -1 at a boundary, whose
  // boundary conditions come from `w_bc`, `g_bc` there; `slot_lo`/`slot_hi` are the positions of the
  // face among the faces of R and of L (W, E, S, N = 0, 1, 2, 3).
  auto add_face = [&](int dir, int L, int R, double dL, double dR, double G, double ag, double trac,
                      const VelocityBC* w_bc, const FluidityBC* g_bc, int slot_lo, int slot_hi) {
    Face F;
    F.dir = dir;
    F.L = L;
    F.R = R;
    F.dL = dL;
    F.dR = dR;
    F.G = G;
    F.ag = ag;
    F.trac = trac;
    F.wbc = w_bc;
    F.gbc = g_bc;
    const int id = static_cast<int>(faces_.size());
    faces_.push_back(F);
    if (L >= 0) cell_faces_[L][slot_hi] = id;
    if (R >= 0) cell_faces_[R][slot_lo] = id;
  };
  // x faces: factors r_f^3 dy, r_f dy, r_f^2 dy (or dy)
  for (int j = 0; j < ny_; ++j) {
    const double dy = yf[j + 1] - yf[j];
    for (int f = 0; f <= nx_; ++f) {
      const double r = xf[f];
      const bool lo = f == 0, hi = f == nx_;
      add_face(0, lo ? -1 : cell(f - 1, j), hi ? -1 : cell(f, j), lo ? 0.0 : xf[f] - xc[f - 1],
               hi ? 0.0 : xc[f] - xf[f], (axi ? r * r * r : 1.0) * dy, (axi ? r : 1.0) * dy, (axi ? r * r : 1.0) * dy,
               lo ? &spec_.w_xlo[j] : hi ? &spec_.w_xhi[j] : nullptr,
               lo ? &spec_.g_xlo[j] : hi ? &spec_.g_xhi[j] : nullptr, 0, 1);
    }
  }
  // y faces: factors int r^3 dr, int r dr, int r^2 dr (or dx)
  for (int f = 0; f <= ny_; ++f) {
    for (int i = 0; i < nx_; ++i) {
      const bool lo = f == 0, hi = f == ny_;
      add_face(1, lo ? -1 : cell(i, f - 1), hi ? -1 : cell(i, f), lo ? 0.0 : yf[f] - yc[f - 1],
               hi ? 0.0 : yc[f] - yf[f], rint(i, 3), rint(i, 1), rint(i, 2),
               lo ? &spec_.w_ylo[i] : hi ? &spec_.w_yhi[i] : nullptr,
               lo ? &spec_.g_ylo[i] : hi ? &spec_.g_yhi[i] : nullptr, 2, 3);
    }
  }
  Vg_.resize(nc_);
  Vm_.resize(nc_);
  wx_.resize(nc_);
  wy_.resize(nc_);
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i) {
      const int c = cell(i, j);
      const double dy = yf[j + 1] - yf[j], dx = xf[i + 1] - xf[i];
      Vg_[c] = rint(i, 1) * dy;
      Vm_[c] = dx * dy;
      const double r = xc[i];
      wx_[c] = 1.0 / (2.0 * (axi ? r * r : 1.0) * dy * spec_.P[c]);
      wy_[c] = (axi ? r : 1.0) / (2.0 * rint(i, 3) * spec_.P[c]);
    }
  bool has_velocity = false;
  for (const Face& F : faces_)
    if (F.wbc && F.wbc->kind == VelocityBC::velocity) has_velocity = true;
  if (!has_velocity) throw InputError("at least one boundary face must prescribe the velocity");
}

// As in 1D: fluidity rows against 1 + A^2 d^2 (diagonal coefficient of the Laplacian).
void AntiPlaneModel2D::residual_scales(double* s) const {
  const Material& m = spec_.material;
  const double A2d2 = m.A * m.A * m.d * m.d;
  for (int c = 0; c < nc_; ++c) {
    double diag = 0.0;
    for (int k = 0; k < 4; ++k) {
      const Face& F = faces_[cell_faces_[c][k]];
      const bool interior = F.L >= 0 && F.R >= 0;
      if (interior) diag += F.ag / (F.dL + F.dR);
      else if (F.gbc->kind == FluidityBC::dirichlet) diag += F.ag / (F.L >= 0 ? F.dL : F.dR);
    }
    s[iw(c)] = spec_.w_scale;
    s[iu(c)] = 1.0 + A2d2 * diag / Vg_[c];
  }
}

void AntiPlaneModel2D::sparsity(std::vector<long>& row_ptr, std::vector<long>& cols) const {
  row_ptr.assign(1, 0);
  cols.clear();
  for (int c = 0; c < nc_; ++c) {
    std::vector<int> nb{c};
    for (int k = 0; k < 4; ++k) {
      const Face& F = faces_[cell_faces_[c][k]];
      const int o = F.L == c ? F.R : F.L;
      if (o >= 0) nb.push_back(o);
    }
    std::sort(nb.begin(), nb.end());
    for (int r = 0; r < 2; ++r) {
      for (int o : nb) {
        cols.push_back(iw(o));
        cols.push_back(iu(o));
      }
      row_ptr.push_back(static_cast<long>(cols.size()));
    }
  }
}

void AntiPlaneModel2D::face_fluxes(const double* y, const std::vector<double>& g, std::vector<FaceFlux>& ff) const {
  ff.assign(faces_.size(), FaceFlux{});
  for (std::size_t k = 0; k < faces_.size(); ++k) {
    const Face& F = faces_[k];
    FaceFlux& X = ff[k];
    if (F.L >= 0 && F.R >= 0) {
      const double tl = F.dL * g[F.L] / spec_.P[F.L], tr = F.dR * g[F.R] / spec_.P[F.R];
      X.c = F.G / (tl + tr);
      X.dcL = -X.c * tl / (tl + tr);
      X.dcR = -X.c * tr / (tl + tr);
      const double dw = y[iw(F.R)] - y[iw(F.L)];
      X.phi = X.c * dw;
      X.dwL = -X.c;
      X.dwR = X.c;
      X.duL = X.dcL * dw;
      X.duR = X.dcR * dw;
      continue;
    }
    const bool low_end = F.L < 0;  // the interior cell is on the high side of this face
    const int cc = low_end ? F.R : F.L;
    const VelocityBC& bc = *F.wbc;
    if (bc.kind == VelocityBC::velocity) {
      const double d = low_end ? F.dR : F.dL;
      const double c = F.G * spec_.P[cc] / (g[cc] * d);
      const double dw = low_end ? y[iw(cc)] - bc.value : bc.value - y[iw(cc)];
      X.c = c;
      X.phi = c * dw;
      if (low_end) {
        X.dwR = c;
        X.duR = -X.phi;
        X.dcR = -c;
      } else {
        X.dwL = -c;
        X.duL = -X.phi;
        X.dcL = -c;
      }
    } else if (bc.kind == VelocityBC::traction) {
      X.phi = F.trac * (low_end ? -bc.value : bc.value);
    }
  }
}

void AntiPlaneModel2D::cell_mu(const std::vector<double>& g, const std::vector<FaceFlux>& ff, std::vector<CellEval>& e) const {
  e.resize(nc_);
  for (int c = 0; c < nc_; ++c) {
    const auto& cf = cell_faces_[c];
    CellEval& E = e[c];
    E.g = g[c];
    E.qx = wx_[c] * (ff[cf[0]].phi + ff[cf[1]].phi);
    E.qy = wy_[c] * (ff[cf[2]].phi + ff[cf[3]].phi);
    E.mu = std::sqrt(E.qx * E.qx + E.qy * E.qy + spec_.mu_eps * spec_.mu_eps);
    E.I = s_[c] * E.mu * E.g;
  }
}

double AntiPlaneModel2D::laplacian_over_g(const std::vector<double>& g, int c) const {
  double L = 0.0;
  for (int k = 0; k < 4; ++k) {
    const Face& F = faces_[cell_faces_[c][k]];
    if (F.L >= 0 && F.R >= 0) {
      const int o = F.L == c ? F.R : F.L;
      L += F.ag * (g[o] / g[c] - 1.0) / (F.dL + F.dR);
    } else if (F.gbc->kind == FluidityBC::dirichlet) {
      L += F.ag * (F.gbc->value / g[c] - 1.0) / (F.L >= 0 ? F.dL : F.dR);
    }
  }
  return L / Vg_[c];
}

AntiPlaneModel2D::State AntiPlaneModel2D::evaluate(const double* y, bool with_mu) const {
  State s;
  s.g.resize(nc_);
  for (int c = 0; c < nc_; ++c) s.g[c] = std::exp(y[iu(c)]);
  face_fluxes(y, s.g, s.ff);
  if (with_mu) cell_mu(s.g, s.ff, s.e);
  return s;
}

int AntiPlaneModel2D::residual(double, const double* y, const double* yp, double* Fout) const {
  const State st = evaluate(y);
  const auto& g = st.g;
  const auto& ff = st.ff;
  const auto& e = st.e;
  const Material& m = spec_.material;
  const double A2d2 = m.A * m.A * m.d * m.d;
  const bool reduced = spec_.form == Form::reduced;
  for (int c = 0; c < nc_; ++c) {
    const auto& cf = cell_faces_[c];
    // oriented fluxes: W and S enter with -, E and N with +
    double N = -ff[cf[0]].phi + ff[cf[1]].phi - ff[cf[2]].phi + ff[cf[3]].phi;
    double D = ff[cf[0]].c + ff[cf[1]].c + ff[cf[2]].c + ff[cf[3]].c;
    if (!spec_.body_force.empty()) N += spec_.body_force[c] * Vm_[c];
    Fout[iw(c)] = N / D;
    double Fg = -A2d2 * laplacian_over_g(g, c) + m.t0 * (yp ? yp[iu(c)] : 0.0);
    Fg += rheology::fluidity_local_term(m, reduced, e[c].mu, e[c].I).value;
    if (!spec_.g_source.empty()) Fg -= spec_.g_source[c] / g[c];
    Fout[iu(c)] = Fg;
  }
  for (long k = 0; k < size(); ++k)
    if (!std::isfinite(Fout[k])) return 1;
  return 0;
}

int AntiPlaneModel2D::jacobian(double, double cj, const double* y, const double*, JacobianSink& J) const {
  const State st = evaluate(y);
  const auto& g = st.g;
  const auto& ff = st.ff;
  const auto& e = st.e;
  const Material& m = spec_.material;
  const double A2d2 = m.A * m.A * m.d * m.d;
  const bool reduced = spec_.form == Form::reduced;
  const double sgn[4] = {-1.0, 1.0, -1.0, 1.0};  // orientation of W, E, S, N fluxes in the balance
  for (int c = 0; c < nc_; ++c) {
    const auto& cf = cell_faces_[c];
    // slot 0: the cell itself; slot k+1: the neighbour across face k (or -1)
    int cellof[5] = {c, -1, -1, -1, -1};
    for (int k = 0; k < 4; ++k) {
      const Face& F = faces_[cf[k]];
      cellof[k + 1] = F.L == c ? F.R : F.L;
    }
    // derivatives of each face flux and coefficient wrt (w, u) of this cell and of the other one
    double dphi_w[4][2], dphi_u[4][2], dc_u[4][2];
    for (int k = 0; k < 4; ++k) {
      const Face& F = faces_[cf[k]];
      const FaceFlux& X = ff[cf[k]];
      const bool self_is_L = F.L == c;
      dphi_w[k][0] = self_is_L ? X.dwL : X.dwR;
      dphi_w[k][1] = self_is_L ? X.dwR : X.dwL;
      dphi_u[k][0] = self_is_L ? X.duL : X.duR;
      dphi_u[k][1] = self_is_L ? X.duR : X.duL;
      dc_u[k][0] = self_is_L ? X.dcL : X.dcR;
      dc_u[k][1] = self_is_L ? X.dcR : X.dcL;
    }
    // momentum row: F = N/D
    double N = 0.0, D = 0.0;
    for (int k = 0; k < 4; ++k) {
      N += sgn[k] * ff[cf[k]].phi;
      D += ff[cf[k]].c;
    }
    if (!spec_.body_force.empty()) N += spec_.body_force[c] * Vm_[c];
    const double Fw = N / D;
    double mw_w[5] = {0, 0, 0, 0, 0}, mw_u[5] = {0, 0, 0, 0, 0};
    for (int k = 0; k < 4; ++k) {
      mw_w[0] += sgn[k] * dphi_w[k][0] / D;
      mw_w[k + 1] += sgn[k] * dphi_w[k][1] / D;
      mw_u[0] += (sgn[k] * dphi_u[k][0] - Fw * dc_u[k][0]) / D;
      mw_u[k + 1] += (sgn[k] * dphi_u[k][1] - Fw * dc_u[k][1]) / D;
    }
    // fluidity row
    const CellEval& E = e[c];
    const rheology::LocalTerm lt = rheology::fluidity_local_term(m, reduced, E.mu, E.I);
    const double sg = s_[c] * E.g;
    const double dFdmu = lt.d_mu + lt.d_I * sg;
    double gw[5] = {0, 0, 0, 0, 0}, gu[5] = {0, 0, 0, 0, 0};
    for (int k = 0; k < 4; ++k) {
      const double wq = (k < 2 ? wx_[c] * E.qx : wy_[c] * E.qy) / E.mu;  // dmu/dphi_k
      gw[0] += dFdmu * wq * dphi_w[k][0];
      gw[k + 1] += dFdmu * wq * dphi_w[k][1];
      gu[0] += dFdmu * wq * dphi_u[k][0];
      gu[k + 1] += dFdmu * wq * dphi_u[k][1];
    }
    gu[0] += lt.d_I * sg * E.mu + cj * m.t0;
    if (!spec_.g_source.empty()) gu[0] += spec_.g_source[c] / E.g;
    // Laplacian
    for (int k = 0; k < 4; ++k) {
      const Face& F = faces_[cf[k]];
      if (F.L >= 0 && F.R >= 0) {
        const int o = cellof[k + 1];
        const double v = A2d2 * F.ag * (g[o] / g[c]) / (F.dL + F.dR) / Vg_[c];
        gu[k + 1] -= v;
        gu[0] += v;
      } else if (F.gbc->kind == FluidityBC::dirichlet) {
        gu[0] += A2d2 * F.ag * (F.gbc->value / g[c]) / (F.L >= 0 ? F.dL : F.dR) / Vg_[c];
      }
    }
    // momentum: dF/dw_c = -1 by construction (sum of the coefficients over itself)
    for (int k = 0; k < 5; ++k) {
      const int o = cellof[k];
      if (o < 0) continue;
      J.add(iw(c), iw(o), mw_w[k]);
      J.add(iw(c), iu(o), mw_u[k]);
      J.add(iu(c), iw(o), gw[k]);
      J.add(iu(c), iu(o), gu[k]);
    }
  }
  return 0;
}

Fields AntiPlaneModel2D::fields(const double* y) const {
  const State st = evaluate(y);
  const auto& g = st.g;
  const auto& e = st.e;
  Fields out;
  out.w.resize(nc_);
  out.g = g;
  out.mu.resize(nc_);
  out.gdot.resize(nc_);
  out.I.resize(nc_);
  out.xi.resize(nc_);
  out.g_loc.resize(nc_);
  for (int c = 0; c < nc_; ++c) {
    out.w[c] = y[iw(c)];
    out.mu[c] = e[c].mu;
    out.gdot[c] = e[c].mu * g[c];
    out.I[c] = e[c].I;
    out.xi[c] = rheology::xi(spec_.material, e[c].mu);
    out.g_loc[c] = rheology::g_loc(spec_.material, e[c].mu, std::max(spec_.P[c], spec_.P_min));
  }
  return out;
}

AntiPlaneModel2D::BoundaryFluxes AntiPlaneModel2D::boundary_fluxes(const double* y) const {
  const State st = evaluate(y, false);
  const auto& ff = st.ff;
  BoundaryFluxes b;
  for (std::size_t k = 0; k < faces_.size(); ++k) {
    const Face& F = faces_[k];
    if (F.L >= 0 && F.R >= 0) continue;
    if (F.dir == 0) (F.L < 0 ? b.x_lo : b.x_hi).push_back(ff[k].phi);
    else (F.L < 0 ? b.y_lo : b.y_hi).push_back(ff[k].phi);
  }
  return b;
}

}  // namespace ngf
