// The anti-plane NGF residual and its analytic Jacobian on a 1D cell-centred grid.
//
// Unknowns, interleaved so that the Jacobian is banded (lower = upper = 3):
//   y[2i] = w_i (velocity, algebraic), y[2i+1] = u_i = ln g_i (fluidity, differential).
//
// Momentum (row 2i), divided by the sum of its face coefficients so that it reads in velocity
// units whatever P/g is (P/g spans as many decades as g):
//   F_w = [ sum_faces c_f (w_nb - w_i) + traction terms + f V ] / sum_faces c_f
// with c_f = a_f / (d_L g_L/P_L + d_R g_R/P_R): the harmonic face average of P/g, exact for a
// piecewise-constant coefficient and right across still zones where g is tiny.
//
// Fluidity (row 2i+1), divided by g_i, dynamic form:
//   F_g = t0 u' - A^2 d^2 lap(g)/g + mu_s - mu + b I^alpha
// reduced form:
//   F_g = -A^2 d^2 lap(g)/g + (mu_s - mu)                           mu <= mu_s
//   F_g = -A^2 d^2 lap(g)/g + alpha (mu - mu_s)(1 - I_loc(mu)/I)    mu >  mu_s
// where mu = tau/P = gdot/g and I = gdot sqrt(rho d^2 / max(P, P_min)), gdot = mu g. The
// cell-centre shear stress is the mean of the two face momentum fluxes (see evaluate()). The
// stress ratio is regularised as mu = sqrt(q^2 + mu_eps^2), q the signed tau/P: a floor on the
// stress ratio rather than on gdot, since a floor on gdot would create an artificial stress
// ratio gdot_eps/g where g is tiny.
#include "ngf/model/antiplane_model.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "ngf/errors.hpp"

namespace ngf {

namespace {
constexpr double nan_value = std::numeric_limits<double>::quiet_NaN();
}

struct AntiPlaneModel::Eval {
  double g = 0;
  // mu and its derivatives wrt w_{i-1}, w_i, w_{i+1} and u_{i-1}, u_i, u_{i+1}
  double mu = 0, dmudw[3] = {0, 0, 0}, dmudu[3] = {0, 0, 0};
  double I = 0;
};

AntiPlaneModel::AntiPlaneModel(AntiPlaneSpec spec) : spec_(std::move(spec)), axis_(spec_.axis) {
  n_ = axis_.n();
  const auto& xf = axis_.faces();
  x_ = axis_.centres();
  if (static_cast<int>(spec_.P.size()) != n_) throw std::invalid_argument("AntiPlaneModel: P has wrong size");
  if (!spec_.body_force.empty() && static_cast<int>(spec_.body_force.size()) != n_)
    throw std::invalid_argument("AntiPlaneModel: body_force has wrong size");
  if (!spec_.g_source.empty() && static_cast<int>(spec_.g_source.size()) != n_)
    throw std::invalid_argument("AntiPlaneModel: g_source has wrong size");
  const bool axi = spec_.geometry == Geometry::axisymmetric;
  if (axi && axis_.lo() <= 0.0)
    throw InputError("axisymmetric grid must start at r > 0 (an inner wall); got r = " +
                     std::to_string(axis_.lo()));
  if (spec_.w_lo.kind != VelocityBC::velocity && spec_.w_hi.kind != VelocityBC::velocity)
    throw InputError("at least one wall must prescribe the velocity (otherwise w is defined only up to a constant)");
  P_eff_.resize(n_);
  s_.resize(n_);
  metric_.resize(n_);
  for (int i = 0; i < n_; ++i) {
    if (!(spec_.P[i] > 0.0) || !std::isfinite(spec_.P[i]))
      throw InputError("pressure must be positive in every cell (cell " + std::to_string(i) +
                       " has P = " + std::to_string(spec_.P[i]) +
                       " Pa): set pressure.P_top > 0 or turn gravity on");
    P_eff_[i] = std::max(spec_.P[i], spec_.P_min);
    s_[i] = rheology::rate_to_inertial(spec_.material, P_eff_[i]);
    metric_[i] = axi ? x_[i] : 1.0;
  }
  am_.resize(n_ + 1);
  at_.resize(n_ + 1);
  ag_.resize(n_ + 1);
  for (int f = 0; f <= n_; ++f) {
    const double r = xf[f];
    am_[f] = axi ? r * r * r : 1.0;
    at_[f] = axi ? r * r : 1.0;
    ag_[f] = axi ? r : 1.0;
  }
  Vg_.resize(n_);
  Vm_.resize(n_);
  for (int i = 0; i < n_; ++i) {
    Vm_[i] = xf[i + 1] - xf[i];
    Vg_[i] = axi ? 0.5 * (xf[i + 1] * xf[i + 1] - xf[i] * xf[i]) : Vm_[i];
  }
}

// The fluidity row holds A^2 d^2 lap(g)/g, whose terms A^2 d^2 a_f/(h_f V) (g_nb/g - 1) grow as
// 1/h^2 and cancel: a change of ln g by one ulp moves the row by about that coefficient times the
// ulp. The row is therefore measured against 1 + A^2 d^2 sum_f a_f/(h_f V) (its diagonal
// coefficient), so the residual tolerance means the same on fine and strongly stretched grids.
void AntiPlaneModel::residual_scales(double* s) const {
  const auto& xf = axis_.faces();
  const Material& mat = spec_.material;
  const double A2d2 = mat.A * mat.A * mat.d * mat.d;
  for (int i = 0; i < n_; ++i) {
    s[iw(i)] = spec_.w_scale;
    double c = 0.0;
    if (i > 0) c += ag_[i] / (x_[i] - x_[i - 1]);
    if (i + 1 < n_) c += ag_[i + 1] / (x_[i + 1] - x_[i]);
    if (i == 0 && spec_.g_lo.kind == FluidityBC::dirichlet) c += ag_[0] / (x_[0] - xf[0]);
    if (i == n_ - 1 && spec_.g_hi.kind == FluidityBC::dirichlet) c += ag_[n_] / (xf[n_] - x_[i]);
    s[iu(i)] = 1.0 + A2d2 * c / Vg_[i];
  }
}

// The stress ratio at the cell centres from the momentum fluxes, with derivatives.
// Face flux Phi_f = a_f (P/g)_f dw/dx (a = 1, or r^3 in torque balance); the shear stress at a
// cell centre is the mean of its two face fluxes over a(x_i) (1 or r_i^2), and mu = tau/P.
// Taking mu from the fluxes rather than from a velocity gradient over g makes it exact where the
// discrete momentum balance makes the flux exact (uniform, linear in x, or 1/r^2 profiles in
// 1D), even where g varies on the scale of a cell (a free surface, the edge of a still zone).
void AntiPlaneModel::evaluate(const double* y, std::vector<Eval>& e) const {
  e.resize(n_);
  const auto& xf = axis_.faces();
  const bool axi = spec_.geometry == Geometry::axisymmetric;
  for (int i = 0; i < n_; ++i) e[i] = Eval{std::exp(y[iu(i)])};
  // Face f: Phi_f and its derivatives wrt w and u of the cells left (f-1) and right (f).
  struct FaceFlux {
    double phi = 0, dwl = 0, dwr = 0, dul = 0, dur = 0;
  };
  std::vector<FaceFlux> ff(n_ + 1);
  for (int f = 1; f < n_; ++f) {
    const int l = f - 1, r = f;
    const double tl = (xf[f] - x_[l]) * e[l].g / spec_.P[l];
    const double tr = (x_[r] - xf[f]) * e[r].g / spec_.P[r];
    const double c = am_[f] / (tl + tr);
    const double dw = y[iw(r)] - y[iw(l)];
    ff[f] = {c * dw, -c, c, -c * tl / (tl + tr) * dw, -c * tr / (tl + tr) * dw};
  }
  const VelocityBC* bcs[2] = {&spec_.w_lo, &spec_.w_hi};
  for (int side = 0; side < 2; ++side) {
    const int f = side == 0 ? 0 : n_, cell = side == 0 ? 0 : n_ - 1;
    const VelocityBC& bc = *bcs[side];
    FaceFlux& F = ff[f];
    if (bc.kind == VelocityBC::velocity) {
      const double c = am_[f] * spec_.P[cell] / (e[cell].g * std::abs(x_[cell] - xf[f]));
      // dw/dx at the wall from the one-sided difference; dc/du_cell = -c
      const double dw = side == 0 ? y[iw(cell)] - bc.value : bc.value - y[iw(cell)];
      F.phi = c * dw;
      if (side == 0) {
        F.dwr = c;
        F.dur = -F.phi;
      } else {
        F.dwl = -c;
        F.dul = -F.phi;
      }
    } else if (bc.kind == VelocityBC::traction) {
      F.phi = at_[f] * (side == 0 ? -bc.value : bc.value);  // tau_xy = -t (low wall), +t (high wall)
    }  // free: Phi = 0
  }
  for (int i = 0; i < n_; ++i) {
    Eval& E = e[i];
    const FaceFlux& L = ff[i];
    const FaceFlux& R = ff[i + 1];
    const double th = (x_[i] - xf[i]) / (xf[i + 1] - xf[i]);
    const double wl = 1.0 - th, wr = th;
    const double scale = 1.0 / ((axi ? x_[i] * x_[i] : 1.0) * spec_.P[i]);
    const double q = scale * (wl * L.phi + wr * R.phi);  // signed tau/P
    E.mu = std::sqrt(q * q + spec_.mu_eps * spec_.mu_eps);
    const double dq = q / E.mu * scale;  // dmu / dPhi_i
    // neighbours: k = 0 -> cell i-1, 1 -> cell i, 2 -> cell i+1
    E.dmudw[0] = dq * wl * L.dwl;
    E.dmudw[1] = dq * (wl * L.dwr + wr * R.dwl);
    E.dmudw[2] = dq * wr * R.dwr;
    E.dmudu[0] = dq * wl * L.dul;
    E.dmudu[1] = dq * (wl * L.dur + wr * R.dul);
    E.dmudu[2] = dq * wr * R.dur;
    E.I = s_[i] * E.mu * E.g;
  }
}

int AntiPlaneModel::residual(double /*t*/, const double* y, const double* yp, double* F) const {
  std::vector<Eval> e;
  evaluate(y, e);
  const Material& mat = spec_.material;
  const double A2d2 = mat.A * mat.A * mat.d * mat.d;
  const auto& xf = axis_.faces();
  // Momentum.
  std::vector<double> N(n_, 0.0), D(n_, 0.0);
  for (int f = 1; f < n_; ++f) {
    const int l = f - 1, r = f;
    const double S = (xf[f] - x_[l]) * e[l].g / spec_.P[l] + (x_[r] - xf[f]) * e[r].g / spec_.P[r];
    const double c = am_[f] / S;
    const double flux = c * (y[iw(r)] - y[iw(l)]);
    N[l] += flux;
    N[r] -= flux;
    D[l] += c;
    D[r] += c;
  }
  auto wall = [&](const VelocityBC& bc, int f, int cell) {
    if (bc.kind == VelocityBC::velocity) {
      const double c = am_[f] * spec_.P[cell] / (e[cell].g * std::abs(x_[cell] - xf[f]));
      N[cell] += c * (bc.value - y[iw(cell)]);
      D[cell] += c;
    } else if (bc.kind == VelocityBC::traction) {
      N[cell] += at_[f] * bc.value;
    }
  };
  wall(spec_.w_lo, 0, 0);
  wall(spec_.w_hi, n_, n_ - 1);
  for (int i = 0; i < n_; ++i) {
    if (!spec_.body_force.empty()) N[i] += spec_.body_force[i] * Vm_[i];
    F[iw(i)] = N[i] / D[i];
  }
  // Fluidity.
  for (int i = 0; i < n_; ++i) {
    double L = 0.0;
    if (i > 0) L += ag_[i] * (e[i - 1].g / e[i].g - 1.0) / (x_[i] - x_[i - 1]);
    if (i + 1 < n_) L += ag_[i + 1] * (e[i + 1].g / e[i].g - 1.0) / (x_[i + 1] - x_[i]);
    if (i == 0 && spec_.g_lo.kind == FluidityBC::dirichlet)
      L += ag_[0] * (spec_.g_lo.value / e[i].g - 1.0) / (x_[0] - xf[0]);
    if (i == n_ - 1 && spec_.g_hi.kind == FluidityBC::dirichlet)
      L += ag_[n_] * (spec_.g_hi.value / e[i].g - 1.0) / (xf[n_] - x_[i]);
    L /= Vg_[i];
    const double mu = e[i].mu, I = e[i].I;
    // t0 u': the time derivative of the dynamic form; in the (steady) reduced form only a
    // pseudo-time for continuation, never integrated by IDA.
    double Fg = -A2d2 * L + mat.t0 * (yp ? yp[iu(i)] : 0.0);
    Fg += rheology::fluidity_local_term(mat, spec_.form == Form::reduced, mu, I).value;
    if (!spec_.g_source.empty()) Fg -= spec_.g_source[i] / e[i].g;
    F[iu(i)] = Fg;
  }
  for (long k = 0; k < size(); ++k)
    if (!std::isfinite(F[k])) return 1;
  return 0;
}

int AntiPlaneModel::jacobian(double /*t*/, double cj, const double* y, const double* /*yp*/,
                             JacobianSink& J) const {
  std::vector<Eval> e;
  evaluate(y, e);
  const Material& mat = spec_.material;
  const double A2d2 = mat.A * mat.A * mat.d * mat.d;
  const auto& xf = axis_.faces();

  // Momentum rows: F = N/D; dF/dw_i = -1, dF/dw_nb = c/D, dF/du_j = (dN/du_j - F dD/du_j)/D.
  std::vector<double> N(n_, 0.0), D(n_, 0.0);
  struct FaceC {
    double c = 0, dcl = 0, dcr = 0;  // coefficient and its derivatives wrt u_left, u_right
  };
  std::vector<FaceC> fc(n_ + 1);
  for (int f = 1; f < n_; ++f) {
    const int l = f - 1, r = f;
    const double tl = (xf[f] - x_[l]) * e[l].g / spec_.P[l];
    const double tr = (x_[r] - xf[f]) * e[r].g / spec_.P[r];
    const double c = am_[f] / (tl + tr);
    fc[f] = {c, -c * tl / (tl + tr), -c * tr / (tl + tr)};
    const double flux = c * (y[iw(r)] - y[iw(l)]);
    N[l] += flux;
    N[r] -= flux;
    D[l] += c;
    D[r] += c;
  }
  double cb[2] = {0, 0};
  const VelocityBC* bcs[2] = {&spec_.w_lo, &spec_.w_hi};
  for (int side = 0; side < 2; ++side) {
    const int f = side == 0 ? 0 : n_, cell = side == 0 ? 0 : n_ - 1;
    const VelocityBC& bc = *bcs[side];
    if (bc.kind == VelocityBC::velocity) {
      cb[side] = am_[f] * spec_.P[cell] / (e[cell].g * std::abs(x_[cell] - xf[f]));
      N[cell] += cb[side] * (bc.value - y[iw(cell)]);
      D[cell] += cb[side];
    } else if (bc.kind == VelocityBC::traction) {
      N[cell] += at_[f] * bc.value;
    }
  }
  for (int i = 0; i < n_; ++i)
    if (!spec_.body_force.empty()) N[i] += spec_.body_force[i] * Vm_[i];
  for (int i = 0; i < n_; ++i) {
    const double Fi = N[i] / D[i];
    const long row = iw(i);
    J.add(row, iw(i), -1.0);
    double dNdu[3] = {0, 0, 0}, dDdu[3] = {0, 0, 0};  // wrt u_{i-1}, u_i, u_{i+1}
    if (i > 0) {  // face i between i-1 (left) and i
      const FaceC& F = fc[i];
      J.add(row, iw(i - 1), F.c / D[i]);
      const double dw = y[iw(i - 1)] - y[iw(i)];
      dNdu[0] += F.dcl * dw;
      dNdu[1] += F.dcr * dw;
      dDdu[0] += F.dcl;
      dDdu[1] += F.dcr;
    }
    if (i + 1 < n_) {  // face i+1 between i and i+1 (right)
      const FaceC& F = fc[i + 1];
      J.add(row, iw(i + 1), F.c / D[i]);
      const double dw = y[iw(i + 1)] - y[iw(i)];
      dNdu[1] += F.dcl * dw;
      dNdu[2] += F.dcr * dw;
      dDdu[1] += F.dcl;
      dDdu[2] += F.dcr;
    }
    for (int side = 0; side < 2; ++side) {
      const int cell = side == 0 ? 0 : n_ - 1;
      if (i != cell || bcs[side]->kind != VelocityBC::velocity) continue;
      // c_b = a P/(g d): dc_b/du_i = -c_b
      dNdu[1] += -cb[side] * (bcs[side]->value - y[iw(i)]);
      dDdu[1] += -cb[side];
    }
    for (int k = 0; k < 3; ++k) {
      const int j = i - 1 + k;
      if (j < 0 || j >= n_) continue;
      J.add(row, iu(j), (dNdu[k] - Fi * dDdu[k]) / D[i]);
    }
  }

  // Fluidity rows.
  for (int i = 0; i < n_; ++i) {
    const long row = iu(i);
    const Eval& E = e[i];
    // lap(g)/g and its derivatives
    double dLdu[3] = {0, 0, 0};
    if (i > 0) {
      const double v = ag_[i] * (e[i - 1].g / E.g) / (x_[i] - x_[i - 1]) / Vg_[i];
      dLdu[0] += v;
      dLdu[1] -= v;
    }
    if (i + 1 < n_) {
      const double v = ag_[i + 1] * (e[i + 1].g / E.g) / (x_[i + 1] - x_[i]) / Vg_[i];
      dLdu[2] += v;
      dLdu[1] -= v;
    }
    if (i == 0 && spec_.g_lo.kind == FluidityBC::dirichlet)
      dLdu[1] -= ag_[0] * (spec_.g_lo.value / E.g) / (x_[0] - xf[0]) / Vg_[i];
    if (i == n_ - 1 && spec_.g_hi.kind == FluidityBC::dirichlet)
      dLdu[1] -= ag_[n_] * (spec_.g_hi.value / E.g) / (xf[n_] - x_[i]) / Vg_[i];
    // local part: dF/dmu and dF/dI
    const double mu = E.mu, I = E.I;
    const rheology::LocalTerm lt = rheology::fluidity_local_term(mat, spec_.form == Form::reduced, mu, I);
    const double dFdmu = lt.d_mu, dFdI = lt.d_I;
    const double sg = s_[i] * E.g;  // dI = s g (dmu + mu du_i)
    const double dFdmu_tot = dFdmu + dFdI * sg;
    for (int k = 0; k < 3; ++k) {
      const int j = i - 1 + k;
      if (j < 0 || j >= n_) continue;
      J.add(row, iw(j), dFdmu_tot * E.dmudw[k]);
      double v = -A2d2 * dLdu[k] + dFdmu_tot * E.dmudu[k];
      if (k == 1) {
        v += dFdI * sg * mu;
        if (!spec_.g_source.empty()) v += spec_.g_source[i] / E.g;
        v += cj * mat.t0;
      }
      J.add(row, iu(j), v);
    }
  }
  return 0;
}

void AntiPlaneModel::solve_momentum(double* y) const {
  const auto& xf = axis_.faces();
  std::vector<double> a(n_, 0.0), b(n_, 0.0), c(n_, 0.0), r(n_, 0.0), g(n_);
  for (int i = 0; i < n_; ++i) g[i] = std::exp(y[iu(i)]);
  for (int f = 1; f < n_; ++f) {
    const int l = f - 1, rr = f;
    const double cf = am_[f] / ((xf[f] - x_[l]) * g[l] / spec_.P[l] + (x_[rr] - xf[f]) * g[rr] / spec_.P[rr]);
    b[l] -= cf;
    c[l] += cf;
    b[rr] -= cf;
    a[rr] += cf;
  }
  const VelocityBC* bcs[2] = {&spec_.w_lo, &spec_.w_hi};
  for (int side = 0; side < 2; ++side) {
    const int f = side == 0 ? 0 : n_, cell = side == 0 ? 0 : n_ - 1;
    if (bcs[side]->kind == VelocityBC::velocity) {
      const double cb = am_[f] * spec_.P[cell] / (g[cell] * std::abs(x_[cell] - xf[f]));
      b[cell] -= cb;
      r[cell] -= cb * bcs[side]->value;
    } else if (bcs[side]->kind == VelocityBC::traction) {
      r[cell] -= at_[f] * bcs[side]->value;
    }
  }
  for (int i = 0; i < n_; ++i)
    if (!spec_.body_force.empty()) r[i] -= spec_.body_force[i] * Vm_[i];
  // Thomas algorithm (the matrix is diagonally dominant with at least one Dirichlet row).
  for (int i = 1; i < n_; ++i) {
    const double m = a[i] / b[i - 1];
    b[i] -= m * c[i - 1];
    r[i] -= m * r[i - 1];
  }
  y[iw(n_ - 1)] = r[n_ - 1] / b[n_ - 1];
  for (int i = n_ - 2; i >= 0; --i) y[iw(i)] = (r[i] - c[i] * y[iw(i + 1)]) / b[i];
}

Fields AntiPlaneModel::fields(const double* y) const {
  std::vector<Eval> e;
  evaluate(y, e);
  Fields out;
  const Material& mat = spec_.material;
  out.w.resize(n_);
  out.g.resize(n_);
  out.mu.resize(n_);
  out.gdot.resize(n_);
  out.I.resize(n_);
  out.xi.resize(n_);
  out.g_loc.resize(n_);
  for (int i = 0; i < n_; ++i) {
    out.w[i] = y[iw(i)];
    out.g[i] = e[i].g;
    out.mu[i] = e[i].mu;
    out.gdot[i] = e[i].mu * e[i].g;
    out.I[i] = e[i].I;
    out.xi[i] = rheology::xi(mat, e[i].mu);
    out.g_loc[i] = rheology::g_loc(mat, e[i].mu, P_eff_[i]);
  }
  return out;
}

double AntiPlaneModel::wall_flux(const double* y, int side) const {
  const int f = side == 0 ? 0 : n_, cell = side == 0 ? 0 : n_ - 1;
  const VelocityBC& bc = side == 0 ? spec_.w_lo : spec_.w_hi;
  const auto& xf = axis_.faces();
  switch (bc.kind) {
    case VelocityBC::velocity: {
      const double g = std::exp(y[iu(cell)]);
      const double c = am_[f] * spec_.P[cell] / (g * std::abs(x_[cell] - xf[f]));
      // a_f k dw/dx at the wall, dw/dx from the one-sided difference
      return side == 0 ? c * (y[iw(cell)] - bc.value) : c * (bc.value - y[iw(cell)]);
    }
    case VelocityBC::traction: return at_[f] * (side == 0 ? -bc.value : bc.value);
    case VelocityBC::free: return 0.0;
  }
  return nan_value;
}

double AntiPlaneModel::wall_shear_stress(const double* y, int side) const {
  const int f = side == 0 ? 0 : n_;
  return wall_flux(y, side) / at_[f];
}

}  // namespace ngf
