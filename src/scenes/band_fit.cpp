// Shear-band diagnostics: Levenberg-Marquardt fit of omega/omega0 = (A0/2)[erf((R_c - r)/delta) + 1]
// to a radial profile (parameters R_c/L, ln delta, A0 internally, L = data range), with the
// ill-conditioning flags of band_fit.hpp, and the first level crossing of a vertical profile.
#include "ngf/scenes/band_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

namespace ngf {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMaxIterations = 200;
constexpr double kStepTol = 1e-10;   // relative change of the parameters
constexpr double kGradTol = 1e-14;   // per point, on the gradient of 0.5 sum res^2 (scaled parameters)
constexpr double kExactRms = 1e-15;  // a residual this small is an exact fit
constexpr double kMaxLogStep = 1.0;  // |d ln delta| per step: delta changes by at most a factor e
constexpr double kCondMax = 1e12;
// erf(x) = 1/2 at x = 0.4769362762...: the 25 %-75 % width of the model is 2 x delta.
constexpr double kWidth2575 = 2.0 * 0.4769362762044699;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Internal parameters q = (R_c / L, ln delta, A0).
struct Problem {
  std::vector<double> r, v;
  double L = 1.0;

  double delta(const Vec3& q) const { return std::exp(q[1]); }

  // Residuals model - v and the Jacobian with respect to q.
  void eval(const Vec3& q, Eigen::VectorXd& res, Eigen::MatrixX3d* J) const {
    const std::size_t n = r.size();
    const double Rc = q[0] * L, d = delta(q), A0 = q[2];
    res.resize(static_cast<Eigen::Index>(n));
    if (J) J->resize(static_cast<Eigen::Index>(n), 3);
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      const double x = (Rc - r[i]) / d;
      const double shape = 0.5 * std::erfc(-x);  // (erf(x) + 1) / 2 without cancellation
      res[k] = A0 * shape - v[i];
      if (J) {
        const double g = A0 * std::exp(-x * x) * std::numbers::inv_sqrtpi;  // A0 exp(-x^2)/sqrt(pi)
        (*J)(k, 0) = g * L / d;  // d model / d (R_c / L)
        (*J)(k, 1) = -g * x;     // d model / d ln delta
        (*J)(k, 2) = shape;      // d model / d A0
      }
    }
  }
};

// First crossing of `level` going down from index i0 (the profile decreases with r).
double falling_crossing(const std::vector<double>& r, const std::vector<double>& v, std::size_t i0,
                        double level) {
  for (std::size_t i = i0 + 1; i < r.size(); ++i) {
    if (v[i] < level && v[i - 1] >= level) {
      const double t = (v[i - 1] - level) / (v[i - 1] - v[i]);
      return r[i - 1] + t * (r[i] - r[i - 1]);
    }
  }
  return kNaN;
}

bool finite3(double a, double b, double c) { return std::isfinite(a) && std::isfinite(b) && std::isfinite(c); }

// The finite points sorted by r, with what the first guess and the flags need from them.
struct Points {
  Problem P;             // the sorted points; P.L = range once fittable()
  bool dropped = false;  // a non-finite point was dropped
  std::size_t imax = 0;  // index of the maximum of v
  double r_min = kNaN, r_max = kNaN, range = kNaN, v_max = kNaN, v_min = kNaN;
  double h_min = std::numeric_limits<double>::infinity();  // smallest positive spacing of r
  std::size_t distinct = 0;                                // number of distinct r

  bool fittable() const { return distinct >= 3 && range > 0.0; }
};

// Finite points sorted by r; dropping a non-finite point flags the fit.
Points finite_sorted_points(const std::vector<double>& r_in, const std::vector<double>& v_in) {
  Points d;
  std::vector<std::pair<double, double>> pts;
  pts.reserve(r_in.size());
  for (std::size_t i = 0; i < r_in.size(); ++i) {
    if (std::isfinite(r_in[i]) && std::isfinite(v_in[i]))
      pts.emplace_back(r_in[i], v_in[i]);
    else
      d.dropped = true;
  }
  std::stable_sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  Problem& P = d.P;
  for (const auto& [ri, vi] : pts) {
    P.r.push_back(ri);
    P.v.push_back(vi);
  }
  const std::size_t n = P.r.size();
  if (n == 0) return d;
  d.r_min = P.r.front();
  d.r_max = P.r.back();
  d.range = d.r_max - d.r_min;
  d.imax = static_cast<std::size_t>(std::max_element(P.v.begin(), P.v.end()) - P.v.begin());
  d.v_max = P.v[d.imax];
  d.v_min = *std::min_element(P.v.begin(), P.v.end());
  d.distinct = 1;
  for (std::size_t i = 1; i < n; ++i) {
    const double h = P.r[i] - P.r[i - 1];
    if (h > 0.0) {
      d.h_min = std::min(d.h_min, h);
      ++d.distinct;
    }
  }
  if (d.fittable()) P.L = d.range;
  return d;
}

// Where the iteration starts, and the bounds it keeps ln delta in.
struct Start {
  Vec3 q;                // first guess of (R_c / L, ln delta, A0)
  Vec3 typ;              // step scales
  double ln_lo, ln_hi;   // bounds on ln delta
};

// First guess from the data.
Start first_guess(const Points& d) {
  const Problem& P = d.P;
  const double A0g = std::clamp(d.v_max, 1e-3, 1.5);
  double Rcg = falling_crossing(P.r, P.v, d.imax, 0.5 * A0g);
  if (!std::isfinite(Rcg)) Rcg = 0.5 * (d.r_min + d.r_max);
  const double r75 = falling_crossing(P.r, P.v, d.imax, 0.75 * A0g);
  const double r25 = falling_crossing(P.r, P.v, d.imax, 0.25 * A0g);
  double dg = (r25 - r75) / kWidth2575;
  if (!(std::isfinite(dg) && dg > 0.0)) dg = 0.1 * d.range;
  Start s;
  s.ln_lo = std::log(d.range) - 50.0;
  s.ln_hi = std::log(d.range) + 10.0;
  s.q = Vec3(Rcg / P.L, std::clamp(std::log(dg), s.ln_lo, s.ln_hi), A0g);
  s.typ = Vec3(1.0 + std::abs(s.q[0]), 1.0, std::max(std::abs(d.v_max), 1e-300));  // step scales
  return s;
}

struct Iteration {
  Vec3 q;  // the last accepted parameters
  bool converged = false;
  int iterations = 0;
};

// Levenberg-Marquardt from s.q, ln delta kept within [s.ln_lo, s.ln_hi].
Iteration levenberg_marquardt(const Problem& P, const Start& s) {
  Vec3 q = s.q;
  Eigen::VectorXd res, res_new;
  Eigen::MatrixX3d J;
  P.eval(q, res, &J);
  double cost = 0.5 * res.squaredNorm();
  Mat3 JtJ = J.transpose() * J;
  Vec3 g = J.transpose() * res;
  Vec3 D = JtJ.diagonal();  // Marquardt scaling, running maximum (More 1978)
  double lambda = 1e-3;
  double nu = 2.0;
  bool converged = false;
  int it = 0;
  const double n_d = static_cast<double>(P.r.size());
  while (it < kMaxIterations) {
    if (!std::isfinite(cost) || !g.allFinite()) break;
    if (cost <= 0.5 * n_d * kExactRms * kExactRms || g.cwiseAbs().maxCoeff() <= kGradTol * n_d) {
      converged = true;
      break;
    }
    ++it;
    D = D.cwiseMax(JtJ.diagonal());
    const double dfloor = 1e-12 * std::max(D.maxCoeff(), 1e-300);
    Mat3 A = JtJ;
    for (int k = 0; k < 3; ++k) A(k, k) += lambda * std::max(D[k], dfloor);
    Vec3 h = A.ldlt().solve(-g);
    if (!h.allFinite()) break;
    if (std::abs(h[1]) > kMaxLogStep) h *= kMaxLogStep / std::abs(h[1]);
    Vec3 q_new = q + h;
    q_new[1] = std::clamp(q_new[1], s.ln_lo, s.ln_hi);
    h = q_new - q;
    bool small = true;
    for (int k = 0; k < 3; ++k) small = small && std::abs(h[k]) <= kStepTol * std::max(std::abs(q[k]), s.typ[k]);
    P.eval(q_new, res_new, nullptr);
    const double cost_new = 0.5 * res_new.squaredNorm();
    const double pred = -(g.dot(h) + 0.5 * h.dot(JtJ * h));
    const double rho = (pred > 0.0 && std::isfinite(cost_new)) ? (cost - cost_new) / pred : -1.0;
    if (rho > 0.0 || (small && cost_new <= cost)) {
      q = q_new;
      P.eval(q, res, &J);
      cost = 0.5 * res.squaredNorm();
      JtJ = J.transpose() * J;
      g = J.transpose() * res;
      lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
      nu = 2.0;
    } else {
      lambda *= nu;
      nu *= 2.0;
    }
    if (small) {  // the step no longer changes the parameters (accepted or at round-off level)
      converged = true;
      break;
    }
    if (lambda > 1e30) break;
  }
  return {q, converged, it};
}

// Condition number of J^T J in the unit-free parameters (R_c/L, delta/L, A0); infinite if the
// eigenvalues fail or the matrix is singular.
double condition_number(Eigen::MatrixX3d Jn, double L, double delta) {
  Jn.col(1) *= L / delta;  // d/d(delta/L) = (L/delta) d/d ln delta
  const Eigen::SelfAdjointEigenSolver<Mat3> es(Jn.transpose() * Jn, Eigen::EigenvaluesOnly);
  const Vec3 ev = es.eigenvalues();
  if (es.info() == Eigen::Success && ev[0] > 0.0) return ev[2] / ev[0];
  return std::numeric_limits<double>::infinity();
}

// The fitted values at the end of the iteration, the residual rms, ok and the ill-conditioning flags.
ErfFit assess(const Points& d, const Iteration& fit) {
  const Problem& P = d.P;
  const Vec3& q = fit.q;
  const std::size_t n = P.r.size();
  ErfFit out;
  out.R_c = q[0] * P.L;
  out.delta = P.delta(q);
  out.A0 = q[2];
  out.iterations = fit.iterations;
  Eigen::VectorXd res;
  Eigen::MatrixX3d J;
  P.eval(q, res, &J);
  out.rms = std::sqrt(res.squaredNorm() / static_cast<double>(n));
  const bool finite = finite3(out.R_c, out.delta, out.A0) && std::isfinite(out.rms) && J.allFinite();
  out.ok = fit.converged && finite;
  const double cond = finite ? condition_number(J, P.L, out.delta) : std::numeric_limits<double>::infinity();
  out.ill_conditioned = d.dropped || !finite || n < 5 || d.v_max <= 0.1 || d.v_min >= 0.5 * d.v_max ||
                        out.R_c < d.r_min || out.R_c > d.r_max || out.delta > d.range ||
                        out.delta < 1e-3 * d.h_min || !(cond <= kCondMax);
  return out;
}

}  // namespace

// Degenerate inputs: sizes differ, no finite point, or fewer than 3 distinct r: no fit, R_c =
// delta = rms = NaN, A0 = max v (NaN if none), ok = false, ill_conditioned = true. Otherwise the
// returned values are finite; with no band in the data (e.g. all zero) R_c and delta stay near
// the fallback guess (mid-range, a tenth of the range) or drift outside the range, and the fit
// is flagged. The condition number is that of J^T J in the unit-free (R_c/L, delta/L, A0).
ErfFit fit_erf_band(const std::vector<double>& r_in, const std::vector<double>& v_in) {
  ErfFit out;
  out.R_c = out.delta = out.A0 = out.rms = kNaN;
  out.ill_conditioned = true;
  if (r_in.size() != v_in.size()) return out;
  const Points d = finite_sorted_points(r_in, v_in);
  out.A0 = d.v_max;  // NaN if no finite point
  // Fewer than 3 distinct abscissae cannot determine three parameters: no fit attempted.
  if (!d.fittable()) return out;
  return assess(d, levenberg_marquardt(d.P, first_guess(d)));
}

double crossing_height(const std::vector<double>& z, const std::vector<double>& v, double level) {
  if (z.size() != v.size() || z.size() < 2 || !std::isfinite(level)) return kNaN;
  for (std::size_t i = 1; i < z.size(); ++i)
    if (!(z[i] > z[i - 1]) || !std::isfinite(z[i - 1]) || !std::isfinite(z[i])) return kNaN;
  for (std::size_t i = 0; i < z.size(); ++i) {
    const double d0 = v[i] - level;
    if (d0 == 0.0) return z[i];  // touches the level at a point
    if (i + 1 == z.size()) break;
    const double d1 = v[i + 1] - level;
    if ((d0 < 0.0 && d1 > 0.0) || (d0 > 0.0 && d1 < 0.0)) {
      const double t = d0 / (d0 - d1);
      return z[i] + t * (z[i + 1] - z[i]);
    }
  }
  return kNaN;
}

}  // namespace ngf
