// The IDA and KINSOL wrappers on small systems with exact solutions, band and sparse (KLU), and
// what the user sees when the system's residual or Jacobian throws or fails recoverably.
// Tolerances are multiples of the requested ones; step counts and times are never asserted.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "ngf/errors.hpp"
#include "ngf/model/dae_system.hpp"
#include "ngf/solvers/ida_driver.hpp"
#include "ngf/solvers/kinsol_driver.hpp"

using namespace ngf;

namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// m independent index-1 pairs (y_d, y_a) = (y[2i], y[2i+1]):
//   y_d' = -k_i y_d,   0 = y_a - c y_d,   so y_d = y_d(0) e^{-k_i t}, y_a = c y_d.
// Banded (lower bandwidth 1: the entry dF_a/dy_d), or declared non-banded with the same pattern
// as compressed rows, which takes the KLU path.
class LinearDae : public DaeSystem {
 public:
  static constexpr double c = 3.0;
  explicit LinearDae(bool sparse) : sparse_(sparse) {}
  double k(long i) const { return kk_[i]; }
  long pairs() const { return static_cast<long>(kk_.size()); }
  long size() const override { return 2 * pairs(); }
  int lower_bandwidth() const override { return sparse_ ? -1 : 1; }
  int upper_bandwidth() const override { return sparse_ ? -1 : 0; }
  int residual(double, const double* y, const double* yp, double* F) const override {
    for (long i = 0; i < pairs(); ++i) {
      F[2 * i] = (yp ? yp[2 * i] : 0.0) + k(i) * y[2 * i];
      F[2 * i + 1] = y[2 * i + 1] - c * y[2 * i];
    }
    return 0;
  }
  int jacobian(double, double cj, const double*, const double*, JacobianSink& J) const override {
    for (long i = 0; i < pairs(); ++i) {
      J.add(2 * i, 2 * i, k(i) + cj);
      J.add(2 * i + 1, 2 * i, -c);
      J.add(2 * i + 1, 2 * i + 1, 1.0);
    }
    return 0;
  }
  void sparsity(std::vector<long>& row_ptr, std::vector<long>& cols) const override {
    row_ptr = {0};
    cols.clear();
    for (long i = 0; i < pairs(); ++i) {
      cols.push_back(2 * i);
      row_ptr.push_back(static_cast<long>(cols.size()));
      cols.insert(cols.end(), {2 * i, 2 * i + 1});
      row_ptr.push_back(static_cast<long>(cols.size()));
    }
  }
  void differential_ids(double* id) const override {
    for (long r = 0; r < size(); ++r) id[r] = r % 2 == 0 ? 1.0 : 0.0;
  }
  void derivative_coefficients(double* coef) const override { differential_ids(coef); }
  void unknown_scales(double* s) const override { std::fill(s, s + size(), 1.0); }
  void residual_scales(double* s) const override { std::fill(s, s + size(), 1.0); }
  bool is_transient() const override { return true; }

 private:
  bool sparse_;
  std::vector<double> kk_ = {1.0, 2.0, 0.5};
};

// Starts with y_d = 1 and the algebraic part inconsistent (IDACalcIC corrects it).
std::vector<double> linear_start(const LinearDae& sys) {
  std::vector<double> y(sys.size());
  for (long i = 0; i < sys.pairs(); ++i) {
    y[2 * i] = 1.0;
    y[2 * i + 1] = 123.0;
  }
  return y;
}

// Max |y - exact| over all unknowns at time t.
double linear_error(const LinearDae& sys, double t, const double* y) {
  double e = 0.0;
  for (long i = 0; i < sys.pairs(); ++i) {
    const double yd = std::exp(-sys.k(i) * t);
    e = std::max({e, std::abs(y[2 * i] - yd), std::abs(y[2 * i + 1] - LinearDae::c * yd)});
  }
  return e;
}

IdaOptions linear_options(double rtol) {
  IdaOptions o;
  o.rtol = rtol;
  o.atol = rtol * 1e-2;
  o.t_end = 2.0;
  for (int j = 0; j <= 20; ++j) o.output_times.push_back(0.1 * j);
  return o;
}

// Max error over the output times (and the check that every output time is reported once).
double linear_run_error(const LinearDae& sys, double rtol) {
  const IdaOptions o = linear_options(rtol);
  double err = 0.0;
  std::size_t seen = 0;
  integrate(sys, linear_start(sys), o, [&](double t, const double* y, const double*) {
    ++seen;
    err = std::max(err, linear_error(sys, t, y));
  });
  EXPECT_EQ(seen, o.output_times.size());
  return err;
}

// A monotone coupled steady system with the unique root y = 2:
//   F_i = y_i' + y_i^3 - 8 + (2 y_i - y_{i-1} - y_{i+1}),   y_{-1} = y_n = 2.
// (y^3 is increasing and the discrete Laplacian positive definite.) Tridiagonal.
class CubicSystem : public DaeSystem {
 public:
  explicit CubicSystem(bool sparse, long n = 6) : sparse_(sparse), n_(n) {}
  long size() const override { return n_; }
  int lower_bandwidth() const override { return sparse_ ? -1 : 1; }
  int upper_bandwidth() const override { return sparse_ ? -1 : 1; }
  int residual(double, const double* y, const double* yp, double* F) const override {
    for (long i = 0; i < n_; ++i) {
      const double l = i > 0 ? y[i - 1] : 2.0, r = i + 1 < n_ ? y[i + 1] : 2.0;
      F[i] = (yp ? yp[i] : 0.0) + y[i] * y[i] * y[i] - 8.0 + (2.0 * y[i] - l - r);
    }
    return 0;
  }
  int jacobian(double, double cj, const double* y, const double*, JacobianSink& J) const override {
    for (long i = 0; i < n_; ++i) {
      J.add(i, i, cj + 3.0 * y[i] * y[i] + 2.0);
      if (i > 0) J.add(i, i - 1, -1.0);
      if (i + 1 < n_) J.add(i, i + 1, -1.0);
    }
    return 0;
  }
  void sparsity(std::vector<long>& row_ptr, std::vector<long>& cols) const override {
    row_ptr = {0};
    cols.clear();
    for (long i = 0; i < n_; ++i) {
      for (long j = std::max(0L, i - 1); j <= std::min(n_ - 1, i + 1); ++j) cols.push_back(j);
      row_ptr.push_back(static_cast<long>(cols.size()));
    }
  }
  void differential_ids(double* id) const override { std::fill(id, id + n_, 1.0); }
  void derivative_coefficients(double* c) const override { std::fill(c, c + n_, 1.0); }
  void unknown_scales(double* s) const override { std::fill(s, s + n_, 1.0); }
  void residual_scales(double* s) const override { std::fill(s, s + n_, 1.0); }
  bool is_transient() const override { return true; }

 private:
  bool sparse_;
  long n_;
};

double max_distance(const std::vector<double>& y, double v) {
  double d = 0.0;
  for (double x : y) d = std::max(d, std::abs(x - v));
  return d;
}

// Wraps a system and fails on purpose: throws from the residual or the Jacobian once the time
// reaches `from_t` (the steady solvers evaluate at t = 0), returns +1 (recoverable) once, or
// reports a non-finite scale of unknown 0 (so that IDA's error weights fail).
class Faulty : public DaeSystem {
 public:
  enum class Fault { residual_throws, jacobian_throws, residual_input_error, recoverable_once, nan_scale };
  Faulty(const DaeSystem& inner, Fault fault, double from_t = 0.0) : in_(inner), fault_(fault), from_t_(from_t) {}
  mutable int recoverable_returns = 0;
  long size() const override { return in_.size(); }
  int lower_bandwidth() const override { return in_.lower_bandwidth(); }
  int upper_bandwidth() const override { return in_.upper_bandwidth(); }
  int residual(double t, const double* y, const double* yp, double* F) const override {
    if (t >= from_t_) {
      if (fault_ == Fault::residual_throws) throw std::runtime_error("boom inside the residual");
      if (fault_ == Fault::residual_input_error) throw InputError("material.mu_s = -1: must be positive");
      if (fault_ == Fault::recoverable_once && recoverable_returns == 0) {
        ++recoverable_returns;
        return 1;
      }
    }
    return in_.residual(t, y, yp, F);
  }
  int jacobian(double t, double cj, const double* y, const double* yp, JacobianSink& J) const override {
    if (fault_ == Fault::jacobian_throws && t >= from_t_) throw std::runtime_error("boom inside the Jacobian");
    return in_.jacobian(t, cj, y, yp, J);
  }
  void sparsity(std::vector<long>& row_ptr, std::vector<long>& cols) const override { in_.sparsity(row_ptr, cols); }
  void differential_ids(double* id) const override { in_.differential_ids(id); }
  void derivative_coefficients(double* c) const override { in_.derivative_coefficients(c); }
  void unknown_scales(double* s) const override {
    in_.unknown_scales(s);
    if (fault_ == Fault::nan_scale) s[0] = std::nan("");
  }
  void residual_scales(double* s) const override { in_.residual_scales(s); }
  bool is_transient() const override { return in_.is_transient(); }

 private:
  const DaeSystem& in_;
  Fault fault_;
  double from_t_;
};

// Runs f, which must throw SolverError, and returns it.
template <class F>
SolverError solver_error_of(F&& f) {
  try {
    f();
  } catch (const SolverError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected SolverError, got: " << e.what();
    return SolverError("wrong exception");
  }
  ADD_FAILURE() << "expected SolverError, nothing was thrown";
  return SolverError("nothing thrown");
}

class BandAndSparse : public ::testing::TestWithParam<bool> {};
INSTANTIATE_TEST_SUITE_P(Solvers, BandAndSparse, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "sparse_klu" : "band"; });

}  // namespace

// --- IDA on the index-1 DAE ---

TEST_P(BandAndSparse, IdaMatchesTheExactSolutionAtTheOutputTimes) {
  const LinearDae sys(GetParam());
  const double rtol = 1e-6;
  const double err = linear_run_error(sys, rtol);
  // The global error of the BDF steps is a small multiple of the local tolerance.
  EXPECT_LT(err, 20 * rtol);
}

TEST_P(BandAndSparse, IdaErrorFallsWhenRtolIsTightened) {
  const LinearDae sys(GetParam());
  const double loose = linear_run_error(sys, 1e-4), tight = linear_run_error(sys, 1e-7);
  EXPECT_LT(loose, 20 * 1e-4);
  EXPECT_LT(tight, 20 * 1e-7);
  EXPECT_LT(tight, loose / 10) << "loose " << loose << ", tight " << tight;
}

TEST_P(BandAndSparse, IdaCalcIcMakesTheAlgebraicStartConsistent) {
  const LinearDae sys(GetParam());
  const std::vector<double> y0 = linear_start(sys);  // y_a = 123, not c y_d
  IdaOptions o = linear_options(1e-6);
  o.output_times = {0.0, 1.0};
  std::vector<double> y_at0, yp_at0;
  integrate(sys, y0, o, [&](double t, const double* y, const double* yp) {
    if (t == 0.0) {
      y_at0.assign(y, y + sys.size());
      yp_at0.assign(yp, yp + sys.size());
    }
  });
  ASSERT_EQ(static_cast<long>(y_at0.size()), sys.size());
  for (long i = 0; i < sys.pairs(); ++i) {
    EXPECT_EQ(y_at0[2 * i], 1.0) << "the differential part is held";
    EXPECT_NEAR(y_at0[2 * i + 1], LinearDae::c, 1e-10) << "algebraic part made consistent, pair " << i;
    EXPECT_NEAR(yp_at0[2 * i], -sys.k(i), 1e-10) << "y_d' from the differential equation, pair " << i;
  }
  std::vector<double> F(sys.size());
  sys.residual(0.0, y_at0.data(), yp_at0.data(), F.data());
  for (double f : F) EXPECT_LT(std::abs(f), 1e-10);
}

TEST_P(BandAndSparse, IdaMonitorStopsTheRunAndOutputTimesIncrease) {
  const LinearDae sys(GetParam());
  const IdaOptions o = linear_options(1e-6);
  std::vector<double> times;
  double last_monitor_t = -1.0;
  bool monitor_increasing = true;
  const IdaResult r = integrate(
      sys, linear_start(sys), o, [&](double t, const double*, const double*) { times.push_back(t); },
      [&](double t, const double*, const double*) {
        monitor_increasing = monitor_increasing && t > last_monitor_t;
        last_monitor_t = t;
        return t >= 0.55;
      });
  EXPECT_TRUE(r.stopped_by_monitor);
  EXPECT_TRUE(monitor_increasing);
  EXPECT_GE(r.t, 0.55);
  EXPECT_LT(r.t, o.t_end);
  EXPECT_LT(linear_error(sys, r.t, r.y.data()), 20 * o.rtol);
  ASSERT_GE(times.size(), 6u);  // 0, 0.1, ..., 0.5 at least
  for (std::size_t j = 1; j < times.size(); ++j) EXPECT_GT(times[j], times[j - 1]);
  EXPECT_LE(times.back(), r.t);
  EXPECT_GT(r.stats.steps, 0);
}

TEST_P(BandAndSparse, IdaRunsToTheEndWithoutAMonitor) {
  const LinearDae sys(GetParam());
  const IdaOptions o = linear_options(1e-6);
  const IdaResult r = integrate(sys, linear_start(sys), o);
  EXPECT_FALSE(r.stopped_by_monitor);
  EXPECT_DOUBLE_EQ(r.t, o.t_end);
  EXPECT_LT(linear_error(sys, r.t, r.y.data()), 20 * o.rtol);
}

// --- KINSOL on the cubic system ---

TEST_P(BandAndSparse, KinsolFindsTheRoot) {
  const CubicSystem sys(GetParam());
  KinsolOptions o;
  const KinsolResult r = kinsol_solve(sys, std::vector<double>(sys.size(), 1.0), o);
  EXPECT_TRUE(r.converged) << "flag " << r.flag << ", residual " << r.residual_norm;
  EXPECT_GE(r.flag, 0);
  EXPECT_LE(r.residual_norm, o.ftol);
  EXPECT_EQ(r.residual_norm, steady_residual_norm(sys, r.y)) << "the norm is recomputed from F(y)";
  // |dF/dy| >= 12 near the root: the residual tolerance bounds the error of y.
  EXPECT_LT(max_distance(r.y, 2.0), o.ftol);
  EXPECT_GT(r.stats.newton_iters, 0);
}

TEST_P(BandAndSparse, SteadySolveByNewtonAndByContinuation) {
  const CubicSystem sys(GetParam());
  for (auto method : {KinsolOptions::Method::automatic, KinsolOptions::Method::newton, KinsolOptions::Method::ptc}) {
    KinsolOptions o;
    o.method = method;
    std::string path;
    const KinsolResult r = steady_solve(sys, std::vector<double>(sys.size(), 0.5), o, 1.0, &path);
    EXPECT_TRUE(r.converged) << path;
    EXPECT_LE(r.residual_norm, o.ftol) << path;
    EXPECT_EQ(r.residual_norm, steady_residual_norm(sys, r.y));
    EXPECT_LT(max_distance(r.y, 2.0), o.ftol) << path;
    if (method == KinsolOptions::Method::ptc) {
      EXPECT_TRUE(contains(path, "pseudo-transient")) << path;
    } else {
      EXPECT_EQ(path, "newton");
    }
  }
}

TEST(Kinsol, NonConvergenceIsReportedNotThrown) {
  const CubicSystem sys(false);
  KinsolOptions o;
  o.max_iters = 1;
  const KinsolResult r = kinsol_solve(sys, std::vector<double>(sys.size(), 50.0), o);
  EXPECT_FALSE(r.converged);
  EXPECT_LT(r.flag, 0);
  EXPECT_GT(r.residual_norm, o.ftol);
}

// --- callbacks that throw: the message reaches the user, with the SUNDIALS flag ---

TEST_P(BandAndSparse, IdaResidualThrowingInCalcIc) {
  const LinearDae inner(GetParam());
  const Faulty sys(inner, Faulty::Fault::residual_throws);
  const SolverError e = solver_error_of([&] { integrate(sys, linear_start(inner), linear_options(1e-6)); });
  const std::string m = e.what();
  EXPECT_TRUE(contains(m, "boom inside the residual")) << m;
  EXPECT_TRUE(contains(m, "std::runtime_error")) << m;
  EXPECT_TRUE(contains(m, "IDACalcIC failed (IDA_RES_FAIL, flag -8)")) << m;
  EXPECT_EQ(e.flag(), -8);
}

TEST_P(BandAndSparse, IdaResidualThrowingDuringTheSteps) {
  const LinearDae inner(GetParam());
  const Faulty sys(inner, Faulty::Fault::residual_throws, 0.3);
  const SolverError e = solver_error_of([&] { integrate(sys, linear_start(inner), linear_options(1e-6)); });
  const std::string m = e.what();
  EXPECT_TRUE(contains(m, "boom inside the residual")) << m;
  EXPECT_TRUE(contains(m, "IDASolve failed (IDA_RES_FAIL, flag -8) at t = ")) << m;
  EXPECT_EQ(e.flag(), -8);
  // The time reached: the last step before the failing one, short of 0.3.
  EXPECT_GT(e.time(), 0.0);
  EXPECT_LT(e.time(), 0.3);
}

TEST_P(BandAndSparse, IdaJacobianThrowing) {
  const LinearDae inner(GetParam());
  for (double from_t : {0.0, 0.3}) {  // in IDACalcIC's Jacobian, then in the stepping one
    const Faulty sys(inner, Faulty::Fault::jacobian_throws, from_t);
    const SolverError e = solver_error_of([&] { integrate(sys, linear_start(inner), linear_options(1e-6)); });
    const std::string m = e.what();
    EXPECT_TRUE(contains(m, "boom inside the Jacobian")) << m;
    EXPECT_TRUE(contains(m, "IDA_LSETUP_FAIL")) << m;
    EXPECT_TRUE(contains(m, from_t == 0.0 ? "IDACalcIC failed" : "IDASolve failed")) << m;
    EXPECT_TRUE(contains(m, from_t == 0.0 ? "initial-condition Jacobian callback" : " Jacobian callback")) << m;
    EXPECT_LT(e.flag(), 0);
  }
}

TEST(Ida, InputErrorInTheResidualStaysAnInputError) {
  const LinearDae inner(false);
  const Faulty sys(inner, Faulty::Fault::residual_input_error);
  try {
    integrate(sys, linear_start(inner), linear_options(1e-6));
    ADD_FAILURE() << "nothing thrown";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_TRUE(contains(m, "material.mu_s = -1: must be positive")) << m;
    EXPECT_TRUE(contains(m, "IDA_RES_FAIL")) << m;
  }
}

TEST_P(BandAndSparse, KinsolResidualThrowing) {
  const CubicSystem inner(GetParam());
  const Faulty sys(inner, Faulty::Fault::residual_throws);
  const std::vector<double> y0(inner.size(), 1.0);
  const SolverError a = solver_error_of([&] { kinsol_solve(sys, y0, KinsolOptions{}); });
  EXPECT_TRUE(contains(a.what(), "boom inside the residual")) << a.what();
  EXPECT_TRUE(contains(a.what(), "KINSol failed (KIN_SYSFUNC_FAIL, flag -13)")) << a.what();
  EXPECT_EQ(a.flag(), -13);
  // steady_solve does not hide it behind its continuation fallback.
  const SolverError b = solver_error_of([&] { steady_solve(sys, y0, KinsolOptions{}, 1.0); });
  EXPECT_TRUE(contains(b.what(), "boom inside the residual")) << b.what();
  EXPECT_TRUE(contains(b.what(), "KIN_SYSFUNC_FAIL")) << b.what();
  // Continuation only: the residual is first evaluated by steady_solve itself.
  KinsolOptions ptc;
  ptc.method = KinsolOptions::Method::ptc;
  const SolverError c = solver_error_of([&] { steady_solve(sys, y0, ptc, 1.0); });
  EXPECT_TRUE(contains(c.what(), "boom inside the residual")) << c.what();
}

TEST_P(BandAndSparse, KinsolJacobianThrowing) {
  const CubicSystem inner(GetParam());
  const Faulty sys(inner, Faulty::Fault::jacobian_throws);
  const std::vector<double> y0(inner.size(), 1.0);
  const SolverError a = solver_error_of([&] { kinsol_solve(sys, y0, KinsolOptions{}); });
  EXPECT_TRUE(contains(a.what(), "boom inside the Jacobian")) << a.what();
  EXPECT_TRUE(contains(a.what(), "KIN_LSETUP_FAIL")) << a.what();
  EXPECT_LT(a.flag(), 0);
  for (auto method : {KinsolOptions::Method::automatic, KinsolOptions::Method::ptc}) {
    KinsolOptions o;
    o.method = method;
    const SolverError b = solver_error_of([&] { steady_solve(sys, y0, o, 1.0); });
    EXPECT_TRUE(contains(b.what(), "boom inside the Jacobian")) << b.what();
    EXPECT_TRUE(contains(b.what(), "KIN_LSETUP_FAIL")) << b.what();
    if (method == KinsolOptions::Method::ptc) {
      EXPECT_TRUE(contains(b.what(), "pseudo-transient step")) << b.what();
    }
  }
}

TEST(Ida, ErrorWeightFailureNamesTheUnknown) {
  const LinearDae inner(false);
  const Faulty sys(inner, Faulty::Fault::nan_scale);
  const SolverError e = solver_error_of([&] { integrate(sys, linear_start(inner), linear_options(1e-6)); });
  EXPECT_TRUE(contains(e.what(), "IDACalcIC failed (IDA_ILL_INPUT")) << e.what();
  EXPECT_TRUE(contains(e.what(), "error-weight callback failed: unknown 0")) << e.what();
}

// --- a recoverable residual failure ---

TEST_P(BandAndSparse, IdaRecoversFromAPositiveResidualReturn) {
  const LinearDae inner(GetParam());
  // +1 at the first evaluation of the first step (t > 0): IDA retries with a smaller step.
  const Faulty sys(inner, Faulty::Fault::recoverable_once, 1e-300);
  const IdaOptions o = linear_options(1e-6);
  const IdaResult r = integrate(sys, linear_start(inner), o);
  EXPECT_EQ(sys.recoverable_returns, 1);
  EXPECT_DOUBLE_EQ(r.t, o.t_end);
  EXPECT_LT(linear_error(inner, r.t, r.y.data()), 20 * o.rtol);
}

TEST(Ida, PositiveReturnAtTheFirstCalcIcEvaluationIsReported) {
  // IDACalcIC cannot retry its first evaluation: IDA_FIRST_RES_FAIL, with advice.
  const LinearDae inner(false);
  const Faulty sys(inner, Faulty::Fault::recoverable_once);
  const SolverError e = solver_error_of([&] { integrate(sys, linear_start(inner), linear_options(1e-6)); });
  EXPECT_TRUE(contains(e.what(), "IDACalcIC failed (IDA_FIRST_RES_FAIL, flag -12)")) << e.what();
  EXPECT_TRUE(contains(e.advice(), "initial state")) << e.advice();
}
