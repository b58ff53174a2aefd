// The anti-plane NGF residual and its analytic Jacobian on a FaceGrid (docs/model.md).
//
// Unknowns interleaved per cell c = i + nx j: y[2c] = w_c (velocity, algebraic),
// y[2c+1] = u_c = ln g_c (fluidity, differential). On a 1D grid the Jacobian is banded
// (lower = upper = 3); in 2D it is sparse with the 5-point stencil of 2x2 blocks.
//
// Face flux Phi_f = G_f (P/g)_f dw/dn along +x or +y, with the harmonic face average of P/g at
// the face pressure, (P/g)_f = P_f h_f / (d_L g_L + d_R g_R) (G_f = r_f^3 dy on x faces,
// int r^3 dr on y faces in the axisymmetric torque balance; the face extent in the planar case).
// Momentum row, divided by the sum of its face coefficients so that it reads in velocity units
// whatever P/g is (P/g spans as many decades as g):
//   F_w = [ sum of oriented face fluxes + f dx dy ] / sum_faces c_f
// Fluidity row, divided by g, dynamic form:
//   F_g = t0 u' - A^2 d^2 lap(g)/g + mu_s - mu + b I^alpha
// reduced form:
//   F_g = -A^2 d^2 lap(g)/g + (mu_s - mu)                           mu <= mu_s
//   F_g = -A^2 d^2 lap(g)/g + alpha (mu - mu_s)(1 - I_loc(mu)/I)    mu >  mu_s
// with the finite-volume Laplacian of volume int r dr dy, mu = tau/P = gdot/g and
// I = gdot sqrt(rho d^2 / max(P, P_min)), gdot = mu g. With the full pressure floor
// (ModelSpec::floor_everywhere) P is max(P, P_min) in P/g and in mu = tau/P as well.
//
// The shear stress components at a cell centre are the means of its two face fluxes per
// direction (over r_c^2 dy along x, over int r^3 dr / r_c along y). Taking mu from the fluxes
// rather than from a velocity gradient over g makes it exact where the discrete momentum balance
// makes the flux exact (uniform, linear or 1/r^2 profiles in 1D), even where g varies on the
// scale of a cell (a free surface, the edge of a still zone). The stress ratio is regularised as
// mu = sqrt(qx^2 + qy^2 + mu_eps^2), q the signed tau/P: a floor on the stress ratio rather than
// on gdot, since a floor on gdot would create an artificial stress ratio gdot_eps/g where g is tiny.
#include "ngf/model/antiplane_model.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "ngf/discretization/interpolation.hpp"
#include "ngf/errors.hpp"

namespace ngf {

AntiPlaneModel::AntiPlaneModel(ModelSpec spec)
    : spec_(std::move(spec)), grid_(spec_.geometry, spec_.x_axis, spec_.y_axis) {
  validate();
  gbc_ = grid_.flatten(spec_.g_bc);
  derive_loads();
}

void AntiPlaneModel::set_loads(const ModelSpec& s) {
  auto same_kinds = [](const BoundaryData<VelocityBC>& a, const BoundaryData<VelocityBC>& b) {
    for (Boundary side : all_boundaries) {
      if (a[side].size() != b[side].size()) return false;
      for (std::size_t k = 0; k < a[side].size(); ++k)
        if (a[side][k].kind != b[side][k].kind) return false;
    }
    return true;
  };
  if (!same_kinds(spec_.w_bc, s.w_bc) || s.P.size() != spec_.P.size() || s.body_force.size() != spec_.body_force.size())
    throw std::logic_error("AntiPlaneModel::set_loads: the loads of another grid or other kinds of wall conditions");
  for (std::size_t c = 0; c < s.P.size(); ++c)
    if (!(s.P[c] > 0.0) || !std::isfinite(s.P[c]))
      throw InputError("pressure must be positive in every cell (cell " + std::to_string(c) + " has P = " +
                       std::to_string(s.P[c]) + " Pa)");
  spec_.w_bc = s.w_bc;
  spec_.P = s.P;
  spec_.body_force = s.body_force;
  derive_loads();
}

// What the residual takes from the wall values and the pressure: the per-face conditions, the
// rate pressure max(P, P_min), the stress weights and the face pressures.
void AntiPlaneModel::derive_loads() {
  wbc_ = grid_.flatten(spec_.w_bc);
  const int nc = cells();
  P_eff_.resize(nc);
  s_.resize(nc);
  wx_.resize(nc);
  wy_.resize(nc);
  for (int c = 0; c < nc; ++c) {
    P_eff_[c] = std::max(spec_.P[c], spec_.P_min);
    s_[c] = rheology::rate_to_inertial(spec_.material, P_eff_[c]);
    // mu = tau/P with the unfloored P (pressure.floor = inertial) or with max(P, P_min) (full)
    const double P_mu = spec_.floor_everywhere ? P_eff_[c] : spec_.P[c];
    wx_[c] = grid_.stress_weight_x(c) / P_mu;
    wy_[c] = one_dimensional() ? 0.0 : grid_.stress_weight_y(c) / P_mu;
  }
  set_face_pressures();
  if (std::none_of(wbc_.begin(), wbc_.end(), [](const VelocityBC& b) { return b.kind == VelocityBC::velocity; }))
    throw InputError("at least one wall must prescribe the velocity (otherwise w is defined only up to a constant)");
}

void AntiPlaneModel::validate() const {
  const std::size_t nc = cells();
  auto need = [](std::size_t got, std::size_t want, const std::string& what) {
    if (got != want)
      throw std::invalid_argument("AntiPlaneModel: " + what + " has " + std::to_string(got) + " entries, not " +
                                  std::to_string(want));
  };
  need(spec_.P.size(), nc, "P");
  if (!spec_.body_force.empty()) need(spec_.body_force.size(), nc, "body_force");
  if (!spec_.g_source.empty()) need(spec_.g_source.size(), nc, "g_source");
  const char* names[] = {"x_lo", "x_hi", "y_lo", "y_hi"};
  for (Boundary b : all_boundaries) {
    const std::size_t n = grid_.boundary_size(b);
    need(spec_.w_bc[b].size(), n, std::string("w_bc.") + names[static_cast<int>(b)]);
    need(spec_.g_bc[b].size(), n, std::string("g_bc.") + names[static_cast<int>(b)]);
  }
  if (spec_.geometry == Geometry::axisymmetric && grid_.x_axis().lo() <= 0.0)
    throw InputError("axisymmetric grid must start at r > 0 (a shaft or an inner wall); got r = " +
                     std::to_string(grid_.x_axis().lo()));
  for (std::size_t c = 0; c < nc; ++c)
    if (!(spec_.P[c] > 0.0) || !std::isfinite(spec_.P[c]))
      throw InputError("pressure must be positive in every cell (cell " + std::to_string(c) + " has P = " +
                       std::to_string(spec_.P[c]) + " Pa): set pressure.P_top > 0 or turn gravity on");
}

// As the fluidity row holds A^2 d^2 lap(g)/g, whose terms A^2 d^2 a_f/(h_f V) (g_nb/g - 1) grow as
// 1/h^2 and cancel, a change of ln g by one ulp moves the row by about that coefficient times the
// ulp. The row is therefore measured against 1 + A^2 d^2 sum_f a_f/(h_f V) (its diagonal
// coefficient), so the residual tolerance means the same on fine and strongly stretched grids.
void AntiPlaneModel::residual_scales(double* s) const {
  const Material& m = spec_.material;
  const double A2d2 = m.A * m.A * m.d * m.d;
  for (int c = 0; c < cells(); ++c) {
    s[iw(c)] = spec_.w_scale;
    s[iu(c)] = 1.0 + A2d2 * laplacian_diagonal(grid_, gbc_, c);
  }
}

void AntiPlaneModel::sparsity(std::vector<long>& row_ptr, std::vector<long>& cols) const {
  row_ptr.assign(1, 0);
  cols.clear();
  const auto& faces = grid_.faces();
  for (int c = 0; c < cells(); ++c) {
    std::vector<int> nb{c};
    for (int k = 0; k < grid_.faces_per_cell(); ++k) {
      const int o = faces[grid_.cell_faces(c)[k]].other(c);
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

// The pressure of the momentum coefficients at every face (docs/model.md section 6): linear
// between the centres of an interior face, extrapolated linearly to a wall, so exact for the
// hydrostatic pressure (linear in depth) on any grid. Centre pressures in a harmonic mean would
// be first order where P vanishes at a free surface: centre values h/2 and 3h/2 (in units of the
// pressure gradient) give 3h/4 at the top interior face instead of h. At a wall the extrapolated
// value is kept at least half the cell's pressure, the pressure midway between a wall where P
// vanishes and the centre, so the wall coefficient stays positive (a moving top wall at P_top = 0).
void AntiPlaneModel::set_face_pressures() {
  P_face_ = face_values(grid_, spec_.P);
  const auto& faces = grid_.faces();
  for (std::size_t k = 0; k < faces.size(); ++k) {
    const Face& F = faces[k];
    if (!F.interior()) P_face_[k] = std::max(P_face_[k], 0.5 * spec_.P[F.L >= 0 ? F.L : F.R]);
    // the full floor: P/g with max(P, P_min) at every face
    if (spec_.floor_everywhere) P_face_[k] = std::max(P_face_[k], spec_.P_min);
  }
}

// Interior faces: the harmonic average of P/g with the face pressure, G P_f / (d_L g_L + d_R g_R);
// wall faces: G P_f / (g d), the one-sided difference.
FaceCoefficient AntiPlaneModel::coefficient(const Face& F, double gL, double gR) const {
  const double Pf = P_face_[F.id];
  if (F.interior()) return harmonic_coefficient(F.G * Pf, F.dL * gL, F.dR * gR);
  if (wbc_[F.bnd].kind != VelocityBC::velocity) return {};  // traction or free: no coefficient
  if (F.L < 0) {
    const double c = wall_coefficient(F.G, Pf, gR, F.dR);
    return {c, 0.0, -c};
  }
  const double c = wall_coefficient(F.G, Pf, gL, F.dL);
  return {c, -c, 0.0};
}

AntiPlaneModel::FaceFlux AntiPlaneModel::face_flux(const Face& F, const double* y, double gL, double gR) const {
  FaceFlux X;
  const FaceCoefficient k = coefficient(F, gL, gR);
  X.c = k.c;
  X.dcL = k.dcL;
  X.dcR = k.dcR;
  if (F.interior()) {
    const double dw = y[iw(F.R)] - y[iw(F.L)];
    X.phi = k.c * dw;
    X.dwL = -k.c;
    X.dwR = k.c;
    X.duL = k.dcL * dw;
    X.duR = k.dcR * dw;
    return X;
  }
  const bool low_end = F.L < 0;  // the cell is on the high side of this face
  const VelocityBC& bc = wbc_[F.bnd];
  if (bc.kind == VelocityBC::velocity) {
    // dw/dn at the wall from the one-sided difference
    if (low_end) {
      X.phi = k.c * (y[iw(F.R)] - bc.value);
      X.dwR = k.c;
      X.duR = -X.phi;
    } else {
      X.phi = k.c * (bc.value - y[iw(F.L)]);
      X.dwL = -k.c;
      X.duL = -X.phi;
    }
  } else if (bc.kind == VelocityBC::traction) {
    X.phi = F.trac * (low_end ? -bc.value : bc.value);  // tau = -t on a low wall, +t on a high wall
  }  // free: Phi = 0
  return X;
}

void AntiPlaneModel::evaluate(const double* y, State& s, bool with_mu) const {
  const int nc = cells();
  s.g.resize(nc);
  for (int c = 0; c < nc; ++c) s.g[c] = std::exp(y[iu(c)]);
  const auto& faces = grid_.faces();
  s.ff.resize(faces.size());
  for (std::size_t k = 0; k < faces.size(); ++k) {
    const Face& F = faces[k];
    s.ff[k] = face_flux(F, y, F.L >= 0 ? s.g[F.L] : 0.0, F.R >= 0 ? s.g[F.R] : 0.0);
  }
  if (!with_mu) return;
  s.e.resize(nc);
  const bool two_d = !grid_.one_dimensional();
  const double eps2 = spec_.mu_eps * spec_.mu_eps;
  for (int c = 0; c < nc; ++c) {
    const auto& cf = grid_.cell_faces(c);
    CellEval& E = s.e[c];
    E.g = s.g[c];
    E.qx = wx_[c] * (s.ff[cf[0]].phi + s.ff[cf[1]].phi);
    E.qy = two_d ? wy_[c] * (s.ff[cf[2]].phi + s.ff[cf[3]].phi) : 0.0;
    E.mu = std::sqrt(E.qx * E.qx + E.qy * E.qy + eps2);
    E.I = s_[c] * E.mu * E.g;
  }
}

int AntiPlaneModel::residual(double /*t*/, const double* y, const double* yp, double* Fout) const {
  State st;
  evaluate(y, st);
  const Material& m = spec_.material;
  const double A2d2 = m.A * m.A * m.d * m.d;
  const bool reduced = spec_.form == Form::reduced;
  const int nf = grid_.faces_per_cell();
  for (int c = 0; c < cells(); ++c) {
    const auto& cf = grid_.cell_faces(c);
    double N = 0.0, D = 0.0;
    for (int k = 0; k < nf; ++k) {
      N += slot_sign[k] * st.ff[cf[k]].phi;
      D += st.ff[cf[k]].c;
    }
    if (!spec_.body_force.empty()) N += spec_.body_force[c] * grid_.momentum_volume(c);
    Fout[iw(c)] = N / D;
    // t0 u': the time derivative of the dynamic form; in the (steady) reduced form only a
    // pseudo-time for continuation, never integrated by IDA.
    const CellEval& E = st.e[c];
    double Fg = -A2d2 * laplacian_over_g(grid_, gbc_, st.g.data(), c).value + m.t0 * (yp ? yp[iu(c)] : 0.0);
    Fg += rheology::fluidity_local_term(m, reduced, E.mu, E.I).value;
    if (!spec_.g_source.empty()) Fg -= spec_.g_source[c] / E.g;
    Fout[iu(c)] = Fg;
  }
  for (long k = 0; k < size(); ++k)
    if (!std::isfinite(Fout[k])) return 1;
  return 0;
}

// Per cell: slot 0 is the cell itself, slot k + 1 the neighbour across face slot k. The momentum
// row F = N/D has dF/dw_c = -1 by construction (the sum of the coefficients over itself),
// dF/dw_nb = c/D and dF/du = (dN/du - F dD/du)/D; the fluidity row depends on w and u through mu
// (the face fluxes), on u through I and the Laplacian.
int AntiPlaneModel::jacobian(double /*t*/, double cj, const double* y, const double* /*yp*/, JacobianSink& J) const {
  State st;
  evaluate(y, st);
  const Material& m = spec_.material;
  const double A2d2 = m.A * m.A * m.d * m.d;
  const bool reduced = spec_.form == Form::reduced;
  const auto& faces = grid_.faces();
  const int nf = grid_.faces_per_cell();
  for (int c = 0; c < cells(); ++c) {
    const auto& cf = grid_.cell_faces(c);
    int cellof[5] = {c, -1, -1, -1, -1};
    // derivatives of each face flux and coefficient wrt (w, u) of this cell [0] and the other one [1]
    double dphi_w[4][2], dphi_u[4][2], dc_u[4][2];
    double N = 0.0, D = 0.0;
    for (int k = 0; k < nf; ++k) {
      const Face& F = faces[cf[k]];
      const FaceFlux& X = st.ff[cf[k]];
      cellof[k + 1] = F.other(c);
      const bool self_is_L = F.L == c;
      dphi_w[k][0] = self_is_L ? X.dwL : X.dwR;
      dphi_w[k][1] = self_is_L ? X.dwR : X.dwL;
      dphi_u[k][0] = self_is_L ? X.duL : X.duR;
      dphi_u[k][1] = self_is_L ? X.duR : X.duL;
      dc_u[k][0] = self_is_L ? X.dcL : X.dcR;
      dc_u[k][1] = self_is_L ? X.dcR : X.dcL;
      N += slot_sign[k] * X.phi;
      D += X.c;
    }
    if (!spec_.body_force.empty()) N += spec_.body_force[c] * grid_.momentum_volume(c);
    const double Fw = N / D;
    double mw_w[5] = {0, 0, 0, 0, 0}, mw_u[5] = {0, 0, 0, 0, 0};
    for (int k = 0; k < nf; ++k) {
      mw_w[0] += slot_sign[k] * dphi_w[k][0] / D;
      mw_w[k + 1] += slot_sign[k] * dphi_w[k][1] / D;
      mw_u[0] += (slot_sign[k] * dphi_u[k][0] - Fw * dc_u[k][0]) / D;
      mw_u[k + 1] += (slot_sign[k] * dphi_u[k][1] - Fw * dc_u[k][1]) / D;
    }
    // fluidity row
    const CellEval& E = st.e[c];
    const rheology::LocalTerm lt = rheology::fluidity_local_term(m, reduced, E.mu, E.I);
    const double sg = s_[c] * E.g;  // dI = s g (dmu + mu du_c)
    const double dFdmu = lt.d_mu + lt.d_I * sg;
    double gw[5] = {0, 0, 0, 0, 0}, gu[5] = {0, 0, 0, 0, 0};
    for (int k = 0; k < nf; ++k) {
      const double wq = (k < 2 ? wx_[c] * E.qx : wy_[c] * E.qy) / E.mu;  // dmu/dphi_k
      gw[0] += dFdmu * wq * dphi_w[k][0];
      gw[k + 1] += dFdmu * wq * dphi_w[k][1];
      gu[0] += dFdmu * wq * dphi_u[k][0];
      gu[k + 1] += dFdmu * wq * dphi_u[k][1];
    }
    gu[0] += lt.d_I * sg * E.mu + cj * m.t0;
    if (!spec_.g_source.empty()) gu[0] += spec_.g_source[c] / E.g;
    const LaplacianRow lap = laplacian_over_g(grid_, gbc_, st.g.data(), c);
    gu[0] -= A2d2 * lap.d_self;
    for (int k = 0; k < nf; ++k) gu[k + 1] -= A2d2 * lap.d_nb[k];
    for (int k = 0; k <= nf; ++k) {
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

Fields AntiPlaneModel::fields(const double* y) const {
  State st;
  evaluate(y, st);
  const int nc = cells();
  Fields out;
  out.w.resize(nc);
  out.g = st.g;
  out.mu.resize(nc);
  out.gdot.resize(nc);
  out.I.resize(nc);
  out.xi.resize(nc);
  out.g_loc.resize(nc);
  for (int c = 0; c < nc; ++c) {
    const CellEval& E = st.e[c];
    out.w[c] = y[iw(c)];
    out.mu[c] = E.mu;
    out.gdot[c] = E.mu * E.g;
    out.I[c] = E.I;
    out.xi[c] = rheology::xi(spec_.material, E.mu);
    out.g_loc[c] = rheology::g_loc(spec_.material, E.mu, P_eff_[c]);
  }
  return out;
}

// In 1D the flux of every face follows from that of any one face and the body forces between
// (N_c = Phi_E - Phi_W + f V = 0), and the wall faces are where it is least well determined on a
// clustered grid: the velocity difference across a thin wall cell is tiny, so an error that the
// steady tolerance allows in w (ftol w_scale) is a large one in that difference. The boundary
// fluxes are therefore carried by that balance from the face where the flux is best determined: a
// traction or free wall (exact), else the face with the largest velocity difference.
BoundaryData<double> AntiPlaneModel::balanced_fluxes_1d(const double* y) const {
  const int n = cells();
  std::vector<const Face*> fx(n + 1);
  for (int c = 0; c < n; ++c) fx[c] = &grid_.faces()[grid_.cell_faces(c)[0]];
  fx[n] = &grid_.faces()[grid_.cell_faces(n - 1)[1]];
  std::vector<double> phi(n + 1);
  int anchor = -1;
  double best = -1.0;
  for (int f = 0; f <= n; ++f) {
    const Face& F = *fx[f];
    const FaceFlux X = face_flux(F, y, F.L >= 0 ? std::exp(y[iu(F.L)]) : 0.0, F.R >= 0 ? std::exp(y[iu(F.R)]) : 0.0);
    phi[f] = X.phi;
    if (!F.interior() && wbc_[F.bnd].kind != VelocityBC::velocity) {
      anchor = f;  // the wall traction itself
      best = INFINITY;
    } else if (const double dw = X.c > 0.0 ? std::abs(X.phi / X.c) : 0.0; dw > best) {
      anchor = f;
      best = dw;
    }
  }
  auto body = [&](int c) { return spec_.body_force.empty() ? 0.0 : spec_.body_force[c] * grid_.momentum_volume(c); };
  double lo = phi[anchor], hi = phi[anchor];
  for (int c = 0; c < anchor; ++c) lo += body(c);
  for (int c = anchor; c < n; ++c) hi -= body(c);
  BoundaryData<double> out;
  out[Boundary::x_lo] = {lo};
  out[Boundary::x_hi] = {hi};
  return out;
}

BoundaryData<double> AntiPlaneModel::boundary_fluxes(const double* y) const {
  if (one_dimensional()) return balanced_fluxes_1d(y);
  BoundaryData<double> out;
  for (Boundary b : all_boundaries) {
    out[b].resize(grid_.boundary_size(b));
    for (int k = 0; k < grid_.boundary_size(b); ++k) {
      const Face& F = grid_.faces()[grid_.boundary_face(b, k)];
      const double gL = F.L >= 0 ? std::exp(y[iu(F.L)]) : 0.0, gR = F.R >= 0 ? std::exp(y[iu(F.R)]) : 0.0;
      out[b][k] = face_flux(F, y, gL, gR).phi;
    }
  }
  return out;
}

double AntiPlaneModel::boundary_shear_stress(const double* y, Boundary b, int k) const {
  const Face& F = grid_.faces()[grid_.boundary_face(b, k)];
  if (one_dimensional()) return balanced_fluxes_1d(y)[b][k] / F.trac;
  const double gL = F.L >= 0 ? std::exp(y[iu(F.L)]) : 0.0, gR = F.R >= 0 ? std::exp(y[iu(F.R)]) : 0.0;
  return face_flux(F, y, gL, gR).phi / F.trac;
}

// The momentum balance A w = b for the fluidity of y: A holds minus the sum of the coefficients
// on the diagonal and the face coefficients off it; b the wall terms and the body force.
void AntiPlaneModel::solve_momentum(double* y) const {
  const int nc = cells();
  const auto& faces = grid_.faces();
  std::vector<double> g(nc), diag(nc, 0.0), rhs(nc, 0.0), coef(faces.size(), 0.0);
  for (int c = 0; c < nc; ++c) g[c] = std::exp(y[iu(c)]);
  for (std::size_t k = 0; k < faces.size(); ++k) {
    const Face& F = faces[k];
    const double cf = coefficient(F, F.L >= 0 ? g[F.L] : 0.0, F.R >= 0 ? g[F.R] : 0.0).c;
    if (F.interior()) {
      coef[k] = cf;
      diag[F.L] -= cf;
      diag[F.R] -= cf;
      continue;
    }
    const int cc = F.L < 0 ? F.R : F.L;
    const VelocityBC& bc = wbc_[F.bnd];
    if (bc.kind == VelocityBC::velocity) {
      diag[cc] -= cf;
      rhs[cc] -= cf * bc.value;
    } else if (bc.kind == VelocityBC::traction) {
      rhs[cc] -= F.trac * bc.value;
    }
  }
  if (!spec_.body_force.empty())
    for (int c = 0; c < nc; ++c) rhs[c] -= spec_.body_force[c] * grid_.momentum_volume(c);
  if (grid_.one_dimensional()) {
    // Thomas algorithm (diagonally dominant with at least one velocity wall); the coefficient
    // below the diagonal of row i is that of face i (W), above it that of face i + 1 (E).
    for (int i = 1; i < nc; ++i) {
      const double mult = coef[i] / diag[i - 1];
      diag[i] -= mult * coef[i];
      rhs[i] -= mult * rhs[i - 1];
    }
    y[iw(nc - 1)] = rhs[nc - 1] / diag[nc - 1];
    for (int i = nc - 2; i >= 0; --i) y[iw(i)] = (rhs[i] - coef[i + 1] * y[iw(i + 1)]) / diag[i];
    return;
  }
  // 2D: -A is symmetric positive definite (a velocity wall somewhere): sparse Cholesky (LDLT).
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(nc + 2 * faces.size());
  for (int c = 0; c < nc; ++c) t.emplace_back(c, c, -diag[c]);
  for (std::size_t k = 0; k < faces.size(); ++k)
    if (faces[k].interior()) {
      t.emplace_back(faces[k].L, faces[k].R, -coef[k]);
      t.emplace_back(faces[k].R, faces[k].L, -coef[k]);
    }
  Eigen::SparseMatrix<double> M(nc, nc);
  M.setFromTriplets(t.begin(), t.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(M);
  Eigen::VectorXd b(nc);
  for (int c = 0; c < nc; ++c) b[c] = -rhs[c];
  const Eigen::VectorXd w = ldlt.solve(b);
  if (ldlt.info() != Eigen::Success) throw SolverError("momentum solve: factorisation failed");
  for (int c = 0; c < nc; ++c) y[iw(c)] = w[c];
}

std::vector<double> prolong(const AntiPlaneModel& coarse, const std::vector<double>& yc, const AntiPlaneModel& fine) {
  const int nc = coarse.cells();
  std::vector<double> w(nc), u(nc);
  for (int c = 0; c < nc; ++c) {
    w[c] = yc[AntiPlaneModel::iw(c)];
    u[c] = yc[AntiPlaneModel::iu(c)];
  }
  std::vector<double> y(fine.size());
  const auto& xs = coarse.x_axis().centres();
  const auto& ys = coarse.y_axis().centres();
  for (int j = 0; j < fine.ny(); ++j)
    for (int i = 0; i < fine.nx(); ++i) {
      const int c = fine.cell(i, j);
      const double x = fine.x_axis().centres()[i], yy = fine.y_axis().centres()[j];
      y[AntiPlaneModel::iw(c)] = bilinear(xs, ys, w, x, yy, true);
      y[AntiPlaneModel::iu(c)] = bilinear(xs, ys, u, x, yy, true);
    }
  return y;
}

}  // namespace ngf
