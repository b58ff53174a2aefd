// RAII ownership of SUNDIALS objects and the matrix sinks that receive Jacobian entries.
// Internal to solvers/: SUNDIALS types never appear in public headers. Version differences of
// the SUNDIALS API are kept in this file and its .cpp.
#pragma once
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "ngf/model/dae_system.hpp"

namespace ngf::detail {

struct Context {
  SUNContext ctx = nullptr;
  Context();
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
};

struct Vector {
  N_Vector v = nullptr;
  Vector(long n, SUNContext ctx);
  ~Vector();
  Vector(const Vector&) = delete;
  Vector& operator=(const Vector&) = delete;
  double* data() { return N_VGetArrayPointer(v); }
};

// Matrix and linear solver chosen by the system: band when it is banded (1D), else a CSR
// sparse matrix of the system's fixed pattern and KLU with AMD ordering.
struct LinearAlgebra {
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  bool banded = true;
  std::vector<long> row_ptr, cols;  // the fixed pattern (sparse case), restored before each fill
  LinearAlgebra(const DaeSystem& sys, N_Vector tmpl, SUNContext ctx);
  ~LinearAlgebra();
  LinearAlgebra(const LinearAlgebra&) = delete;
  LinearAlgebra& operator=(const LinearAlgebra&) = delete;
};

// Fills a SUNDIALS matrix from the system's Jacobian (zeroing it first).
int fill_jacobian(const DaeSystem& sys, double t, double cj, const double* y, const double* yp,
                  SUNMatrix A, const LinearAlgebra* la = nullptr);

// The Jacobian of IDACalcIC's Newton iteration for IDA_YA_YDP_INIT, which corrects the
// algebraic y_a and the differential y'_d with y_d held (IDA updates y'_d by -cj times the
// differential part of its Newton step): dF/dy in the algebraic columns and cj dF/dy' (from the
// system's derivative coefficients `coef`) in the differential ones (`id` = 1). The iteration
// matrix dF/dy + cj dF/dy' that IDA would use instead carries the spurious dF/dy_d, which
// dominates where the fluidity rows are stiff (|dF/d ln g| = mu ~ 1e10 from g = 1e-12) unless
// 1/cj is below t0/|dF/d ln g|: IDA's Newton then crawls or diverges.
int fill_ic_jacobian(const DaeSystem& sys, double t, double cj, const double* y, const double* yp, SUNMatrix A,
                     const LinearAlgebra* la, const double* id, const double* coef);

// The derivatives of the algebraic unknowns consistent with those of the differential ones at a
// consistent state (y, yp) (IDACalcIC's IDA_YA_YDP_INIT leaves them at their given value): the
// algebraic rows F_a(y) = 0 hold at all times, so dF_a/dy_a y'_a = -dF_a/dy_d y'_d, solved with
// the IC matrix of fill_ic_jacobian (block lower triangular: its algebraic rows are dF_a/dy_a in
// the algebraic columns and 0 in the differential ones) and la's solver. Overwrites the algebraic
// entries of yp; returns false (yp untouched) when the system or the solver fails.
bool consistent_algebraic_derivatives(const DaeSystem& sys, double t, double cj, const double* y, double* yp,
                                      const LinearAlgebra& la, const double* id, const double* coef, N_Vector tmpl);

// Throws SolverError if a SUNDIALS set-up call failed.
void check_flag(int flag, const char* call);

// Names of IDA and KINSOL return flags ("IDA_RES_FAIL"; "flag -13" style numbers are the
// caller's). Fills the gaps of SUNDIALS 6.4's own tables (KINGetReturnFlagName has no name for
// KIN_SYSFUNC_FAIL and says "NONE").
std::string ida_flag_name(int flag);
std::string kin_flag_name(int flag);

// What went wrong inside a C callback, kept for the driver (as Cantera's FuncEval keeps its
// messages): SUNDIALS sees only the fatal return -1 and reports a flag, and an exception may not
// cross its C frames, so the driver rethrows this, with the flag, once the SUNDIALS call returns.
struct CallbackError {
  bool set = false;
  const char* callback = "";      // "residual callback", "Jacobian callback", ...
  std::string type;               // of the exception ("" for a failure reported by note())
  std::string what;
  std::exception_ptr exception;   // kept so that an InputError is rethrown as InputError
  explicit operator bool() const { return set; }
  // Inside a catch block: records the exception being handled. Keeps the first failure only
  // (SUNDIALS stops at it; anything later follows from it). Never throws.
  void capture(const char* cb) noexcept;
  // A failure that is not an exception (e.g. a non-finite error weight). Never throws.
  void note(const char* cb, const std::string& message) noexcept;
  // "<callback> threw <type>: <what>".
  std::string describe() const;
  // Throws the recorded failure: SolverError("<context>: <describe()>", flag, t), or for an
  // InputError an InputError with its own message first (bad input keeps its exit code).
  [[noreturn]] void rethrow(const std::string& context, int flag, double t) const;
};

// Runs the body of a C callback: an exception is recorded in `err` and becomes the fatal -1.
template <class Body>
int guarded(CallbackError& err, const char* cb, Body&& body) noexcept {
  try {
    return body();
  } catch (...) {
    err.capture(cb);
    return -1;
  }
}

}  // namespace ngf::detail
