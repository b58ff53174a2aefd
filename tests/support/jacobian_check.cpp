// The finite-difference Jacobian check (see tests/support/jacobian_check.hpp).
#include "jacobian_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>

namespace ngf::test {

namespace {

// Dense sink that also records every position the Jacobian adds (even with a zero value).
class DenseSink final : public JacobianSink {
 public:
  explicit DenseSink(long n) : n_(n), a_(n * n, 0.0), touched_(n * n, 0) {}
  void add(long r, long c, double v) override {
    ASSERT_GE(r, 0);
    ASSERT_LT(r, n_);
    ASSERT_GE(c, 0);
    ASSERT_LT(c, n_);
    a_[r * n_ + c] += v;
    touched_[r * n_ + c] = 1;
  }
  double operator()(long r, long c) const { return a_[r * n_ + c]; }
  bool touched(long r, long c) const { return touched_[r * n_ + c] != 0; }

 private:
  long n_;
  std::vector<double> a_;
  std::vector<char> touched_;
};

// Where the Jacobian may have entries, as a dense boolean matrix: the band, or the sparsity
// pattern after checking its own structure.
std::vector<char> structure_of(const DaeSystem& m) {
  const long N = m.size();
  std::vector<char> in(N * N, 0);
  if (m.lower_bandwidth() >= 0) {
    for (long r = 0; r < N; ++r)
      for (long c = 0; c < N; ++c) in[r * N + c] = c >= r - m.lower_bandwidth() && c <= r + m.upper_bandwidth();
    return in;
  }
  std::vector<long> rp, cols;
  m.sparsity(rp, cols);
  EXPECT_EQ(static_cast<long>(rp.size()), N + 1);
  EXPECT_EQ(rp.front(), 0);
  EXPECT_EQ(rp.back(), static_cast<long>(cols.size()));
  for (long r = 0; r < N; ++r) {
    EXPECT_LE(rp[r], rp[r + 1]);
    for (long k = rp[r]; k < rp[r + 1]; ++k) {
      EXPECT_GE(cols[k], 0);
      EXPECT_LT(cols[k], N);
      if (k > rp[r]) {
        EXPECT_LT(cols[k - 1], cols[k]) << "row " << r << ": columns not sorted and unique";
      }
      in[r * N + cols[k]] = 1;
    }
    EXPECT_TRUE(in[r * N + r]) << "diagonal missing from the pattern in row " << r;
  }
  for (long r = 0; r < N; ++r)
    for (long c = 0; c < N; ++c)
      EXPECT_EQ(in[r * N + c], in[c * N + r]) << "pattern not structurally symmetric at " << r << "," << c;
  return in;
}

}  // namespace

double jacobian_error(const DaeSystem& m, std::vector<double> y, double cj) {
  const long N = m.size();
  const std::vector<char> in = structure_of(m);
  std::vector<double> yp(N, 0.0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& v : yp) v = 0.1 * u(rng);
  DenseSink J(N);
  EXPECT_EQ(m.jacobian(0.0, cj, y.data(), yp.data(), J), 0);
  for (long r = 0; r < N; ++r)
    for (long c = 0; c < N; ++c)
      if (J.touched(r, c)) {
        EXPECT_TRUE(in[r * N + c]) << "Jacobian adds at " << r << "," << c << " outside the band or pattern";
      }
  std::vector<double> Fp(N), Fm(N), ypp(N), ypm(N);
  double worst = 0.0;
  std::vector<double> s(N);
  m.unknown_scales(s.data());
  for (long k = 0; k < N; ++k) {
    const double h = 1e-6 * s[k];
    const double y0 = y[k];
    // d/dy + cj d/dyp: perturb y and yp together (yp by cj h)
    y[k] = y0 + h;
    ypp = yp;
    ypp[k] += cj * h;
    EXPECT_EQ(m.residual(0.0, y.data(), ypp.data(), Fp.data()), 0);
    y[k] = y0 - h;
    ypm = yp;
    ypm[k] -= cj * h;
    EXPECT_EQ(m.residual(0.0, y.data(), ypm.data(), Fm.data()), 0);
    y[k] = y0;
    double colmax = 0.0;
    for (long r = 0; r < N; ++r) colmax = std::max(colmax, std::abs((Fp[r] - Fm[r]) / (2 * h)));
    for (long r = 0; r < N; ++r) {
      const double fd = (Fp[r] - Fm[r]) / (2 * h);
      // allowance for round-off in the difference quotient
      const double roundoff = 1e-14 * (std::abs(Fp[r]) + std::abs(Fm[r])) / h;
      const double err = std::abs(fd - J(r, k)) / (std::abs(fd) + 1e-6 * colmax + roundoff + 1e-300);
      EXPECT_LT(err, 1e-4) << "row " << r << " col " << k << " fd " << fd << " analytic " << J(r, k);
      worst = std::max(worst, err);
      if (!in[r * N + k]) {
        EXPECT_EQ(J(r, k), 0.0);
        EXPECT_LE(std::abs(fd), 1e-9 * colmax + roundoff)
            << "residual depends on " << k << " in row " << r << " outside the band or pattern";
      }
    }
  }
  return worst;
}

}  // namespace ngf::test
