// Local (A = 0) solution of the 1D scenes (see include/ngf/scenes/local_limit.hpp). In 1D anti-plane
// flow the momentum balance fixes the stress profile up to one constant, so the local solution
// needs no nonlinear PDE solve: only a scalar bisection when a wall speed is prescribed.
#include <cmath>
#include <fmt/core.h>

#include "ngf/errors.hpp"
#include "ngf/scenes/local_limit.hpp"

namespace ngf {

namespace {

struct Profile {
  std::vector<double> w_faces, w, g, mu, gdot;
};

// Velocity profile for a given flux at the high end; integrates from the wall `fixed_side`
// whose velocity is w_fixed. The flux is Phi(x) = a(x) tau_xy(x) = Phi_hi + int_x^hi f.
Profile profile_for(const ModelSpec& s, double phi_hi, int fixed_side, double w_fixed) {
  const Axis axis(s.x_axis);
  const int n = axis.n();
  const auto& xf = axis.faces();
  const auto& xc = axis.centres();
  const bool axi = s.geometry == Geometry::axisymmetric;
  Profile p;
  p.w.resize(n);
  p.g.resize(n);
  p.mu.resize(n);
  p.gdot.resize(n);
  p.w_faces.resize(n + 1);
  std::vector<double> dwdx(n);
  // body-force integral from the centre of cell i to the high end
  std::vector<double> F_above(n, 0.0);
  if (!s.body_force.empty()) {
    double acc = 0.0;
    for (int i = n - 1; i >= 0; --i) {
      F_above[i] = acc + s.body_force[i] * (xf[i + 1] - xc[i]);
      acc += s.body_force[i] * (xf[i + 1] - xf[i]);
    }
  }
  for (int i = 0; i < n; ++i) {
    const double a = axi ? xc[i] * xc[i] : 1.0;
    const double tau = (phi_hi + F_above[i]) / a;
    const double P = s.P[i], Pr = std::max(P, s.P_min);
    const double mu = std::abs(tau) / P;
    const double gl = rheology::g_loc(s.material, mu, Pr);
    p.mu[i] = mu;
    p.g[i] = gl;
    p.gdot[i] = mu * gl;
    const double m = axi ? xc[i] : 1.0;
    dwdx[i] = (tau >= 0 ? 1.0 : -1.0) * p.gdot[i] / m;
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

}  // namespace

LocalSolution local_solution(const ModelSpec& s) {
  const VelocityBC &w_lo = s.w_bc.x_lo.at(0), &w_hi = s.w_bc.x_hi.at(0);
  const Axis axis(s.x_axis);
  const int n = axis.n();
  const bool axi = s.geometry == Geometry::axisymmetric;
  const double a_lo = axi ? axis.lo() * axis.lo() : 1.0, a_hi = axi ? axis.hi() * axis.hi() : 1.0;
  double body_total = 0.0;
  if (!s.body_force.empty())
    for (int i = 0; i < n; ++i) body_total += s.body_force[i] * axis.width(i);
  // Which wall is fixed (integration start) and how the flux constant is set.
  int fixed_side;
  double w_fixed;
  if (w_lo.kind == VelocityBC::velocity && w_hi.kind == VelocityBC::velocity) {
    // both walls move: integrate from the one at rest (or the low one), bisect on the flux
    fixed_side = (w_hi.value == 0.0 && w_lo.value != 0.0) ? 1 : 0;
    w_fixed = fixed_side == 0 ? w_lo.value : w_hi.value;
    const double target = fixed_side == 0 ? w_hi.value : w_lo.value;
    const int drive_side = 1 - fixed_side;
    auto w_drive = [&](double phi) {
      Profile p = profile_for(s, phi, fixed_side, w_fixed);
      return drive_side == 1 ? p.w_faces[n] : p.w_faces[0];
    };
    const double dv = target - w_fixed;
    if (dv == 0.0) {
      Profile p = profile_for(s, 0.0, fixed_side, w_fixed);
      return {p.w, p.g, p.mu, p.gdot, 0.0};
    }
    // w_drive is monotone in phi; the sign of phi that moves the drive towards target:
    const double sgn = (drive_side == 1 ? 1.0 : -1.0) * (dv > 0 ? 1.0 : -1.0);
    double lo = 0.0, hi = 1e-6 * s.P[0];
    int guard = 0;
    while (std::abs(w_drive(sgn * hi) - w_fixed) < std::abs(dv)) {
      lo = hi;
      hi *= 2.0;
      if (++guard > 200) throw SolverError("local solution: no wall stress reaches the wall speed");
    }
    for (int it = 0; it < 200 && hi - lo > 1e-14 * hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (std::abs(w_drive(sgn * mid) - w_fixed) < std::abs(dv)) lo = mid;
      else hi = mid;
    }
    const double phi = sgn * 0.5 * (lo + hi);
    Profile p = profile_for(s, phi, fixed_side, w_fixed);
    return {p.w, p.g, p.mu, p.gdot, phi};
  }
  // one wall prescribes traction or is free: the flux constant follows from it
  double phi_hi;
  if (w_hi.kind == VelocityBC::traction) phi_hi = a_hi * w_hi.value;
  else if (w_hi.kind == VelocityBC::free) phi_hi = 0.0;
  else if (w_lo.kind == VelocityBC::traction) phi_hi = -a_lo * w_lo.value - body_total;  // tau_xy(lo) = -t
  else phi_hi = -body_total;  // free low end
  fixed_side = w_lo.kind == VelocityBC::velocity ? 0 : 1;
  w_fixed = fixed_side == 0 ? w_lo.value : w_hi.value;
  Profile p = profile_for(s, phi_hi, fixed_side, w_fixed);
  return {p.w, p.g, p.mu, p.gdot, phi_hi};
}

}  // namespace ngf
