// Local (A = 0) solution of the 1D scenes (see include/ngf/scenes/local_limit.hpp). In 1D anti-plane
// flow the momentum balance fixes the stress profile up to one constant, so the local solution
// needs no nonlinear PDE solve: only a scalar root search when a wall speed is prescribed.
#include <algorithm>
#include <cmath>

#include "ngf/errors.hpp"
#include "ngf/scenes/local_limit.hpp"

namespace ngf {

namespace {

struct Profile {
  std::vector<double> w_faces, w, g, mu, gdot;
};

// What does not depend on the flux constant, computed once per solution (the wall-speed search
// evaluates the column some 30 times; on 1e6 cells rebuilding the grid each time cost seconds).
// The flux is Phi(x) = a(x) tau_xy(x) = Phi_hi + int_x^hi f.
struct Column {
  const ModelSpec& s;
  Axis axis;
  bool axi;
  std::vector<double> F_above;  // body-force integral from the centre of cell i to the high end

  explicit Column(const ModelSpec& spec) : s(spec), axis(spec.x_axis), axi(spec.geometry == Geometry::axisymmetric) {
    const int n = axis.n();
    const auto& xf = axis.faces();
    const auto& xc = axis.centres();
    F_above.assign(n, 0.0);
    if (s.body_force.empty()) return;
    double acc = 0.0;
    for (int i = n - 1; i >= 0; --i) {
      F_above[i] = acc + s.body_force[i] * (xf[i + 1] - xc[i]);
      acc += s.body_force[i] * (xf[i + 1] - xf[i]);
    }
  }

  // The local state of cell i under the flux phi_hi: stress ratio, g_loc, and dw/dx.
  void cell(int i, double phi_hi, double& mu, double& g, double& dwdx) const {
    const double x = axis.centres()[i];
    const double a = axi ? x * x : 1.0;
    const double tau = (phi_hi + F_above[i]) / a;
    const double P = s.P[i], Pr = std::max(P, s.P_min);
    mu = std::abs(tau) / (s.floor_everywhere ? Pr : P);
    g = rheology::g_loc(s.material, mu, Pr);
    dwdx = (tau >= 0 ? 1.0 : -1.0) * mu * g / (axi ? x : 1.0);
  }

  // The velocity of the wall opposite `fixed_side` (whose velocity is w_fixed), with no profile
  // stored; the same sums, in the same order, as profile().
  double far_wall_speed(double phi_hi, int fixed_side, double w_fixed) const {
    const int n = axis.n();
    const auto& xf = axis.faces();
    double w = w_fixed, mu, g, dwdx;
    for (int k = 0; k < n; ++k) {
      const int i = fixed_side == 0 ? k : n - 1 - k;
      cell(i, phi_hi, mu, g, dwdx);
      if (fixed_side == 0) w = w + dwdx * (xf[i + 1] - xf[i]);
      else w = w - dwdx * (xf[i + 1] - xf[i]);
    }
    return w;
  }

  // The velocity profile, integrated from the wall `fixed_side`.
  Profile profile(double phi_hi, int fixed_side, double w_fixed) const {
    const int n = axis.n();
    const auto& xf = axis.faces();
    Profile p;
    p.w.resize(n);
    p.g.resize(n);
    p.mu.resize(n);
    p.gdot.resize(n);
    p.w_faces.resize(n + 1);
    std::vector<double> dwdx(n);
    for (int i = 0; i < n; ++i) {
      cell(i, phi_hi, p.mu[i], p.g[i], dwdx[i]);
      p.gdot[i] = p.mu[i] * p.g[i];
    }
    if (fixed_side == 0) {
      p.w_faces[0] = w_fixed;
      for (int i = 0; i < n; ++i) p.w_faces[i + 1] = p.w_faces[i] + dwdx[i] * (xf[i + 1] - xf[i]);
    } else {
      p.w_faces[n] = w_fixed;
      for (int i = n - 1; i >= 0; --i) p.w_faces[i] = p.w_faces[i + 1] - dwdx[i] * (xf[i + 1] - xf[i]);
    }
    for (int i = 0; i < n; ++i) p.w[i] = 0.5 * (p.w_faces[i] + p.w_faces[i + 1]);
    return p;
  }
};

LocalSolution solution_of(const Profile& p, double phi) { return {p.w, p.g, p.mu, p.gdot, phi}; }

// The flux magnitude at which the far wall moves by |dv|: f(phi) = |w_far(sgn phi) - w_fixed| - |dv|
// grows with phi >= 0. A bracket grown by factors of 8, then regula falsi with the Illinois
// correction (superlinear; a plain bisection needed ~65 evaluations of the column, this ~20).
double wall_flux(const Column& col, int fixed_side, double w_fixed, double dv, double sgn) {
  const auto f = [&](double phi) { return std::abs(col.far_wall_speed(sgn * phi, fixed_side, w_fixed) - w_fixed) - std::abs(dv); };
  double lo = 0.0, hi = 1e-6 * col.s.P[0];
  double f_lo = f(lo), f_hi = f(hi);
  for (int guard = 0; f_hi < 0.0; ++guard) {
    if (guard > 67) throw SolverError("local solution: no wall stress reaches the wall speed");
    lo = hi, f_lo = f_hi;
    hi *= 8.0;
    f_hi = f(hi);
  }
  if (f_lo >= 0.0) return lo;  // the wall speed is reached without flux (a body force drives it)
  int kept = 0;  // which end stayed in the last step: -1 lo, +1 hi
  for (int it = 0; it < 200 && hi - lo > 1e-14 * hi; ++it) {
    double x = (f_hi * lo - f_lo * hi) / (f_hi - f_lo);
    if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
    const double fx = f(x);
    if (fx == 0.0) return x;
    if (fx < 0.0) {
      lo = x, f_lo = fx;
      if (kept == 1) f_hi *= 0.5;  // hi kept twice: halve its value so that the next point moves it
      kept = 1;
    } else {
      hi = x, f_hi = fx;
      if (kept == -1) f_lo *= 0.5;
      kept = -1;
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace

LocalSolution local_solution(const ModelSpec& s) {
  const VelocityBC &w_lo = s.w_bc.x_lo.at(0), &w_hi = s.w_bc.x_hi.at(0);
  const Column col(s);
  const Axis& axis = col.axis;
  const int n = axis.n();
  const double a_lo = col.axi ? axis.lo() * axis.lo() : 1.0, a_hi = col.axi ? axis.hi() * axis.hi() : 1.0;
  double body_total = 0.0;
  if (!s.body_force.empty())
    for (int i = 0; i < n; ++i) body_total += s.body_force[i] * axis.width(i);
  if (w_lo.kind == VelocityBC::velocity && w_hi.kind == VelocityBC::velocity) {
    // both walls move: integrate from the one at rest (or the low one), search the flux
    const int fixed_side = (w_hi.value == 0.0 && w_lo.value != 0.0) ? 1 : 0;
    const double w_fixed = fixed_side == 0 ? w_lo.value : w_hi.value;
    const double target = fixed_side == 0 ? w_hi.value : w_lo.value;
    const double dv = target - w_fixed;
    if (dv == 0.0) return solution_of(col.profile(0.0, fixed_side, w_fixed), 0.0);
    // the far wall's speed is monotone in phi; the sign of phi that moves it towards target:
    const double sgn = (fixed_side == 0 ? 1.0 : -1.0) * (dv > 0 ? 1.0 : -1.0);
    const double phi = sgn * wall_flux(col, fixed_side, w_fixed, dv, sgn);
    return solution_of(col.profile(phi, fixed_side, w_fixed), phi);
  }
  // one wall prescribes traction or is free: the flux constant follows from it
  double phi_hi;
  if (w_hi.kind == VelocityBC::traction) phi_hi = a_hi * w_hi.value;
  else if (w_hi.kind == VelocityBC::free) phi_hi = 0.0;
  else if (w_lo.kind == VelocityBC::traction) phi_hi = -a_lo * w_lo.value - body_total;  // tau_xy(lo) = -t
  else phi_hi = -body_total;  // free low end
  const int fixed_side = w_lo.kind == VelocityBC::velocity ? 0 : 1;
  const double w_fixed = fixed_side == 0 ? w_lo.value : w_hi.value;
  return solution_of(col.profile(phi_hi, fixed_side, w_fixed), phi_hi);
}

}  // namespace ngf
