// Time integration of a DaeSystem by SUNDIALS IDA (variable-order BDF): consistent initial
// values by IDACalcIC, output at requested times, a per-step monitor that may stop the run.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ngf/model/dae_system.hpp"

namespace ngf {

struct IdaOptions {
  // Error tolerance per unknown: (rtol + atol) times the system's unknown scale (for ln g an
  // absolute tolerance, i.e. relative on g; for w relative to the wall speed).
  double rtol = 1e-6;
  double atol = 1e-8;
  double t_end = 1.0;          // (s)
  std::vector<double> output_times;  // increasing, within (0, t_end]
  long max_steps = 200000;     // total internal steps of this run
  double h_init = 0.0;         // first step (0: IDA's choice)
  // Fluidity scale g_ref (1/s) of the error weights of the differential unknowns u = ln g: the
  // tolerance on ln g is (rtol + atol) max(1, g_ref / g), at most kMaxLogGTolerance (as for w:
  // relative to the quantity where it is larger than its scale, absolute at the scale below it).
  // 0: (rtol + atol) on ln g everywhere (relative on g however small g is).
  double g_scale = 0.0;
};

// The largest tolerance on ln g that g_scale may give a cell far below it (g known to 10 %).
inline constexpr double kMaxLogGTolerance = 0.1;

struct SolverStats {
  long steps = 0, residual_evals = 0, jacobian_evals = 0, newton_iters = 0;
  long error_test_fails = 0, convergence_fails = 0, linear_setups = 0;
  double wall_seconds = 0.0;
  // Adds the counts and times of another solve (e.g. the levels of a sequenced solve).
  SolverStats& operator+=(const SolverStats& b) {
    steps += b.steps;
    residual_evals += b.residual_evals;
    jacobian_evals += b.jacobian_evals;
    newton_iters += b.newton_iters;
    error_test_fails += b.error_test_fails;
    convergence_fails += b.convergence_fails;
    linear_setups += b.linear_setups;
    wall_seconds += b.wall_seconds;
    return *this;
  }
};

// Called at each output time with the interpolated state.
using OutputFn = std::function<void(double t, const double* y, const double* yp)>;
// Called after each internal step; returning true stops the integration there.
using MonitorFn = std::function<bool(double t, const double* y, const double* yp)>;

struct IdaResult {
  std::vector<double> y, yp;
  double t = 0.0;
  bool stopped_by_monitor = false;
  SolverStats stats;
};

// An IDA integration in segments: the stages of a schedule run one after another on one session,
// each from consistent initial values at its start, and no step crosses a segment's end.
class IdaSession {
 public:
  // opt: rtol, atol, max_steps (over all segments), h_init; t_end and output_times are not used.
  IdaSession(const DaeSystem& sys, const IdaOptions& opt);
  ~IdaSession();
  IdaSession(const IdaSession&) = delete;
  IdaSession& operator=(const IdaSession&) = delete;

  // Solves the algebraic unknowns of a state in place for its differential ones.
  using AlgebraicSolve = std::function<void(double* y)>;
  // (Re)starts at time t from y: the differential part is kept, the algebraic part and y' come
  // from `solve_algebraic` and the residual (exact) when given, else from IDACalcIC with the
  // system as it is now (its trial step towards t_next > t). The BDF history restarts at order 1.
  // Throws SolverError as integrate() does.
  void start(double t, const std::vector<double>& y, double t_next, const AlgebraicSolve& solve_algebraic = {});
  // Steps to t_stop exactly and never beyond (IDASetStopTime), calls on_output at each of
  // `outputs` (increasing; those at or before t() get the current state) as it is passed, and
  // monitor after every step (true stops there). Returns true if the monitor stopped it.
  bool advance(double t_stop, const std::vector<double>& outputs, const OutputFn& on_output = {},
               const MonitorFn& monitor = {});

  double t() const;
  const double* y() const;
  const double* yp() const;
  long size() const;
  SolverStats stats() const;  // all segments so far

 private:
  void finish_start(double t, double t_next);
  struct Impl;
  std::unique_ptr<Impl> p_;
};

// Integrates from t = 0 and y0 (differential part given; algebraic part and y' computed by
// IDACalcIC). Throws SolverError on failure, its text naming the IDA call, flag and time reached
// and, when the system's residual or Jacobian threw, the exception's type and message (an
// InputError is rethrown as InputError). A positive (recoverable) residual return makes IDA
// retry with a smaller step, except at IDACalcIC's first evaluation (flag IDA_FIRST_RES_FAIL).
IdaResult integrate(const DaeSystem& sys, std::vector<double> y0, const IdaOptions& opt,
                    const OutputFn& on_output = {}, const MonitorFn& monitor = {});

}  // namespace ngf
