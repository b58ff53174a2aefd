// Unit tests of the shear-band erf fit (recovery of synthetic bands with and without noise,
// degenerate profiles and their flags, rms of a misfit shape) and of crossing_height.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "ngf/scenes/band_fit.hpp"

using namespace ngf;

namespace {

double model(double r, double Rc, double delta, double A0) { return 0.5 * A0 * (std::erf((Rc - r) / delta) + 1.0); }

std::vector<double> grid(double a, double b, int n) {
  std::vector<double> r(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) r[static_cast<std::size_t>(i)] = a + (b - a) * i / (n - 1);
  return r;
}

std::vector<double> erf_profile(const std::vector<double>& r, double Rc, double delta, double A0) {
  std::vector<double> v;
  for (double x : r) v.push_back(model(x, Rc, delta, A0));
  return v;
}

double true_rms(const std::vector<double>& r, const std::vector<double>& v, double Rc, double delta, double A0) {
  double s = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) s += std::pow(model(r[i], Rc, delta, A0) - v[i], 2);
  return std::sqrt(s / static_cast<double>(r.size()));
}

// Standard errors of (R_c, delta, A0) for white noise sigma: sqrt(diag(sigma^2 (J^T J)^-1)).
Eigen::Vector3d standard_errors(const std::vector<double>& r, double Rc, double delta, double A0, double sigma) {
  Eigen::MatrixX3d J(static_cast<Eigen::Index>(r.size()), 3);
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double x = (Rc - r[i]) / delta;
    const double g = A0 * std::exp(-x * x) * std::numbers::inv_sqrtpi;
    const auto k = static_cast<Eigen::Index>(i);
    J(k, 0) = g / delta;
    J(k, 1) = -g * x / delta;
    J(k, 2) = 0.5 * (std::erf(x) + 1.0);
  }
  const Eigen::Matrix3d C = (J.transpose() * J).inverse();
  return sigma * C.diagonal().cwiseSqrt();
}

bool all_finite(const ErfFit& f) {
  return std::isfinite(f.R_c) && std::isfinite(f.delta) && std::isfinite(f.A0) && std::isfinite(f.rms);
}

}  // namespace

TEST(BandFit, ExactRecoveryNoiseFree) {
  struct Case {
    int n;
    double Rc, delta, A0;
  };
  // r in metres over [0.02, 0.2]; bands wide and narrow, amplitudes below and above 1.
  for (const Case c : {Case{40, 0.11, 0.015, 1.0}, Case{40, 0.08, 0.03, 0.8}, Case{100, 0.13, 0.008, 1.2},
                       Case{200, 0.07, 0.004, 0.95}, Case{200, 0.15, 0.05, 1.0}}) {
    const auto r = grid(0.02, 0.2, c.n);
    const auto f = fit_erf_band(r, erf_profile(r, c.Rc, c.delta, c.A0));
    SCOPED_TRACE(testing::Message() << "n=" << c.n << " Rc=" << c.Rc << " delta=" << c.delta);
    EXPECT_TRUE(f.ok);
    EXPECT_FALSE(f.ill_conditioned);
    EXPECT_NEAR(f.R_c, c.Rc, 1e-9 * c.Rc);
    EXPECT_NEAR(f.delta, c.delta, 1e-8 * c.delta);
    EXPECT_NEAR(f.A0, c.A0, 1e-9);
    EXPECT_LT(f.rms, 1e-12);
    EXPECT_GT(f.iterations, 0);
    EXPECT_LE(f.iterations, 200);
  }
}

TEST(BandFit, RecoveryWithNoiseWithinStandardErrors) {
  // Gaussian noise sigma = 1e-3: each parameter must lie within 5 standard errors of the truth
  // (errors from sigma^2 (J^T J)^-1, ~1e-3 relative here), and rms must be close to sigma.
  std::mt19937 gen(12345);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double sigma = 1e-3;
  for (int n : {40, 100, 200}) {
    const double Rc = 0.1, delta = 0.012, A0 = 1.0;
    const auto r = grid(0.02, 0.2, n);
    auto v = erf_profile(r, Rc, delta, A0);
    for (double& x : v) x += sigma * noise(gen);
    const auto f = fit_erf_band(r, v);
    const auto se = standard_errors(r, Rc, delta, A0, sigma);
    SCOPED_TRACE(testing::Message() << "n=" << n << " se=" << se.transpose());
    EXPECT_TRUE(f.ok);
    EXPECT_FALSE(f.ill_conditioned);
    EXPECT_NEAR(f.R_c, Rc, 5.0 * se[0]);
    EXPECT_NEAR(f.delta, delta, 5.0 * se[1]);
    EXPECT_NEAR(f.A0, A0, 5.0 * se[2]);
    EXPECT_LT(se[1] / delta, 3e-2);  // the tolerance is meaningful, not vacuous
    // rms of n residuals with 3 fitted parameters: ~ sigma sqrt((n-3)/n), relative spread 1/sqrt(2n)
    const double expected = sigma * std::sqrt((n - 3.0) / n);
    EXPECT_NEAR(f.rms, expected, 5.0 * expected / std::sqrt(2.0 * n));
    EXPECT_NEAR(f.rms, true_rms(r, v, f.R_c, f.delta, f.A0), 1e-15);
  }
}

TEST(BandFit, CentreNearEitherEndOfRange) {
  const auto r = grid(0.0, 1.0, 80);
  for (double Rc : {0.03, 0.06, 0.94, 0.97}) {
    const double delta = 0.05, A0 = 1.0;
    const auto f = fit_erf_band(r, erf_profile(r, Rc, delta, A0));
    SCOPED_TRACE(Rc);
    EXPECT_TRUE(f.ok);
    EXPECT_NEAR(f.R_c, Rc, 1e-9);
    EXPECT_NEAR(f.delta, delta, 1e-8 * delta);
    EXPECT_NEAR(f.A0, A0, 1e-8);
    EXPECT_FALSE(f.ill_conditioned);
  }
}

TEST(BandFit, CentreOutsideRangeIsRecoveredButFlagged) {
  const auto r = grid(0.0, 1.0, 80);
  const double delta = 0.05, A0 = 1.0;
  // Just left of r_min: the profile only shows the tail below ~0.24; exact data, still fitted.
  const auto f = fit_erf_band(r, erf_profile(r, -0.025, delta, A0));
  EXPECT_TRUE(f.ok);
  EXPECT_NEAR(f.R_c, -0.025, 1e-7);
  EXPECT_TRUE(f.ill_conditioned);
  // Far right of r_max: the profile is ~A0 everywhere.
  const auto g = fit_erf_band(r, erf_profile(r, 1.3, delta, A0));
  EXPECT_TRUE(g.ill_conditioned);
  EXPECT_TRUE(std::isfinite(g.R_c) && std::isfinite(g.delta));
}

TEST(BandFit, AllZeroProfileIsIllConditionedAndFinite) {
  // A dome below the mid-plane: omega ~ 0 on the whole mid-plane profile. Documented result:
  // A0 = 0, R_c and delta stay at the fallback first guess (mid-range, a tenth of the range).
  const auto r = grid(0.02, 0.2, 60);
  const std::vector<double> v(r.size(), 0.0);
  const auto f = fit_erf_band(r, v);
  EXPECT_TRUE(f.ill_conditioned);
  EXPECT_TRUE(all_finite(f));
  EXPECT_NEAR(f.A0, 0.0, 1e-12);
  EXPECT_LT(f.rms, 1e-12);
  EXPECT_GE(f.R_c, 0.02);
  EXPECT_LE(f.R_c, 0.2);
  EXPECT_GT(f.delta, 0.0);
}

TEST(BandFit, ConstantOneProfileIsIllConditioned) {
  const auto r = grid(0.02, 0.2, 60);
  const std::vector<double> v(r.size(), 1.0);
  const auto f = fit_erf_band(r, v);
  EXPECT_TRUE(f.ill_conditioned);
  EXPECT_TRUE(all_finite(f));
  // No band in the range: the fit drifts to a degenerate limit (here delta at its upper bound,
  // the model ~1 everywhere), flagged, finite and with a small residual.
  EXPECT_LT(f.rms, 1e-4);
  EXPECT_NEAR(f.rms, true_rms(r, v, f.R_c, f.delta, f.A0), 1e-15);
}

TEST(BandFit, VeryNarrowBand) {
  // delta = half the point spacing: only two or three points sit inside the band.
  const int n = 100;
  const auto r = grid(0.0, 1.0, n);
  const double h = 1.0 / (n - 1);
  for (double offset : {0.3, 0.5, 0.8}) {
    const double Rc = r[50] + offset * h, delta = 0.5 * h, A0 = 1.0;
    const auto f = fit_erf_band(r, erf_profile(r, Rc, delta, A0));
    SCOPED_TRACE(offset);
    EXPECT_TRUE(f.ok);
    EXPECT_NEAR(f.R_c, Rc, 1e-6 * h);
    EXPECT_NEAR(f.delta, delta, 1e-6 * delta);
    EXPECT_NEAR(f.A0, A0, 1e-8);
    EXPECT_LT(f.rms, 1e-10);
  }
}

TEST(BandFit, StepFunctionIsIllConditioned) {
  // A step between two points: delta -> 0 and R_c anywhere in the gap fit equally well.
  const auto r = grid(0.0, 1.0, 51);
  std::vector<double> v;
  for (double x : r) v.push_back(x < 0.413 ? 1.0 : 0.0);
  const auto f = fit_erf_band(r, v);
  EXPECT_TRUE(f.ill_conditioned);
  EXPECT_TRUE(all_finite(f));
  EXPECT_GE(f.R_c, 0.40);
  EXPECT_LE(f.R_c, 0.42);
  EXPECT_LT(f.delta, 0.02);
  EXPECT_NEAR(f.A0, 1.0, 1e-6);
  EXPECT_LE(f.iterations, 200);
}

TEST(BandFit, EachFlagCriterionOnExactData) {
  // Exact erf data that the fit recovers, flagged by one criterion each.
  const auto r = grid(0.0, 1.0, 100);
  const auto low = fit_erf_band(r, erf_profile(r, 0.5, 0.05, 0.05));  // never rises above 0.1
  EXPECT_TRUE(low.ok);
  EXPECT_NEAR(low.A0, 0.05, 1e-10);
  EXPECT_TRUE(low.ill_conditioned);
  const auto wide = fit_erf_band(r, erf_profile(r, 0.5, 3.0, 1.0));  // delta > data range
  EXPECT_TRUE(wide.ok);
  EXPECT_NEAR(wide.delta, 3.0, 1e-6);
  EXPECT_TRUE(wide.ill_conditioned);
  const auto wide_ok = fit_erf_band(r, erf_profile(r, 0.5, 0.8, 1.0));  // delta < range: fine
  EXPECT_TRUE(wide_ok.ok);
  EXPECT_NEAR(wide_ok.delta, 0.8, 1e-8);
  EXPECT_FALSE(wide_ok.ill_conditioned);
}

TEST(BandFit, FewPointsMismatchAndNonFinite) {
  const auto r4 = grid(0.0, 1.0, 4);
  const auto f4 = fit_erf_band(r4, erf_profile(r4, 0.5, 0.2, 1.0));
  EXPECT_TRUE(f4.ill_conditioned);  // fewer than 5 points

  const auto f_mismatch = fit_erf_band({0.0, 0.5, 1.0}, {1.0, 0.5});
  EXPECT_FALSE(f_mismatch.ok);
  EXPECT_TRUE(f_mismatch.ill_conditioned);
  EXPECT_FALSE(fit_erf_band({}, {}).ok);

  const auto r = grid(0.0, 1.0, 50);
  auto v = erf_profile(r, 0.5, 0.08, 1.0);
  v[10] = std::numeric_limits<double>::quiet_NaN();
  const auto f = fit_erf_band(r, v);
  EXPECT_TRUE(f.ill_conditioned);  // a dropped point is flagged
  EXPECT_NEAR(f.R_c, 0.5, 1e-9);   // the remaining points still fit exactly
  EXPECT_TRUE(all_finite(f));
}

TEST(BandFit, UnsortedInputGivesSameFit) {
  const auto r = grid(0.0, 1.0, 50);
  const auto v = erf_profile(r, 0.37, 0.06, 0.9);
  std::vector<double> rr(r.rbegin(), r.rend()), vv(v.rbegin(), v.rend());
  const auto a = fit_erf_band(r, v), b = fit_erf_band(rr, vv);
  EXPECT_NEAR(a.R_c, b.R_c, 1e-12);
  EXPECT_NEAR(a.delta, b.delta, 1e-12);
  EXPECT_NEAR(a.A0, b.A0, 1e-12);
}

TEST(BandFit, OtherShapeReportsTrueRmsOfResidual) {
  // A tanh band is not an erf: the fit leaves a nonzero residual whose rms must be reported
  // exactly, and the fit must be a least-squares minimum (perturbing a parameter raises rms).
  const auto r = grid(0.02, 0.2, 120);
  std::vector<double> v;
  for (double x : r) v.push_back(0.5 * 0.9 * (1.0 - std::tanh((x - 0.1) / 0.01)));
  const auto f = fit_erf_band(r, v);
  EXPECT_TRUE(f.ok);
  EXPECT_FALSE(f.ill_conditioned);
  const double rms = true_rms(r, v, f.R_c, f.delta, f.A0);
  EXPECT_GT(rms, 1e-4);
  EXPECT_NEAR(f.rms, rms, 1e-14);
  EXPECT_NEAR(f.R_c, 0.1, 1e-3);  // symmetric shape: same centre
  for (double s : {-1.0, 1.0}) {
    EXPECT_GT(true_rms(r, v, f.R_c + s * 1e-4, f.delta, f.A0), rms);
    EXPECT_GT(true_rms(r, v, f.R_c, f.delta * (1.0 + s * 1e-2), f.A0), rms);
    EXPECT_GT(true_rms(r, v, f.R_c, f.delta, f.A0 + s * 1e-3), rms);
  }
}

TEST(CrossingHeight, LinearProfile) {
  const auto z = grid(0.0, 1.0, 11);
  std::vector<double> v;
  for (double x : z) v.push_back(2.0 * x + 1.0);
  EXPECT_NEAR(crossing_height(z, v, 2.0), 0.5, 1e-14);
  EXPECT_NEAR(crossing_height(z, v, 2.37), 0.685, 1e-14);
  EXPECT_DOUBLE_EQ(crossing_height(z, v, 1.4), z[2]);  // level met exactly at a point
}

TEST(CrossingHeight, MonotoneProfileIsLinearlyInterpolated) {
  const auto z = grid(0.0, 2.0, 21);
  std::vector<double> v;
  for (double x : z) v.push_back(std::exp(-3.0 * x));  // decreasing
  const double level = 0.1;
  // exp(-3z) = 0.1 at z = ln(10)/3 = 0.7675, between z[7] = 0.7 and z[8] = 0.8
  const double t = (v[7] - level) / (v[7] - v[8]);
  const double expected = z[7] + t * (z[8] - z[7]);
  EXPECT_NEAR(crossing_height(z, v, level), expected, 1e-14);
  EXPECT_NEAR(crossing_height(z, v, level), std::log(10.0) / 3.0, 1e-2);
}

TEST(CrossingHeight, NoCrossingAndBadInputGiveNaN) {
  const auto z = grid(0.0, 1.0, 11);
  const std::vector<double> v(z.size(), 0.3);
  EXPECT_TRUE(std::isnan(crossing_height(z, v, 0.5)));
  EXPECT_TRUE(std::isnan(crossing_height(z, v, 0.1)));
  std::vector<double> zdown(z.rbegin(), z.rend());
  std::vector<double> lin;
  for (double x : z) lin.push_back(x);
  EXPECT_TRUE(std::isnan(crossing_height(zdown, lin, 0.5)));          // z decreasing
  EXPECT_TRUE(std::isnan(crossing_height({0.0, 1.0}, {0.0}, 0.5)));   // size mismatch
  EXPECT_TRUE(std::isnan(crossing_height({}, {}, 0.5)));
}

TEST(CrossingHeight, FirstCrossingOfNonMonotoneProfile) {
  // sin z on [0, 3 pi] crosses 0.5 at pi/6, 5 pi/6, 13 pi/6, ...: the first from the bottom.
  const auto z = grid(0.0, 3.0 * std::numbers::pi, 3001);
  std::vector<double> v;
  for (double x : z) v.push_back(std::sin(x));
  EXPECT_NEAR(crossing_height(z, v, 0.5), std::numbers::pi / 6.0, 1e-5);
  // going down first: -sin z crosses -0.5 first at pi/6 too, and 0.5 first at 7 pi/6
  for (double& x : v) x = -x;
  EXPECT_NEAR(crossing_height(z, v, 0.5), 7.0 * std::numbers::pi / 6.0, 1e-5);
}
