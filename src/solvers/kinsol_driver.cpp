// KINSOL driver and pseudo-transient continuation (see kinsol_driver.hpp). The callbacks never
// let an exception escape; what they caught reaches the user with KINSOL's flag.
#include "ngf/solvers/kinsol_driver.hpp"

#include <kinsol/kinsol.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/core.h>
#include <limits>

#include "ngf/errors.hpp"
#include "sundials_common.hpp"

namespace ngf {

namespace {

struct KinUser {
  const DaeSystem* sys;
  double dt;                       // 0: steady
  const std::vector<double>* y_ref;
  std::vector<double> yp;
  const detail::LinearAlgebra* la = nullptr;
  detail::CallbackError error;     // what a callback caught, rethrown after KINSol
  const std::function<void(const double*, long)>* on_residual = nullptr;
};

// A positive (recoverable) return passes through: KINSOL shortens a full Newton step on it (its
// line search treats it as fatal; see KINSetMaxNewtonStep below).
int kin_residual(N_Vector u, N_Vector f, void* user) noexcept {
  auto* U = static_cast<KinUser*>(user);
  return detail::guarded(U->error, "residual callback", [&] {
    const double* y = N_VGetArrayPointer(u);
    const double* yp = nullptr;
    if (U->dt > 0) {
      for (std::size_t k = 0; k < U->yp.size(); ++k) U->yp[k] = (y[k] - (*U->y_ref)[k]) / U->dt;
      yp = U->yp.data();
    }
    const int r = U->sys->residual(0.0, y, yp, N_VGetArrayPointer(f));
    if (r == 0 && U->on_residual && *U->on_residual) (*U->on_residual)(N_VGetArrayPointer(f), N_VGetLength(f));
    return r;
  });
}

int kin_jacobian(N_Vector u, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector) noexcept {
  auto* U = static_cast<KinUser*>(user);
  return detail::guarded(U->error, "Jacobian callback", [&] {
    const double cj = U->dt > 0 ? 1.0 / U->dt : 0.0;
    return detail::fill_jacobian(*U->sys, 0.0, cj, N_VGetArrayPointer(u), nullptr, J, U->la);
  });
}

// SUNDIALS messages are not printed: failures reach the user as SolverError with advice.
void quiet_kin(int, const char*, const char*, char*, void*) noexcept {}

struct KinMem {
  void* mem = nullptr;
  explicit KinMem(SUNContext ctx) : mem(KINCreate(ctx)) {
    if (!mem) throw SolverError("KINCreate failed");
  }
  ~KinMem() { KINFree(&mem); }
};

long counter(int (*get)(void*, long*), void* mem, const char* name) {
  long v = 0;
  detail::check_flag(get(mem, &v), name);
  return v;
}

double scaled_max(const DaeSystem& sys, const std::vector<double>& F) {
  std::vector<double> s(sys.size());
  sys.residual_scales(s.data());
  double m = 0.0;
  for (std::size_t k = 0; k < F.size(); ++k) {
    const double v = std::abs(F[k]) / s[k];
    if (!std::isfinite(v)) return std::numeric_limits<double>::infinity();
    m = std::max(m, v);
  }
  return m;
}

// steady_residual_norm where the solvers call the residual themselves: a residual that throws
// fails as it does inside KINSOL's callbacks (a SolverError naming it and `context`).
double checked_norm(const DaeSystem& sys, const std::vector<double>& y, const std::string& context, int flag) {
  detail::CallbackError error;
  double r = 0.0;
  if (detail::guarded(error, "residual", [&] {
        r = steady_residual_norm(sys, y);
        return 0;
      }) != 0)
    error.rethrow(context, flag, 0.0);
  return r;
}

}  // namespace

double steady_residual_norm(const DaeSystem& sys, const std::vector<double>& y) {
  std::vector<double> F(sys.size());
  if (sys.residual(0.0, y.data(), nullptr, F.data()) != 0) return std::numeric_limits<double>::infinity();
  return scaled_max(sys, F);
}

KinsolResult kinsol_solve(const DaeSystem& sys, std::vector<double> y0, const KinsolOptions& opt) {
  const auto t_start = std::chrono::steady_clock::now();
  const long n = sys.size();
  detail::Context ctx;
  detail::Vector u(n, ctx.ctx), uscale(n, ctx.ctx), fscale(n, ctx.ctx);
  std::copy(y0.begin(), y0.end(), u.data());
  sys.unknown_scales(uscale.data());
  sys.residual_scales(fscale.data());
  for (long k = 0; k < n; ++k) {
    uscale.data()[k] = 1.0 / uscale.data()[k];
    fscale.data()[k] = 1.0 / fscale.data()[k];
  }
  KinUser user{&sys, opt.dt, opt.y_ref, std::vector<double>(opt.dt > 0 ? n : 0), nullptr, {}, &opt.on_residual};
  KinMem kin(ctx.ctx);
  void* mem = kin.mem;
  detail::check_flag(KINInit(mem, kin_residual, u.v), "KINInit");
  detail::check_flag(KINSetErrHandlerFn(mem, quiet_kin, nullptr), "KINSetErrHandlerFn");
  detail::check_flag(KINSetUserData(mem, &user), "KINSetUserData");
  detail::LinearAlgebra la(sys, u.v, ctx.ctx);
  user.la = &la;
  detail::check_flag(KINSetLinearSolver(mem, la.LS, la.A), "KINSetLinearSolver");
  detail::check_flag(KINSetJacFn(mem, kin_jacobian), "KINSetJacFn");
  detail::check_flag(KINSetMaxSetupCalls(mem, std::max(1, opt.max_setup_calls)), "KINSetMaxSetupCalls");
  detail::check_flag(KINSetFuncNormTol(mem, opt.ftol), "KINSetFuncNormTol");
  detail::check_flag(KINSetScaledStepTol(mem, opt.steptol), "KINSetScaledStepTol");
  detail::check_flag(KINSetNumMaxIters(mem, opt.max_iters), "KINSetNumMaxIters");
  detail::check_flag(KINSetMaxBetaFails(mem, 50), "KINSetMaxBetaFails");
  // KINSOL's line search treats a failed (non-finite) residual after its first trial as fatal;
  // capping the scaled Newton step (ln g changes by a few units per cell at most) keeps exp(ln g)
  // finite while the search grows the step.
  detail::check_flag(KINSetMaxNewtonStep(mem, 10.0 * std::sqrt(static_cast<double>(n))), "KINSetMaxNewtonStep");
  KinsolResult res;
  SolverStats done;  // of the chunks before the last (KINSol resets its counters)
  if (opt.chunks.empty()) {
    res.flag = KINSol(mem, u.v, opt.line_search ? KIN_LINESEARCH : KIN_NONE, uscale.v, fscale.v);
  } else {
    // Each KINSol call initialises its linear solver, and KLU's initialisation forces a fresh
    // analysis and factorisation (about four refactorisations on a 2D grid, its memory included);
    // from the second chunk on the initialisation is skipped, so the next setup refactorises with
    // the pattern and pivot order of the previous chunk (a pivot too small still triggers KLU's
    // full factorisation, SUNDIALS' condition check).
    double r_prev = checked_norm(sys, y0, "steady residual before KINSol (chunked)", 0);
    for (std::size_t c = 0; c < opt.chunks.size(); ++c) {
      detail::check_flag(KINSetNumMaxIters(mem, std::max(1, opt.chunks[c])), "KINSetNumMaxIters");
      res.flag = KINSol(mem, u.v, opt.line_search ? KIN_LINESEARCH : KIN_NONE, uscale.v, fscale.v);
      if (user.error) break;
      la.LS->ops->initialize = nullptr;
      const double r = checked_norm(sys, std::vector<double>(u.data(), u.data() + n),
                                    "steady residual after a KINSol chunk", res.flag);
      if (r <= opt.ftol || !(r <= opt.chunk_drop * r_prev) || c + 1 == opt.chunks.size()) break;
      r_prev = r;
      done.newton_iters += counter(KINGetNumNonlinSolvIters, mem, "KINGetNumNonlinSolvIters");
      done.residual_evals += counter(KINGetNumFuncEvals, mem, "KINGetNumFuncEvals");
      done.jacobian_evals += counter(KINGetNumJacEvals, mem, "KINGetNumJacEvals");
    }
  }
  // Non-convergence is the caller's to judge (res.converged), a callback that threw is not: it
  // is rethrown with the flag, whatever KINSol returned, so that no exception is swallowed.
  const std::string step = opt.dt > 0 ? fmt::format(" in a pseudo-transient step (dt = {:.6g} s)", opt.dt) : "";
  const std::string flag = fmt::format("{}, flag {}", detail::kin_flag_name(res.flag), res.flag);
  if (user.error) user.error.rethrow(fmt::format("KINSol failed ({}){}", flag, step), res.flag, 0.0);
  res.y.assign(u.data(), u.data() + n);
  res.residual_norm =
      checked_norm(sys, res.y, fmt::format("steady residual check after KINSol ({}){}", flag, step), res.flag);
  if (opt.dt > 0) {  // convergence of the pseudo-transient step itself
    detail::Vector F(n, ctx.ctx);
    const bool ok = kin_residual(u.v, F.v, &user) == 0;
    if (user.error) user.error.rethrow(fmt::format("residual check after KINSol{}", step), res.flag, 0.0);
    res.converged = ok && scaled_max(sys, std::vector<double>(F.data(), F.data() + n)) <= opt.ftol;
  } else {
    res.converged = res.residual_norm <= opt.ftol;
  }
  res.stats.newton_iters = counter(KINGetNumNonlinSolvIters, mem, "KINGetNumNonlinSolvIters") + done.newton_iters;
  res.stats.residual_evals = counter(KINGetNumFuncEvals, mem, "KINGetNumFuncEvals") + done.residual_evals;
  res.stats.jacobian_evals = counter(KINGetNumJacEvals, mem, "KINGetNumJacEvals") + done.jacobian_evals;
  res.stats.linear_setups = res.stats.jacobian_evals;  // one setup (factorisation) per Jacobian
  res.stats.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return res;
}

KinsolResult steady_solve(const DaeSystem& sys, std::vector<double> y0, const KinsolOptions& opt,
                          double time_scale, std::string* path) {
  // The direct attempt gets a bounded number of iterations: from a usable guess exact Newton
  // converges in far fewer, and a failing attempt should not cost more than the continuation.
  // kinsol_solve throws only when a callback threw: that propagates, it is no convergence failure.
  KinsolResult direct;
  if (opt.method != KinsolOptions::Method::ptc) {
    KinsolOptions first = opt;
    if (opt.method == KinsolOptions::Method::automatic) first.max_iters = std::min(opt.max_iters, 25);
    direct = kinsol_solve(sys, y0, first);
    if (!direct.converged && first.max_setup_calls > 1) {  // modified Newton stalled: exact Newton
      first.max_setup_calls = 1;
      const SolverStats spent = direct.stats;
      direct = kinsol_solve(sys, y0, first);
      direct.stats += spent;
    }
    if (direct.converged) {
      if (path) *path = "newton";
      return direct;
    }
    if (opt.method == KinsolOptions::Method::newton)
      throw SolverError(fmt::format("Newton did not converge (flag {}, residual {:.3g} after {} iterations; "
                                    "solver.steady_method = \"newton\" has no fallback)",
                                    direct.flag, direct.residual_norm, direct.stats.newton_iters),
                        direct.flag, 0.0,
                        "use solver.steady_method = \"auto\" (pseudo-transient continuation as the fallback), "
                        "grid sequencing, or mode = \"transient-to-steady\"");
  }
  // Pseudo-transient continuation along the system's time derivative (for a steady-only form,
  // a pseudo-time the system provides for this purpose).
  SolverStats total = direct.stats;
  std::vector<double> y = y0;
  double r_old =
      checked_norm(sys, y, "steady residual at the start of pseudo-transient continuation (before KINSOL)", 0);
  // The first step is sized by the residual (switched evolution relaxation): the fluidity rows
  // are relative rates, so ln g moves by about 0.1 per step at first. A fixed first step of
  // 0.1 t0 from a start with rates ~1e10 (uniform g = 1e-12) asks Newton for a change of ln g
  // by ~20, which it makes about one unit per iteration (the rates scale as 1/g).
  const double dt0 = 0.1 * time_scale / std::max(1.0, std::isfinite(r_old) ? r_old : 1.0);
  double dt = dt0;
  const double r_start = r_old;
  int step = 0;
  const int max_steps = 400;
  KinsolOptions ptc = opt;
  ptc.max_iters = 20;
  ptc.max_setup_calls = 1;
  for (; step < max_steps; ++step) {
    ptc.dt = dt;
    // A pseudo-time step need only be solved well relative to the residual it starts from: its
    // terms are of that size (mu ~ 1e10 from g = 1e-12), so round-off alone keeps it above
    // solver.ftol there. The final Newton solve below meets solver.ftol.
    ptc.ftol = std::isfinite(r_old) ? std::max(opt.ftol, 1e-8 * r_old) : opt.ftol;
    ptc.y_ref = &y;
    KinsolResult r = kinsol_solve(sys, y, ptc);
    total += r.stats;
    if (!r.converged) {
      dt *= 0.25;
      if (dt < 1e-11 * dt0) break;
      continue;
    }
    y = r.y;
    if (opt.collapsed && opt.collapsed(y))
      throw SolverError(fmt::format("no flowing steady state: pseudo-transient continuation collapses towards "
                                    "g = 0 (after {} steps)", step + 1),
                        0, 0.0,
                        "the scene appears to be below its onset of flow (the drive too weak for the "
                        "geometry); mode = \"transient-to-steady\" shows the arrest in time");
    const double r_new = r.residual_norm;
    // Switched evolution relaxation, with a floor on the growth: backward Euler is stable for
    // any step, and the relaxation towards steady state can be slow while the residual stalls.
    dt *= std::clamp(r_old / std::max(r_new, 1e-300), 2.0, 10.0);
    r_old = r_new;
    if (r_new < 1e-3 || dt > 1e6 * time_scale) {
      KinsolResult fin = kinsol_solve(sys, y, opt);
      total += fin.stats;
      if (fin.converged) {
        fin.stats = total;
        if (path)
          *path = fmt::format("{}pseudo-transient continuation ({} steps) + newton",
                              opt.method == KinsolOptions::Method::ptc ? "" : "newton failed; ", step + 1);
        return fin;
      }
    }
  }
  const std::string first_try = opt.method == KinsolOptions::Method::ptc
                                    ? std::string("")
                                    : fmt::format("Newton failed (flag {}, residual {:.3g}) and ", direct.flag,
                                                  direct.residual_norm);
  throw SolverError(fmt::format("no steady state found: {}pseudo-transient continuation stalled after {} steps "
                                "(residual {:.3g} from {:.3g})",
                                first_try, step, r_old, r_start),
                    direct.flag, 0.0,
                    "try mode = \"transient-to-steady\" to follow the evolution (it also shows whether the "
                    "scene arrests), a coarser or less stretched grid, or a different initial state");
}

}  // namespace ngf

namespace ngf {

double time_factor_and_solve(const DaeSystem& sys, const std::vector<double>& y, int repeats) {
  const long n = sys.size();
  detail::Context ctx;
  detail::Vector x(n, ctx.ctx), b(n, ctx.ctx);
  detail::LinearAlgebra la(sys, x.v, ctx.ctx);
  detail::check_flag(SUNLinSolInitialize(la.LS), "SUNLinSolInitialize");
  double best = INFINITY;
  for (int r = 0; r < repeats; ++r) {
    std::fill(b.data(), b.data() + n, 1.0);
    const auto t0 = std::chrono::steady_clock::now();
    if (detail::fill_jacobian(sys, 0.0, 0.0, y.data(), nullptr, la.A, &la) != 0) throw SolverError("Jacobian evaluation failed");
    if (SUNLinSolSetup(la.LS, la.A) != 0) throw SolverError("benchmark floor: the Jacobian is singular");
    if (SUNLinSolSolve(la.LS, la.A, x.v, b.v, 0.0) != 0) throw SolverError("benchmark floor: linear solve failed");
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

}  // namespace ngf
