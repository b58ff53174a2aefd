// Shared pieces of the run loop (see run_common.hpp).
#include "run_common.hpp"

#include <algorithm>
#include <cmath>

#include "ngf/errors.hpp"
#include "ngf/version.hpp"
#include <fmt/core.h>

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

KinsolOptions kinsol_options(const Case& c, double g_nominal, double& arrest_log_g, const std::vector<double>* y0) {
  KinsolOptions kopt;
  kopt.ftol = c.number("solver.ftol");
  const long max_iters = c.integer("solver.max_iters");
  if (!(kopt.ftol > 0.0 && kopt.ftol < 1.0)) throw InputError("solver.ftol must lie in (0, 1)");
  if (max_iters < 1 || max_iters > 100000) throw InputError("solver.max_iters must lie in [1, 100000]");
  kopt.max_iters = static_cast<int>(max_iters);
  const std::string method = c.str("solver.steady_method");
  kopt.method = method == "newton" ? KinsolOptions::Method::newton
              : method == "ptc"    ? KinsolOptions::Method::ptc
                                   : KinsolOptions::Method::automatic;
  const double arrest_ratio = c.number("solver.arrest_ratio");
  if (!(arrest_ratio > 0.0 && arrest_ratio < 1.0)) throw InputError("solver.arrest_ratio must lie in (0, 1)");
  arrest_log_g = std::log(arrest_ratio * g_nominal);
  if (y0 && !y0->empty()) arrest_log_g = std::min(arrest_log_g, max_log_g(*y0) - std::log(1e3));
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

KinsolResult finish_sequenced(const DaeSystem& sys, const std::vector<double>& start,
                              const std::vector<double>& first_guess, const std::vector<double>& estimate,
                              const std::string& first_desc, const KinsolOptions& kopt, double t0,
                              const std::string& coarse_path, const SolverStats& coarse_stats,
                              const std::string& grid, std::string& path) {
  const bool automatic = kopt.method == KinsolOptions::Method::automatic;
  std::string here;
  KinsolResult r;
  try {
    r = steady_solve(sys, start, kopt, t0, &here);
  } catch (const SolverError& first) {
    if (!coarse_path.empty()) {
      // the prolonged coarse solution was a worse start than the scene's own: start again from it
      r = steady_solve(sys, automatic ? estimate : first_guess, kopt, t0, &here);
      here = "sequenced start failed; " + here;
    } else {
      // A given first guess far from the steady state (a uniform g decades off) can fail where
      // the scene's estimate, built from the local rheology, does not: retry from it, and say so.
      if (!automatic || first_desc == "estimate") throw;
      try {
        r = steady_solve(sys, estimate, kopt, t0, &here);
      } catch (const SolverError& again) {
        throw SolverError(fmt::format("{} from the scene's estimate; from the first guess ({}): {}", again.what(),
                                      first_desc, first.what()),
                          again.flag(), again.time(), again.advice());
      }
      here = fmt::format("first guess ({}) failed: {}; from the scene's estimate: {}", first_desc, first.what(), here);
    }
  }
  r.stats += coarse_stats;
  const std::string level = fmt::format("{} on {}", here, grid);
  path = coarse_path.empty() ? level : coarse_path + "; " + level;
  return r;
}

KinsolResult reduced_from_dynamic(const DaeSystem& reduced, const KinsolResult& dynamic, const std::string& dynamic_path,
                                  const KinsolOptions& kopt, double t0, std::string& path) {
  std::string red_path;
  KinsolResult r = steady_solve(reduced, dynamic.y, kopt, t0, &red_path);
  r.stats += dynamic.stats;
  path = fmt::format("dynamic form: {}; reduced form from it: {}", dynamic_path, red_path);
  return r;
}

void finish_transient(const Case& c, const DaeSystem& sys, const IdaResult& r, bool arrested, bool steady,
                      const KinsolOptions& kopt, std::vector<double>& y, RunOutput& out, std::string& path,
                      SolverStats& kin_stats, double& dw, double& dlng) {
  const std::string mode = c.str("case.mode");
  if (arrested) {
    out.state = "arrested";
    path = fmt::format("IDA to t = {:.6g} s; g collapsed towards 0 (arrest)", r.t);
    return;
  }
  if (mode != "transient-to-steady") {
    out.state = "transient";
    path = fmt::format("IDA to t = {:.6g} s", r.t);
    return;
  }
  if (!steady)
    throw SolverError(fmt::format("no steady state by t = {:.6g} s: the steady measure max|t0 dg/dt|/g stayed above "
                                  "solver.ss_tol = {:.3g}", r.t, c.number("solver.ss_tol")),
                      0, r.t, "raise solver.t_end, or loosen solver.ss_tol");
  path = fmt::format("IDA to steady state at t = {:.6g} s", r.t);
  if (c.flag("solver.polish")) {
    const KinsolResult k = kinsol_solve(sys, y, kopt);
    kin_stats = k.stats;
    if (!k.converged)
      throw SolverError(fmt::format("KINSOL polish of the detected steady state did not converge (flag {}, residual {:.3g})",
                                    k.flag, k.residual_norm),
                        k.flag, r.t, "tighten solver.ss_tol so that the transient gets closer to steady state");
    std::vector<double> scale(sys.size());
    sys.unknown_scales(scale.data());
    dw = 0.0;
    dlng = 0.0;
    for (std::size_t i = 0; i + 1 < y.size(); i += 2) {
      dw = std::max(dw, std::abs(k.y[i] - y[i]) / scale[i]);
      dlng = std::max(dlng, std::abs(k.y[i + 1] - y[i + 1]));
    }
    y = k.y;
    path += " + KINSOL polish";
  }
  out.state = "steady";
}

void verify_final_state(const Case& c, const DaeSystem& sys, const std::vector<double>& y, double t_final,
                        RunOutput& out, double& res_norm, double& res_tol) {
  if (!all_finite(y)) throw SolverError("the final state has non-finite values", 0, t_final, "report this case");
  res_norm = steady_residual_norm(sys, y);
  res_tol = residual_tolerance(c);
  // `converged`: the final state passes the steady residual check (for a transient: its end
  // state happens to be steady; an arrested state never is).
  out.converged = out.state != "arrested" && res_norm <= res_tol;
  if (out.state == "steady" && !out.converged) {
    const bool unpolished = c.str("case.mode") == "transient-to-steady" && !c.flag("solver.polish");
    throw SolverError(fmt::format("the final state fails the residual check: {:.3g} > {:.3g}", res_norm, res_tol), 0,
                      t_final,
                      unpolished ? "without the polish the detected state is accepted within 2 ss_tol + rtol + atol, and "
                                   "IDA meets its tolerances in a weighted RMS norm only: set solver.rtol to ss_tol / 10 "
                                   "or below, or solver.polish = true"
                                 : "report this case");
  }
  out.y = y;
}

void common_summary(nlohmann::json& s, const Case& c, const std::string& scene, const RunOutput& out, double res_norm,
                    double res_tol, const std::string& path, double seconds) {
  const std::string mode = c.str("case.mode");
  s["ngf_version"] = ngf::version;
  s["case"] = c.name();
  s["scene"] = scene;
  s["form"] = c.str("case.form");
  s["mode"] = mode;
  s["state"] = out.state;
  s["converged"] = out.converged;
  if (mode != "steady") s["end_time_reached"] = out.state == "transient";
  s["flowing"] = out.state != "arrested";
  s["residual_max_norm"] = res_norm;
  s["residual_tolerance"] = res_tol;
  s["solve_path"] = path;
  s["solve_wall_time_s"] = seconds;
}

namespace {
bool finite_json(const nlohmann::json& v) {
  if (v.is_number_float()) return std::isfinite(v.get<double>());
  if (v.is_structured())
    for (const auto& e : v)
      if (!finite_json(e)) return false;
  return true;
}
}  // namespace

void check_outputs_finite(const ResultData& data, const nlohmann::json& summary, double t_final) {
  for (const auto* group : {&data.fields, &data.local, &data.series_scalars, &data.series_fields})
    for (const auto& fld : *group)
      if (!all_finite(fld.values))
        throw SolverError("output '" + fld.name + "' has non-finite values; no output written", 0, t_final);
  for (const auto& [k, v] : summary.items())
    if (!finite_json(v)) throw SolverError("summary value '" + k + "' is not finite; no output written", 0, t_final);
}

}  // namespace ngf::detail
