// Steady solves of a DaeSystem by SUNDIALS KINSOL: exact Newton (Jacobian at every iteration)
// with a line search and explicit tolerances. The residual max-norm of the result is recomputed
// here, not taken from KINSOL's return code.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "ngf/model/dae_system.hpp"
#include "ngf/solvers/ida_driver.hpp"

namespace ngf {

struct KinsolOptions {
  double ftol = 1e-10;        // target of the scaled residual max-norm
  double steptol = 1e-14;     // scaled step tolerance
  int max_iters = 100;
  bool line_search = true;
  // Newton iterations per Jacobian evaluation and factorisation: 1 is exact Newton; more is
  // modified Newton (the factorisation reused while the residual falls), for starts already close
  // to the solution (a prolonged coarse solution). Continuation steps always use exact Newton.
  int max_setup_calls = 1;
  // Pseudo-transient term: solves F(y, (y - y_ref)/dt) = 0 when dt > 0 (one backward-Euler step).
  double dt = 0.0;
  const std::vector<double>* y_ref = nullptr;
  // Optional: true when a state has collapsed to the no-flow solution (g -> 0); pseudo-transient
  // continuation stops there with a SolverError saying so.
  std::function<bool(const std::vector<double>&)> collapsed;
  // Chunks (optional): KINSOL runs chunks[0] iterations, then chunks[1], ... on the same
  // factorisation machinery, going on only while each chunk cuts the scaled residual max-norm
  // by chunk_drop (0 < chunk_drop < 1), so that a solve that is not converging stops early. The
  // chunks replace max_iters (their sum is the cap).
  std::vector<int> chunks;
  double chunk_drop = 0.1;
  // steady_solve: Newton first, continuation as the fallback (auto); Newton only; continuation
  // from the first guess.
  enum class Method { automatic, newton, ptc } method = Method::automatic;
  // Optional: told of every residual evaluation (F of the state tried), for progress output.
  std::function<void(const double* F, long size)> on_residual;
};

struct KinsolResult {
  std::vector<double> y;
  int flag = 0;                 // KINSOL return flag
  double residual_norm = 0.0;   // our own scaled max-norm of F(y, 0)
  bool converged = false;       // residual_norm <= ftol (and finite)
  SolverStats stats;
};

// Scaled residual max-norm max_k |F_k(y, y' = 0)| / scale_k; infinity if F is not finite.
double steady_residual_norm(const DaeSystem& sys, const std::vector<double>& y);

// One KINSOL solve from y0. Does not throw on non-convergence: check `converged`. Throws
// SolverError naming KINSOL's flag and the exception's message when the system's residual or
// Jacobian threw (an InputError is rethrown as InputError).
KinsolResult kinsol_solve(const DaeSystem& sys, std::vector<double> y0, const KinsolOptions& opt);

// Steady solve: Newton from y0; if that fails, pseudo-transient continuation (backward-Euler
// steps of growing size, each solved by Newton, the step grown as the residual falls) and a
// final Newton solve. Throws SolverError if no verified steady state is reached. A residual or
// Jacobian that throws ends the solve at once (as in kinsol_solve): no fallback hides it.
KinsolResult steady_solve(const DaeSystem& sys, std::vector<double> y0, const KinsolOptions& opt,
                          double time_scale, std::string* path = nullptr);

}  // namespace ngf

namespace ngf {
// Wall time (s) of one Jacobian evaluation, factorisation and solve of the system's linear
// algebra at state y: the cost floor that benchmark times are reported against.
double time_factor_and_solve(const DaeSystem& sys, const std::vector<double>& y, int repeats = 5);
}  // namespace ngf
