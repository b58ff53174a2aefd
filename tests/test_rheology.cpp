// Unit tests of the pointwise laws: inverses of the local rheology, g_loc, xi, and the exact
// homogeneous transient.
#include <gtest/gtest.h>

#include <cmath>

#include "ngf/physics/rheology.hpp"

using namespace ngf;

TEST(Rheology, LocalInverseRoundTrip) {
  const Material m;
  for (double I : {1e-9, 1e-5, 1e-2, 0.3, 2.0}) {
    const double mu = rheology::mu_loc(m, I);
    EXPECT_NEAR(rheology::inertial_loc(m, mu) / I, 1.0, 1e-12);
  }
  EXPECT_EQ(rheology::inertial_loc(m, m.mu_s), 0.0);
  EXPECT_EQ(rheology::g_loc(m, 0.5 * m.mu_s, 10.0), 0.0);
}

TEST(Rheology, GlocIsFixedPointOfHomogeneousRate) {
  const Material m;
  const double P = 37.0;
  for (double mu : {0.11, 0.2, 0.5}) {
    const double g = rheology::g_loc(m, mu, P);
    EXPECT_GT(g, 0.0);
    EXPECT_NEAR(rheology::homogeneous_rate(m, mu, P, g) / ((mu - m.mu_s) * g), 0.0, 1e-12);
    // mu g = gdot and I = gdot sqrt(rho d^2 / P) lies on the local rheology
    const double I = mu * g * rheology::rate_to_inertial(m, P);
    EXPECT_NEAR(rheology::mu_loc(m, I), mu, 1e-12);
  }
}

TEST(Rheology, HomogeneousAtRate) {
  Material m;
  m.alpha = 1.0;
  const auto h = rheology::homogeneous_at_rate(m, 2.0, 50.0);
  EXPECT_NEAR(h.mu, m.mu_s + m.b * h.I, 1e-14);
  EXPECT_NEAR(h.g * h.mu, 2.0, 1e-14);
}

TEST(Rheology, Xi) {
  const Material m;
  EXPECT_NEAR(rheology::xi(m, m.mu_s + 0.04), m.A * m.d / std::sqrt(m.alpha * 0.04), 1e-15);
  EXPECT_NEAR(rheology::xi(m, m.mu_s - 0.04), m.A * m.d / std::sqrt(0.04), 1e-15);
  EXPECT_TRUE(std::isinf(rheology::xi(m, m.mu_s)));
}

TEST(Rheology, HomogeneousTransientSolvesTheOde) {
  const Material m;
  const double mu = 0.3, P = 20.0, g0 = 1e-4;
  EXPECT_DOUBLE_EQ(rheology::homogeneous_transient(m, mu, P, g0, 0.0), g0);
  // derivative by central differences against the right-hand side
  for (double t : {0.5, 3.0, 20.0}) {
    const double h = 1e-5;
    const double dg = (rheology::homogeneous_transient(m, mu, P, g0, t + h) -
                       rheology::homogeneous_transient(m, mu, P, g0, t - h)) / (2 * h);
    const double g = rheology::homogeneous_transient(m, mu, P, g0, t);
    EXPECT_NEAR(m.t0 * dg / rheology::homogeneous_rate(m, mu, P, g), 1.0, 1e-6);
  }
  EXPECT_NEAR(rheology::homogeneous_transient(m, mu, P, g0, 1e4) / rheology::g_loc(m, mu, P), 1.0, 1e-12);
}
