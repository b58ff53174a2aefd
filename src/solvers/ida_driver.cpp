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
  double log_g_scale = -INFINITY; // ln IdaOptions::g_scale (-inf: none)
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
// With a fluidity scale g_ref (IdaOptions::g_scale) ln g is held as w is: the tolerance on g is
// (rtol + atol) max(g, g_ref), i.e. (rtol + atol) max(1, g_ref / g) on ln g, at most
// kMaxLogGTolerance. Relative accuracy rtol on a g far below the nominal fluidity buys nothing
// where the end state is KINSOL's: such a cell's momentum coefficient P/g is far above the flowing
// cells', so its error hardly moves w, and w keeps its own tolerance. Without it a start-up from
// the default uniform g = 1e-3 g_nominal tracks the fast early relaxation of ln g to 1e-6 in
// every cell (split-bottom 120 x 60 at the default tolerances: IDA steps to the steady-state
// detector 760 -> 424; the polished end state is the same).
int ida_weights(N_Vector y, N_Vector ewt, void* user) noexcept {
  auto* U = static_cast<IdaUser*>(user);
  return detail::guarded(U->error, "error-weight callback", [&] {
    const double* yy = N_VGetArrayPointer(y);
    double* w = N_VGetArrayPointer(ewt);
    const long n = N_VGetLength(y);
    for (long k = 0; k < n; ++k) {
      double s = U->id[k] != 0.0 ? U->scale[k] : std::max(U->scale[k], std::abs(yy[k]));
      // the factor max(1, g_ref / g), capped (a NaN ln g gives 1: the residual reports it)
      if (U->id[k] != 0.0 && U->log_g_scale > -INFINITY)
        s *= std::max(1.0, std::min(std::exp(U->log_g_scale - yy[k]), kMaxLogGTolerance / U->tol));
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

struct IdaSession::Impl {
  const DaeSystem& sys;
  IdaOptions opt;
  long n;
  detail::Context ctx;
  detail::Vector y, yp, id, yo, ypo;
  std::vector<double> coef, scale;
  IdaMem ida;
  std::string ida_message;
  detail::LinearAlgebra la;
  IdaUser user;
  bool initialised = false;
  double t = 0.0;
  long steps = 0;            // steps of all segments (the cap solver.max_steps)
  SolverStats done;          // counters of the segments before the current one (IDAReInit resets IDA's)
  double seconds = 0.0;

  Impl(const DaeSystem& s, const IdaOptions& o)
      : sys(s), opt(o), n(s.size()), y(n, ctx.ctx), yp(n, ctx.ctx), id(n, ctx.ctx), yo(n, ctx.ctx), ypo(n, ctx.ctx),
        coef(n), scale(n), ida(ctx.ctx), la(s, y.v, ctx.ctx),
        user{&s, &la, false, nullptr, nullptr, nullptr, o.rtol + o.atol,
             o.g_scale > 0.0 && std::isfinite(o.g_scale) ? std::log(o.g_scale) : -INFINITY, {}} {
    sys.derivative_coefficients(coef.data());
    sys.unknown_scales(scale.data());
    sys.differential_ids(id.data());
    user.id = id.data();
    user.coef = coef.data();
    user.scale = scale.data();
  }

  SolverStats current() const {
    void* mem = ida.mem;
    SolverStats s;
    if (!initialised) return s;
    s.steps = counter(IDAGetNumSteps, mem, "IDAGetNumSteps");
    s.residual_evals = counter(IDAGetNumResEvals, mem, "IDAGetNumResEvals");
    s.jacobian_evals = counter(IDAGetNumJacEvals, mem, "IDAGetNumJacEvals");
    s.newton_iters = counter(IDAGetNumNonlinSolvIters, mem, "IDAGetNumNonlinSolvIters");
    s.error_test_fails = counter(IDAGetNumErrTestFails, mem, "IDAGetNumErrTestFails");
    s.convergence_fails = counter(IDAGetNumNonlinSolvConvFails, mem, "IDAGetNumNonlinSolvConvFails");
    s.linear_setups = counter(IDAGetNumLinSolvSetups, mem, "IDAGetNumLinSolvSetups");
    return s;
  }
};

IdaSession::IdaSession(const DaeSystem& sys, const IdaOptions& opt) {
  if (!sys.is_transient()) throw InputError("this form has no time derivative: use mode = \"steady\"");
  p_ = std::make_unique<Impl>(sys, opt);
}
IdaSession::~IdaSession() = default;

double IdaSession::t() const { return p_->t; }
const double* IdaSession::y() const { return p_->y.data(); }
const double* IdaSession::yp() const { return p_->yp.data(); }
long IdaSession::size() const { return p_->n; }

SolverStats IdaSession::stats() const {
  SolverStats s = p_->done;
  s += p_->current();
  s.wall_seconds = p_->seconds;
  return s;
}

void IdaSession::start(double t, const std::vector<double>& y0, double t_next, const AlgebraicSolve& solve_algebraic) {
  Impl& P = *p_;
  const auto t_start = std::chrono::steady_clock::now();
  if (static_cast<long>(y0.size()) != P.n) throw SolverError("integrate: initial state has wrong size");
  if (!(t_next > t)) throw std::logic_error("IdaSession::start: t_next must lie after t");
  std::copy(y0.begin(), y0.end(), P.y.data());
  std::fill(P.yp.data(), P.yp.data() + P.n, 0.0);
  void* mem = P.ida.mem;
  if (!P.initialised) {
    detail::check_flag(IDAInit(mem, ida_residual, t, P.y.v, P.yp.v), "IDAInit");
    detail::check_flag(IDASetErrHandlerFn(mem, keep_ida_message, &P.ida_message), "IDASetErrHandlerFn");
    detail::check_flag(IDASetUserData(mem, &P.user), "IDASetUserData");
    // Error weights from ida_weights (IDA's own rtol |y| would make the tolerance on ln g depend on
    // the units of g).
    detail::check_flag(IDAWFtolerances(mem, ida_weights), "IDAWFtolerances");
    detail::check_flag(IDASetLinearSolver(mem, P.la.LS, P.la.A), "IDASetLinearSolver");
    detail::check_flag(IDASetJacFn(mem, ida_jacobian), "IDASetJacFn");
    detail::check_flag(IDASetId(mem, P.id.v), "IDASetId");
    // One-step mode: IDASetMaxNumSteps counts per call, so the total is capped in advance().
    detail::check_flag(IDASetMaxNumSteps(mem, P.opt.max_steps), "IDASetMaxNumSteps");
    // After a successful step IDA keeps h only while the suggested ratio is in [1, 2] (its default)
    // and otherwise shrinks it by 10 % or more, which resets its count of steps at constant h: the
    // order cannot rise and each change of cj may cost a factorisation. Keeping h for ratios down
    // to 0.8 lets it rise. With the consistent start below, over ten split-bottom start-ups (120 x 60
    // variants): factorisations 245 -> 158, Newton iterations 3783 -> 3720; alone it changed neither.
    detail::check_flag(IDASetEtaFixedStepBounds(mem, 0.8, 2.0), "IDASetEtaFixedStepBounds");
    P.initialised = true;
  } else {
    // A new segment (a stage of a schedule): the BDF history restarts at order 1, so no step
    // carries the old drive's solution across the breakpoint. IDAReInit zeroes IDA's counters.
    P.done += P.current();
    detail::check_flag(IDAReInit(mem, t, P.y.v, P.yp.v), "IDAReInit");
  }
  P.t = t;
  if (solve_algebraic) {
    // Consistent values without IDACalcIC: the algebraic unknowns solved exactly for the
    // differential ones, then y' of each differential row from F(t, y, 0) + c y' = 0 (the residual
    // is linear in y' with the constant coefficients c). Exact where IDACalcIC's Newton iteration
    // would stop at its tolerance, and robust where y' is huge (a drive restarting on a fluidity
    // decayed by decades: yp ~ 1e29 leaves IDACalcIC's convergence test in round-off).
    solve_algebraic(P.y.data());
    std::vector<double> F(P.n);
    std::fill(P.yp.data(), P.yp.data() + P.n, 0.0);
    const int r = P.sys.residual(t, P.y.data(), P.yp.data(), F.data());
    if (r != 0) throw SolverError(fmt::format("the residual is not finite at the start of the segment at t = {:.6g} s", t), 0, t,
                                  "check the initial state");
    for (long k = 0; k < P.n; ++k)
      P.yp.data()[k] = P.id.data()[k] != 0.0 && P.coef[k] != 0.0 ? -F[k] / P.coef[k] : 0.0;
    for (long k = 0; k < P.n; ++k)
      if (!std::isfinite(P.yp.data()[k]) || !std::isfinite(P.y.data()[k]))
        throw SolverError(fmt::format("no finite consistent initial values at t = {:.6g} s (unknown {})", t, k), 0, t,
                          "check the initial state");
    finish_start(t, t_next);
    P.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return;
  }
  // IDACalcIC's Newton iteration gets its own Jacobian (detail::fill_ic_jacobian); the first
  // step of IDASolve sets up the linear solver afresh with the integration Jacobian.
  P.user.in_calc_ic = true;
  const int flag = IDACalcIC(mem, IDA_YA_YDP_INIT, t_next);
  P.user.in_calc_ic = false;
  // A recorded callback failure is rethrown even if IDA had returned success (it cannot: -1 is
  // fatal everywhere in IDA), so that no exception is ever swallowed.
  if (flag < 0 || P.user.error)
    ida_failed("IDACalcIC", flag, t, P.user, P.ida_message,
               flag == IDA_FIRST_RES_FAIL ? ida_advice(flag)
                                          : "no consistent initial values: the initial state may be far from "
                                            "admissible; check initial.g");
  detail::check_flag(IDAGetConsistentIC(mem, P.y.v, P.yp.v), "IDAGetConsistentIC");
  P.done += P.current();  // IDACalcIC's work (finish_start's IDAReInit zeroes the counters)
  finish_start(t, t_next);
  P.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
}

// The start of a segment from consistent (y, y'): the algebraic derivatives made consistent too,
// and IDA (re)initialised there with a first step sized for it.
// With w' = 0 (IDACalcIC leaves it so, as does the exact start) the first step's predictor
// y + h y' is off by h w' in w and the error test fails until h is tiny (split-bottom 120 x 60:
// three failures from IDA's first step of 8.9e-6 s down to 1.4e-7 s, then seven doublings, each
// with a new factorisation as cj halves). With w' consistent (one factorisation and solve) the
// predictor is right to first order, and the first step is sized for the second-order error of
// backward Euler: IDA's own choice h_ida = 0.5 / ||y'|| (the first-order term at half the
// tolerance) and the fastest rate lambda = max |(ln g)'| give h^2 ||y''|| / 2 ~ h^2 lambda / (4 h_ida)
// = 0.5 at h0 = sqrt(2 h_ida / lambda) (1.3e-5 s there), at most IDA's own cap 1e-3 t_end.
void IdaSession::finish_start(double t, double t_next) {
  Impl& P = *p_;
  void* mem = P.ida.mem;
  double h0 = P.opt.h_init;
  if (detail::consistent_algebraic_derivatives(P.sys, t, 1.0 / (t_next - t), P.y.data(), P.yp.data(), P.la, P.id.data(),
                                               P.coef.data(), P.y.v)) {
    P.done.jacobian_evals += 1;
    P.done.linear_setups += 1;
    detail::Vector ewt(P.n, P.ctx.ctx);
    if (P.opt.h_init <= 0.0 && ida_weights(P.y.v, ewt.v, &P.user) == 0) {
      double ss = 0.0, rate = 0.0;
      for (long k = 0; k < P.n; ++k) {
        ss += std::pow(P.yp.data()[k] * ewt.data()[k], 2);
        if (P.id.data()[k] != 0.0) rate = std::max(rate, std::abs(P.yp.data()[k]));
      }
      const double ypnorm = std::sqrt(ss / P.n);
      if (ypnorm > 0.0 && rate > 0.0) {
        const double h_ida = 0.5 / ypnorm;
        const double h = std::min(std::sqrt(2.0 * h_ida / rate), 1e-3 * P.opt.t_end);
        if (h > h_ida) h0 = h;
      }
    }
  }
  // (0: IDA's own choice; set at every start, since it applies to the next one)
  detail::check_flag(IDASetInitStep(mem, h0 > 0.0 ? h0 : 0.0), "IDASetInitStep");
  detail::check_flag(IDAReInit(mem, t, P.y.v, P.yp.v), "IDAReInit");
}

bool IdaSession::advance(double t_stop, const std::vector<double>& outputs, const OutputFn& on_output,
                         const MonitorFn& monitor) {
  Impl& P = *p_;
  if (!P.initialised) throw std::logic_error("IdaSession::advance before start");
  const auto t_start = std::chrono::steady_clock::now();
  void* mem = P.ida.mem;
  detail::check_flag(IDASetStopTime(mem, t_stop), "IDASetStopTime");
  std::size_t next_out = 0;
  // An output time at the start is the consistent initial state.
  while (next_out < outputs.size() && outputs[next_out] <= P.t) {
    if (on_output) on_output(outputs[next_out], P.y.data(), P.yp.data());
    ++next_out;
  }
  bool stopped = false;
  while (P.t < t_stop) {
    const int flag = IDASolve(mem, t_stop, &P.t, P.y.v, P.yp.v, IDA_ONE_STEP);
    if (flag < 0 || P.user.error) ida_failed("IDASolve", flag, P.t, P.user, P.ida_message, ida_advice(flag));
    ++P.steps;
    while (next_out < outputs.size() && outputs[next_out] <= P.t) {
      const double to = outputs[next_out];
      detail::check_flag(IDAGetDky(mem, to, 0, P.yo.v), "IDAGetDky");
      detail::check_flag(IDAGetDky(mem, to, 1, P.ypo.v), "IDAGetDky");
      if (on_output) on_output(to, P.yo.data(), P.ypo.data());
      ++next_out;
    }
    if (monitor && monitor(P.t, P.y.data(), P.yp.data())) {
      stopped = true;
      break;
    }
    if (flag == IDA_TSTOP_RETURN) break;
    if (P.steps >= P.opt.max_steps)
      throw SolverError(fmt::format("IDA reached solver.max_steps = {} at t = {:.6g} s", P.opt.max_steps, P.t),
                        IDA_TOO_MUCH_WORK, P.t, ida_advice(IDA_TOO_MUCH_WORK));
  }
  // (IDA returns exactly t_stop at its stop time)
  if (!stopped && P.t >= t_stop) P.t = t_stop;
  P.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return stopped;
}

IdaResult integrate(const DaeSystem& sys, std::vector<double> y0, const IdaOptions& opt,
                    const OutputFn& on_output, const MonitorFn& monitor) {
  IdaSession session(sys, opt);
  // IDACalcIC needs a time ahead of 0 to size its trial step: the first positive output time.
  double t_ic = opt.t_end;
  for (double t : opt.output_times)
    if (t > 0.0) {
      t_ic = std::min(t, opt.t_end);
      break;
    }
  session.start(0.0, y0, t_ic);
  IdaResult res;
  res.stopped_by_monitor = session.advance(opt.t_end, opt.output_times, on_output, monitor);
  res.t = session.t();
  res.y.assign(session.y(), session.y() + session.size());
  res.yp.assign(session.yp(), session.yp() + session.size());
  res.stats = session.stats();
  return res;
}

}  // namespace ngf
