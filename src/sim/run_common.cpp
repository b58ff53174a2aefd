// Shared pieces of the run loop (see run_common.hpp).
#include "run_common.hpp"

#include <algorithm>
#include <cmath>

#include "ngf/errors.hpp"

namespace ngf::detail {

double max_log_g(const std::vector<double>& y) {
  double m = -INFINITY;
  for (std::size_t k = 1; k < y.size(); k += 2) m = std::max(m, y[k]);
  return m;
}

double steady_measure(const double* yp, long size, double t0) {
  double m = 0.0;
  for (long k = 1; k < size; k += 2) m = std::max(m, std::abs(yp[k]));
  return m * t0;
}

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

nlohmann::json stats_json(const SolverStats& s) {
  return {{"steps", s.steps},           {"residual_evals", s.residual_evals}, {"jacobian_evals", s.jacobian_evals},
          {"newton_iters", s.newton_iters}, {"error_test_fails", s.error_test_fails},
          {"convergence_fails", s.convergence_fails}, {"wall_seconds", s.wall_seconds}};
}

KinsolOptions kinsol_options(const Case& c, double g_nominal, double& arrest_log_g) {
  KinsolOptions kopt;
  kopt.ftol = c.number("solver.ftol");
  const long max_iters = c.integer("solver.max_iters");
  if (!(kopt.ftol > 0.0 && kopt.ftol < 1.0)) throw InputError("solver.ftol must lie in (0, 1)");
  if (max_iters < 1 || max_iters > 100000) throw InputError("solver.max_iters must lie in [1, 100000]");
  kopt.max_iters = static_cast<int>(max_iters);
  const double arrest_ratio = c.number("solver.arrest_ratio");
  if (!(arrest_ratio > 0.0 && arrest_ratio < 1.0)) throw InputError("solver.arrest_ratio must lie in (0, 1)");
  arrest_log_g = std::log(arrest_ratio * g_nominal);
  const double a = arrest_log_g;
  kopt.collapsed = [a](const std::vector<double>& yy) { return max_log_g(yy) < a; };
  return kopt;
}

IdaOptions ida_options(Case& c, double t0) {
  IdaOptions iopt;
  iopt.rtol = c.number("solver.rtol");
  iopt.atol = c.number("solver.atol");
  if (!(iopt.rtol > 0.0 && iopt.rtol < 1.0)) throw InputError("solver.rtol must lie in (0, 1)");
  if (!(iopt.atol > 0.0)) throw InputError("solver.atol must be positive");
  if (c.is_auto("solver.t_end")) c.resolve("solver.t_end", 1e4 * t0);
  iopt.t_end = c.number("solver.t_end");
  if (!(iopt.t_end > 0.0)) throw InputError("solver.t_end must be positive (s)");
  iopt.max_steps = c.integer("solver.max_steps");
  if (iopt.max_steps < 1) throw InputError("solver.max_steps must be at least 1");
  iopt.output_times = c.list("solver.output_times");
  if (iopt.output_times.empty()) {
    const long n_out = c.integer("solver.n_out");
    if (n_out < 2) throw InputError("solver.n_out must be at least 2");
    const double t_first = std::min(1e-3 * t0, iopt.t_end / n_out);
    iopt.output_times.push_back(0.0);
    for (long k = 0; k < n_out; ++k)
      iopt.output_times.push_back(t_first * std::pow(iopt.t_end / t_first, static_cast<double>(k) / (n_out - 1)));
    iopt.output_times.back() = iopt.t_end;  // exactly, not one rounding away
  }
  for (std::size_t k = 0; k < iopt.output_times.size(); ++k) {
    const double t = iopt.output_times[k];
    if (!(t >= 0.0 && t <= iopt.t_end) || (k > 0 && !(t > iopt.output_times[k - 1])))
      throw InputError("solver.output_times must increase and lie in [0, solver.t_end]");
  }
  if (!(c.number("solver.ss_tol") > 0.0)) throw InputError("solver.ss_tol must be positive");
  return iopt;
}

double residual_tolerance(const Case& c) {
  double tol = c.number("solver.ftol");
  if (c.str("case.mode") == "transient-to-steady" && !c.flag("solver.polish"))
    tol = std::max(tol, 2.0 * c.number("solver.ss_tol") + c.number("solver.rtol") + c.number("solver.atol"));
  return tol;
}

}  // namespace ngf::detail
