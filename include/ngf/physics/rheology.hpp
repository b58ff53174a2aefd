// Pointwise laws of the NGF model: local rheology mu(I), local fluidity g_loc(mu, P),
// cooperativity length xi(mu), and the fluidity source terms. No grids, no solver types.
#pragma once
#include <string>

namespace ngf {

// The fluidity equation solved: the dynamic (Ginzburg-Landau) form, or the steady reduced
// (linearised xi(mu)) form of docs/model.md.
enum class Form { dynamic, reduced };

// Material parameters (SI units).
struct Material {
  double mu_s = 0.1;     // static yield stress ratio (1)
  double A = 0.4;        // non-local amplitude (1)
  double b = 0.52;       // rate coefficient of the local rheology (1)
  double alpha = 0.37;   // rate exponent of the local rheology (1)
  double d = 2.4e-3;     // particle diameter (m)
  double rho = 999.0;    // particle material density, enters I (kg/m^3)
  double drho = 2.0;     // particle minus fluid density, enters the weight (kg/m^3)
  double phi = 0.64;     // solid fraction (1)
  double t0 = 1.0;       // fluidity time scale (s)

  // Named parameter sets of docs/model.md section 3; returns false if the name is unknown.
  static bool preset(const std::string& name, Material& out);
};

namespace rheology {

// sqrt(rho d^2 / P): converts a shear rate into an inertial number (s).
double rate_to_inertial(const Material& m, double P);

// Local rheology mu_loc(I) = mu_s + b I^alpha.
double mu_loc(const Material& m, double I);

// Inverse of the local rheology: I_loc(mu) = ((mu - mu_s)/b)^(1/alpha) above yield, else 0.
double inertial_loc(const Material& m, double mu);

// Local fluidity g_loc(mu, P) = sqrt(P/(rho d^2)) (1/mu) ((mu - mu_s)/b)^(1/alpha), 0 at or below yield (1/s).
double g_loc(const Material& m, double mu, double P);

// Cooperativity length xi(mu) (m): A d / sqrt(alpha (mu - mu_s)) above yield, A d / sqrt(mu_s - mu)
// below; infinite at mu = mu_s.
double xi(const Material& m, double mu);

// Homogeneous steady state at a given shear rate and pressure: solves mu = mu_s + b I^alpha.
struct Homogeneous {
  double mu;  // stress ratio
  double g;   // fluidity gdot / mu (1/s)
  double I;   // inertial number
};
Homogeneous homogeneous_at_rate(const Material& m, double gdot, double P);

// Right-hand side of the homogeneous fluidity equation, t0 dg/dt, at fixed mu and P (1/s):
// (mu - mu_s) g - b (sqrt(rho d^2/P) mu g)^alpha g.
double homogeneous_rate(const Material& m, double mu, double P, double g);

// Exact solution of t0 dg/dt = homogeneous_rate at fixed mu > mu_s, P, from g(0) = g0 (1/s).
// With u = g^-alpha the equation is linear: u' = -alpha ((mu - mu_s) u - k)/t0, k = b (s mu)^alpha.
double homogeneous_transient(const Material& m, double mu, double P, double g0, double t);

// Local part of the fluidity equation written as a relative rate (the row divided by g, without
// the Laplacian and time terms), with its derivatives wrt mu and I:
//   dynamic: mu_s - mu + b I^alpha
//   reduced: (mu_s - mu) at or below yield, alpha (mu - mu_s)(1 - I_loc(mu)/I) above
// (I_loc/I = g_loc/g). Both vanish on the local solution I = I_loc(mu).
struct LocalTerm {
  double value, d_mu, d_I;
};
LocalTerm fluidity_local_term(const Material& m, bool reduced, double mu, double I);

}  // namespace rheology
}  // namespace ngf
