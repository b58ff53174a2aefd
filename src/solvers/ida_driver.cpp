// IDA driver: the set-up calls in one fixed order, every return value checked; the callbacks
// never let an exception escape, and what they caught reaches the user with IDA's flag.
#include "ngf/solvers/ida_driver.hpp"

#include <ida/ida.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/core.h>

#include "ngf/errors.hpp"
#include "sundials_common.hpp"

namespace ngf {

namespace {

struct IdaUser {
  const DaeSystem* sys;
  const detail::LinearAlgebra* la;
  // Set while IDACalcIC runs: the Jacobian is then the one of its Newton iteration.
  bool in_calc_ic = false;
  const double* id = nullptr;
  const double* coef = nullptr;
  const double* scale = nullptr;  // the system's unknown scales
  double tol = 0.0;               // rtol + atol
  detail::CallbackError error;    // what a callback caught, rethrown after the IDA call
};

// A positive (recoverable) return of the system passes through: IDA retries with a smaller step.
int ida_residual(double t, N_Vector y, N_Vector yp, N_Vector r, void* user) noexcept {
  auto* U = static_cast<IdaUser*>(user);
  return detail::guarded(U->error, "residual callback", [&] {
    return U->sys->residual(t, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), N_VGetArrayPointer(r));
  });
}

int ida_jacobian(double t, double cj, N_Vector y, N_Vector yp, N_Vector, SUNMatrix J, void* user,
                 N_Vector, N_Vector, N_Vector) noexcept {
  auto* U = static_cast<IdaUser*>(user);
  if (U->in_calc_ic)
    return detail::guarded(U->error, "initial-condition Jacobian callback", [&] {
      return detail::fill_ic_jacobian(*U->sys, t, cj, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), J, U->la, U->id,
                                      U->coef);
    });
  return detail::guarded(U->error, "Jacobian callback", [&] {
    return detail::fill_jacobian(*U->sys, t, cj, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), J, U->la);
  });
}

// Error weights: 1/((rtol + atol) scale_k) for the fluidity unknowns ln g (an absolute tolerance
// on ln g, relative on g whatever the units of g) and 1/((rtol + atol) max(scale_k, |w_k|)) for
// the velocities (algebraic): relative to the wall speed, and to the velocity itself where it is
// faster. A start far more fluid than the steady state (a chute from g = 1e6 1/s) moves 1e6
// times faster than the nominal speed, and a tolerance of rtol w_scale on it would ask for
// relative accuracy 1e-12, below what the BDF steps can deliver (the error test fails at t = 0).
int ida_weights(N_Vector y, N_Vector ewt, void* user) noexcept {
  auto* U = static_cast<IdaUser*>(user);
  return detail::guarded(U->error, "error-weight callback", [&] {
    const double* yy = N_VGetArrayPointer(y);
    double* w = N_VGetArrayPointer(ewt);
    const long n = N_VGetLength(y);
    for (long k = 0; k < n; ++k) {
      const double s = U->id[k] != 0.0 ? U->scale[k] : std::max(U->scale[k], std::abs(yy[k]));
      if (!std::isfinite(s)) {
        // IDA would report only "the user-provided EwtSet function failed": say which unknown.
        U->error.note("error-weight callback",
                      fmt::format("unknown {} has y = {:.6g} and scale {:.6g}: no finite weight", k, yy[k], U->scale[k]));
        return -1;
      }
      w[k] = 1.0 / (U->tol * s);
    }
    return 0;
  });
}

// Keeps IDA's last error message for the SolverError text instead of printing it.
void keep_ida_message(int, const char*, const char* function, char* msg, void* user) noexcept {
  try {
    std::string& m = *static_cast<std::string*>(user);
    m = fmt::format("{}: {}", function, msg);
    while (!m.empty() && m.back() == ' ') m.pop_back();  // IDA ends some messages with a space
  } catch (...) {
  }
}

struct IdaMem {
  void* mem = nullptr;
  explicit IdaMem(SUNContext ctx) : mem(IDACreate(ctx)) {
    if (!mem) throw SolverError("IDACreate failed");
  }
  ~IdaMem() { IDAFree(&mem); }
};

std::string ida_advice(int flag) {
  switch (flag) {
    case IDA_TOO_MUCH_WORK: return "raise solver.max_steps or shorten solver.t_end";
    case IDA_FIRST_RES_FAIL:
      return "the residual is not finite at the initial state (IDACalcIC cannot retry its first evaluation); "
             "check the initial state";
    case IDA_ERR_FAIL:
    case IDA_CONV_FAIL:
      return "the solution may be singular here (e.g. g collapsing to 0); try a finer grid, "
             "tighter solver.rtol, or a different initial state";
    case IDA_TOO_MUCH_ACC: return "solver.rtol is too small for double precision";
    default: return "check the case parameters";
  }
}

// Throws for a failed IDA call: what a callback caught if it caught anything (then the IDA
// message adds nothing but h), else IDA's own message; the text names the call, the flag and
// the time reached.
[[noreturn]] void ida_failed(const char* call, int flag, double t, const IdaUser& user, const std::string& ida_message,
                             const std::string& advice) {
  const std::string context =
      fmt::format("{} failed ({}, flag {}) at t = {:.6g} s", call, detail::ida_flag_name(flag), flag, t);
  if (user.error) user.error.rethrow(context, flag, t);
  throw SolverError(fmt::format("{}: {}", context, ida_message.empty() ? "no message from IDA" : ida_message), flag,
                    t, advice);
}

long counter(int (*get)(void*, long*), void* mem, const char* name) {
  long v = 0;
  detail::check_flag(get(mem, &v), name);
  return v;
}

}  // namespace

IdaResult integrate(const DaeSystem& sys, std::vector<double> y0, const IdaOptions& opt,
                    const OutputFn& on_output, const MonitorFn& monitor) {
  const auto t_start = std::chrono::steady_clock::now();
  const long n = sys.size();
  if (static_cast<long>(y0.size()) != n) throw SolverError("integrate: initial state has wrong size");
  if (!sys.is_transient()) throw InputError("this form has no time derivative: use mode = \"steady\"");
  detail::Context ctx;
  detail::Vector y(n, ctx.ctx), yp(n, ctx.ctx), id(n, ctx.ctx);
  std::vector<double> coef(n), scale(n);
  sys.derivative_coefficients(coef.data());
  sys.unknown_scales(scale.data());
  std::copy(y0.begin(), y0.end(), y.data());
  std::fill(yp.data(), yp.data() + n, 0.0);
  sys.differential_ids(id.data());

  IdaMem ida(ctx.ctx);
  void* mem = ida.mem;
  detail::check_flag(IDAInit(mem, ida_residual, 0.0, y.v, yp.v), "IDAInit");
  std::string ida_message;
  detail::check_flag(IDASetErrHandlerFn(mem, keep_ida_message, &ida_message), "IDASetErrHandlerFn");
  detail::LinearAlgebra la(sys, y.v, ctx.ctx);
  IdaUser user{&sys, &la, false, id.data(), coef.data(), scale.data(), opt.rtol + opt.atol, {}};
  detail::check_flag(IDASetUserData(mem, &user), "IDASetUserData");
  // Error weights from ida_weights (IDA's own rtol |y| would make the tolerance on ln g depend on
  // the units of g).
  detail::check_flag(IDAWFtolerances(mem, ida_weights), "IDAWFtolerances");
  detail::check_flag(IDASetLinearSolver(mem, la.LS, la.A), "IDASetLinearSolver");
  detail::check_flag(IDASetJacFn(mem, ida_jacobian), "IDASetJacFn");
  detail::check_flag(IDASetId(mem, id.v), "IDASetId");
  detail::check_flag(IDASetStopTime(mem, opt.t_end), "IDASetStopTime");
  // One-step mode: IDASetMaxNumSteps counts per call, so the total is capped below.
  detail::check_flag(IDASetMaxNumSteps(mem, opt.max_steps), "IDASetMaxNumSteps");
  if (opt.h_init > 0) detail::check_flag(IDASetInitStep(mem, opt.h_init), "IDASetInitStep");

  // IDACalcIC needs a time ahead of 0 to size its trial step: the first positive output time.
  double t_ic = opt.t_end;
  for (double t : opt.output_times)
    if (t > 0.0) {
      t_ic = std::min(t, opt.t_end);
      break;
    }
  // IDACalcIC's Newton iteration gets its own Jacobian (detail::fill_ic_jacobian); the first
  // step of IDASolve sets up the linear solver afresh with the integration Jacobian.
  user.in_calc_ic = true;
  int flag = IDACalcIC(mem, IDA_YA_YDP_INIT, std::min(t_ic, opt.t_end));
  user.in_calc_ic = false;
  // A recorded callback failure is rethrown even if IDA had returned success (it cannot: -1 is
  // fatal everywhere in IDA), so that no exception is ever swallowed.
  if (flag < 0 || user.error)
    ida_failed("IDACalcIC", flag, 0.0, user, ida_message,
               flag == IDA_FIRST_RES_FAIL ? ida_advice(flag)
                                          : "no consistent initial values: the initial state may be far from "
                                            "admissible; check initial.g");
  detail::check_flag(IDAGetConsistentIC(mem, y.v, yp.v), "IDAGetConsistentIC");

  IdaResult res;
  std::size_t next_out = 0;
  detail::Vector yo(n, ctx.ctx), ypo(n, ctx.ctx);
  // An output time at 0 is the consistent initial state.
  while (next_out < opt.output_times.size() && opt.output_times[next_out] <= 0.0) {
    if (on_output) on_output(0.0, y.data(), yp.data());
    ++next_out;
  }
  double t = 0.0;
  long steps = 0;
  while (t < opt.t_end) {
    flag = IDASolve(mem, opt.t_end, &t, y.v, yp.v, IDA_ONE_STEP);
    if (flag < 0 || user.error) ida_failed("IDASolve", flag, t, user, ida_message, ida_advice(flag));
    ++steps;
    while (next_out < opt.output_times.size() && opt.output_times[next_out] <= t) {
      const double to = opt.output_times[next_out];
      detail::check_flag(IDAGetDky(mem, to, 0, yo.v), "IDAGetDky");
      detail::check_flag(IDAGetDky(mem, to, 1, ypo.v), "IDAGetDky");
      if (on_output) on_output(to, yo.data(), ypo.data());
      ++next_out;
    }
    if (monitor && monitor(t, y.data(), yp.data())) {
      res.stopped_by_monitor = true;
      break;
    }
    if (flag == IDA_TSTOP_RETURN) break;
    if (steps >= opt.max_steps)
      throw SolverError(fmt::format("IDA reached solver.max_steps = {} at t = {:.6g} s", opt.max_steps, t),
                        IDA_TOO_MUCH_WORK, t, ida_advice(IDA_TOO_MUCH_WORK));
  }
  res.t = t;
  res.y.assign(y.data(), y.data() + n);
  res.yp.assign(yp.data(), yp.data() + n);
  res.stats.steps = counter(IDAGetNumSteps, mem, "IDAGetNumSteps");
  res.stats.residual_evals = counter(IDAGetNumResEvals, mem, "IDAGetNumResEvals");
  res.stats.jacobian_evals = counter(IDAGetNumJacEvals, mem, "IDAGetNumJacEvals");
  res.stats.newton_iters = counter(IDAGetNumNonlinSolvIters, mem, "IDAGetNumNonlinSolvIters");
  res.stats.error_test_fails = counter(IDAGetNumErrTestFails, mem, "IDAGetNumErrTestFails");
  res.stats.convergence_fails = counter(IDAGetNumNonlinSolvConvFails, mem, "IDAGetNumNonlinSolvConvFails");
  res.stats.linear_setups = counter(IDAGetNumLinSolvSetups, mem, "IDAGetNumLinSolvSetups");
  res.stats.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return res;
}

}  // namespace ngf
