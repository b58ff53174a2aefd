// Pointwise laws of the NGF model (see include/ngf/physics/rheology.hpp).
#include "ngf/physics/rheology.hpp"

#include <cmath>
#include <limits>

namespace ngf {

bool Material::preset(const std::string& name, Material& out) {
  if (name == "hydrogel") {
    out = Material{};
    return true;
  }
  if (name == "glass_beads") {
    // Values of the public Abaqus implementation of Henann and Kamrin (docs/model.md section 3).
    out = Material{};
    out.mu_s = 0.3819;
    out.b = 0.9377;
    out.A = 0.48;
    out.alpha = 1.0;
    out.d = 1e-3;
    out.rho = 2450.0;
    out.drho = 2450.0;
    out.phi = 0.62;
    return true;
  }
  return false;
}

namespace rheology {

double rate_to_inertial(const Material& m, double P) { return std::sqrt(m.rho * m.d * m.d / P); }

double mu_loc(const Material& m, double I) { return m.mu_s + m.b * std::pow(I, m.alpha); }

double inertial_loc(const Material& m, double mu) {
  if (mu <= m.mu_s) return 0.0;
  return std::pow((mu - m.mu_s) / m.b, 1.0 / m.alpha);
}

double g_loc(const Material& m, double mu, double P) {
  if (mu <= m.mu_s) return 0.0;
  return inertial_loc(m, mu) / (rate_to_inertial(m, P) * mu);
}

double xi(const Material& m, double mu) {
  if (mu > m.mu_s) return m.A * m.d / std::sqrt(m.alpha * (mu - m.mu_s));
  if (mu < m.mu_s) return m.A * m.d / std::sqrt(m.mu_s - mu);
  return std::numeric_limits<double>::infinity();
}

Homogeneous homogeneous_at_rate(const Material& m, double gdot, double P) {
  const double I = gdot * rate_to_inertial(m, P);
  const double mu = mu_loc(m, I);
  return {mu, gdot / mu, I};
}

double homogeneous_rate(const Material& m, double mu, double P, double g) {
  const double s = rate_to_inertial(m, P);
  return (mu - m.mu_s) * g - m.b * std::pow(s * mu * g, m.alpha) * g;
}

double homogeneous_transient(const Material& m, double mu, double P, double g0, double t) {
  const double s = rate_to_inertial(m, P);
  const double c = mu - m.mu_s;
  const double k = m.b * std::pow(s * mu, m.alpha);
  const double u0 = std::pow(g0, -m.alpha);
  const double u = k / c + (u0 - k / c) * std::exp(-m.alpha * c * t / m.t0);
  return std::pow(u, -1.0 / m.alpha);
}

LocalTerm fluidity_local_term(const Material& m, bool reduced, double mu, double I) {
  if (!reduced) {
    const double bIa = m.b * std::pow(I, m.alpha);
    return {m.mu_s - mu + bIa, -1.0, m.alpha * bIa / I};
  }
  if (mu <= m.mu_s) return {m.mu_s - mu, -1.0, 0.0};
  const double r = inertial_loc(m, mu) / I;
  // d(I_loc)/dmu = I_loc / (alpha (mu - mu_s))
  return {m.alpha * (mu - m.mu_s) * (1.0 - r), m.alpha * (1.0 - r) - r, m.alpha * (mu - m.mu_s) * r / I};
}

}  // namespace rheology
}  // namespace ngf
