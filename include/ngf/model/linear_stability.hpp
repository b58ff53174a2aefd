// Linear stability of the no-flow state g = 0 (docs/model.md section 6, no-flow states). Where
// the stress ratio mu is fixed by momentum balance alone (a 1D scene with no moving velocity
// wall), the dynamic fluidity equation linearised about g = 0 is
//   t0 dg/dt = L g,   L g = A^2 d^2 lap_h(g) + (mu - mu_s) g
// (the rate term b I^alpha g is of higher order), with the model's finite-volume Laplacian and
// fluidity conditions. L is symmetric in the cell-volume inner product <f, g> = sum V f g, so its
// leading eigenvalue lambda_h decides: lambda_h <= 0, no flowing steady state of the discrete
// problem (multiply the steady equation by V g and sum: the rate term is negative definite);
// lambda_h > 0, g = 0 is unstable and a flowing state exists, of amplitude ~ lambda_h^(1/alpha)
// near onset.
#pragma once
#include <vector>

#include "ngf/model/antiplane_model.hpp"

namespace ngf {

// A real symmetric tridiagonal matrix: diag[i], and off[i] coupling i and i + 1 (n - 1 entries).
struct SymTridiagonal {
  std::vector<double> diag, off;
};

// The leading (largest) eigenvalue of a symmetric tridiagonal matrix and its eigenvector.
struct LeadingEigen {
  double lambda = 0.0;
  double error = 0.0;            // bound of the round-off error of lambda
  std::vector<double> log_mode;  // ln of the eigenvector, max 0 (needs off[i] > 0: then every entry is > 0)
};

// O(n): lambda by bisection on Sturm counts (the pivots of sigma I - T), the eigenvector from
// the twisted factorisation of sigma I - T at the upper end of the bisection interval (every
// pivot positive there; each entry follows from its neighbour towards the twist with relative
// accuracy, also where the mode decays over many decades). Throws std::invalid_argument when
// an off-diagonal entry is not positive (a reducible matrix).
LeadingEigen leading_eigen(const SymTridiagonal& T);

// The linearisation L of a 1D model about g = 0 at the stress ratio mu (per cell), as the
// symmetric tridiagonal V^(1/2) L V^(-1/2) (V the cell volumes, FaceGrid::fluidity_volume). A
// prescribed fluidity value enters as g = 0 on that wall (where g = 0 is a steady state at all).
SymTridiagonal linearised_operator(const AntiPlaneModel& model, const std::vector<double>& mu);

// The leading mode of the linearised fluidity equation.
struct OnsetMode {
  double lambda = 0.0;        // leading eigenvalue of L, in units of 1/t0 (growth rate lambda / t0, 1/s)
  double lambda_error = 0.0;  // its round-off bound: |lambda| below it is the onset itself
  std::vector<double> mode;      // the eigenfunction per cell, positive, max 1 (may underflow to 0)
  std::vector<double> log_mode;  // ln mode (finite where the mode underflows)
  // g = 0 is unstable: a flowing steady state of the dynamic form exists.
  bool unstable() const { return lambda > lambda_error; }
};

// lambda_h and the mode of `model` (1D only: throws std::invalid_argument on a 2D model) at the
// stress ratio mu (one entry per cell).
OnsetMode leading_mode(const AntiPlaneModel& model, const std::vector<double>& mu);

// The amplitude a > 0 of the one-mode Galerkin projection of the steady dynamic equation,
// g = a phi:  a <phi, L phi> = b <phi, (s mu a phi)^alpha a phi>,  s = sqrt(rho d^2 / max(P, P_min)),
// i.e. a = (lambda <phi, phi> / (b <phi, (s mu phi)^alpha phi>))^(1/alpha) (1/s; 0 unless unstable).
// The leading term of the flowing branch as lambda -> 0.
double galerkin_amplitude(const AntiPlaneModel& model, const std::vector<double>& mu, const OnsetMode& m);

}  // namespace ngf
