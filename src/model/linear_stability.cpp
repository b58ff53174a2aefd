// Linear stability of g = 0 (see include/ngf/model/linear_stability.hpp).
#include "ngf/model/linear_stability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ngf {

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

// Max over rows of |diag| + the off-diagonal entries: a bound of the spectral radius.
double row_norm(const SymTridiagonal& T) {
  const std::size_t n = T.diag.size();
  double r = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    r = std::max(r, std::abs(T.diag[i]) + (i > 0 ? T.off[i - 1] : 0.0) + (i + 1 < n ? T.off[i] : 0.0));
  return r;
}

// Pivots of the LDL^T factorisation of sigma I - T, forward (top-down); a zero pivot is moved
// to a tiny negative value (counted as an eigenvalue above sigma) so the recurrence goes on.
double next_pivot(double sigma, double d, double e, double q_prev, double pivmin) {
  double q = sigma - d - (q_prev != 0.0 ? e * e / q_prev : 0.0);
  if (std::abs(q) < pivmin) q = -pivmin;
  return q;
}

// Number of eigenvalues of T above sigma (Sylvester: the negative pivots of sigma I - T).
int count_above(const SymTridiagonal& T, double sigma, double pivmin) {
  int count = 0;
  double q = 0.0;
  for (std::size_t i = 0; i < T.diag.size(); ++i) {
    q = next_pivot(sigma, T.diag[i], i > 0 ? T.off[i - 1] : 0.0, q, pivmin);
    if (q < 0.0) ++count;
  }
  return count;
}

// The eigenvector of sigma I - T (sigma at or just above lambda_max: every pivot positive) from
// its twisted factorisation: forward pivots qf, backward pivots qb, the twist k where
// gamma_k = qf_k + qb_k - (sigma - d_k) is smallest; x_k = 1, and outwards from k
// x_i = (e_i / qf_i) x_(i+1) above the twist, x_i = (e_(i-1) / qb_i) x_(i-1) below it.
std::vector<double> twisted_log_vector(const SymTridiagonal& T, double sigma) {
  const int n = static_cast<int>(T.diag.size());
  std::vector<double> qf(n), qb(n), x(n, 0.0);
  for (int i = 0; i < n; ++i)
    qf[i] = sigma - T.diag[i] - (i > 0 ? T.off[i - 1] * T.off[i - 1] / qf[i - 1] : 0.0);
  for (int i = n - 1; i >= 0; --i)
    qb[i] = sigma - T.diag[i] - (i + 1 < n ? T.off[i] * T.off[i] / qb[i + 1] : 0.0);
  int k = 0;
  double best = INFINITY;
  for (int i = 0; i < n; ++i) {
    const double gamma = std::abs(qf[i] + qb[i] - (sigma - T.diag[i]));
    if (gamma < best) best = gamma, k = i;
  }
  // (the pivots used are positive in exact arithmetic; the floor only guards a last-bit slip)
  const double tiny = std::numeric_limits<double>::min();
  for (int i = k - 1; i >= 0; --i) x[i] = x[i + 1] + std::log(T.off[i] / std::max(qf[i], tiny));
  for (int i = k + 1; i < n; ++i) x[i] = x[i - 1] + std::log(T.off[i - 1] / std::max(qb[i], tiny));
  const double top = *std::max_element(x.begin(), x.end());
  for (double& v : x) v -= top;
  return x;
}

}  // namespace

LeadingEigen leading_eigen(const SymTridiagonal& T) {
  const std::size_t n = T.diag.size();
  if (n == 0 || T.off.size() + 1 != n) throw std::invalid_argument("leading_eigen: off must have n - 1 entries, n >= 1");
  for (double e : T.off)
    if (!(e > 0.0)) throw std::invalid_argument("leading_eigen: off-diagonal entries must be positive");
  const double norm = row_norm(T);
  const double pivmin = std::max(std::numeric_limits<double>::min(), eps * eps * norm * norm);
  // lambda_max lies between the largest diagonal entry (a Rayleigh quotient) and the Gershgorin
  // bound, taken strictly above so that sigma I - T is positive definite at the upper end
  double lo = *std::max_element(T.diag.begin(), T.diag.end()), hi = lo;
  for (std::size_t i = 0; i < n; ++i) hi = std::max(hi, T.diag[i] + (i > 0 ? T.off[i - 1] : 0.0) + (i + 1 < n ? T.off[i] : 0.0));
  hi += 2.0 * eps * norm;
  for (int it = 0; it < 400 && hi - lo > eps * (std::abs(lo) + std::abs(hi)) + eps * eps * norm; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (count_above(T, mid, pivmin) > 0 ? lo : hi) = mid;
  }
  LeadingEigen out;
  out.lambda = 0.5 * (lo + hi);
  out.log_mode = twisted_log_vector(T, hi);
  // Sturm counts are exact for T with every entry perturbed by a few ulp of |sigma - d_i| and of
  // e_i: that moves lambda by y^T dT y at most (y the unit eigenvector), plus the interval left
  const double top = *std::max_element(out.log_mode.begin(), out.log_mode.end());
  double yy = 0.0, dev = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double y = std::exp(out.log_mode[i] - top);
    const double y_next = i + 1 < n ? std::exp(out.log_mode[i + 1] - top) : 0.0;
    yy += y * y;
    dev += std::abs(out.lambda - T.diag[i]) * y * y + (i + 1 < n ? 2.0 * T.off[i] * y * y_next : 0.0);
  }
  out.error = 4.0 * eps * dev / yy + (hi - lo);
  return out;
}

SymTridiagonal linearised_operator(const AntiPlaneModel& model, const std::vector<double>& mu) {
  if (!model.one_dimensional()) throw std::invalid_argument("linearised_operator: 1D models only");
  const int n = model.cells();
  if (static_cast<int>(mu.size()) != n) throw std::invalid_argument("linearised_operator: mu needs one entry per cell");
  const FaceGrid& grid = model.grid();
  const std::vector<FluidityBC> gbc = grid.flatten(model.spec().g_bc);
  const Material& m = model.spec().material;
  const double A2d2 = m.A * m.A * m.d * m.d;
  SymTridiagonal T;
  T.diag.resize(n);
  T.off.resize(n > 0 ? n - 1 : 0);
  for (int c = 0; c < n; ++c) {
    const double V = grid.fluidity_volume(c);
    double diag = mu[c] - m.mu_s;
    for (int k = 0; k < 2; ++k) {
      const Face& F = grid.faces()[grid.cell_faces(c)[k]];
      const bool dirichlet = !F.interior() && gbc[F.bnd].kind == FluidityBC::dirichlet;
      if (F.interior() || dirichlet) diag -= A2d2 * F.ag_h / V;
      if (F.interior() && F.L == c) T.off[c] = A2d2 * F.ag_h / std::sqrt(V * grid.fluidity_volume(F.R));
    }
    T.diag[c] = diag;
  }
  return T;
}

OnsetMode leading_mode(const AntiPlaneModel& model, const std::vector<double>& mu) {
  const LeadingEigen e = leading_eigen(linearised_operator(model, mu));
  OnsetMode out;
  out.lambda = e.lambda;
  out.lambda_error = e.error;
  // the eigenfunction of L is V^(-1/2) times that of the symmetric form
  const int n = model.cells();
  out.log_mode.resize(n);
  for (int c = 0; c < n; ++c) out.log_mode[c] = e.log_mode[c] - 0.5 * std::log(model.grid().fluidity_volume(c));
  const double top = *std::max_element(out.log_mode.begin(), out.log_mode.end());
  out.mode.resize(n);
  for (int c = 0; c < n; ++c) {
    out.log_mode[c] -= top;
    out.mode[c] = std::exp(out.log_mode[c]);
  }
  return out;
}

double galerkin_amplitude(const AntiPlaneModel& model, const std::vector<double>& mu, const OnsetMode& m) {
  if (!m.unstable()) return 0.0;
  const Material& mat = model.spec().material;
  double pp = 0.0, pr = 0.0;  // <phi, phi> and <phi, (s mu phi)^alpha phi>
  for (int c = 0; c < model.cells(); ++c) {
    const double V = model.grid().fluidity_volume(c), phi = m.mode[c];
    const double s = rheology::rate_to_inertial(mat, model.P_rate(c));
    pp += V * phi * phi;
    pr += V * std::pow(s * mu[c] * phi, mat.alpha) * phi * phi;
  }
  return std::pow(m.lambda * pp / (mat.b * pr), 1.0 / mat.alpha);
}

}  // namespace ngf
