// RAII ownership of SUNDIALS objects and the matrix sinks that receive Jacobian entries.
// Internal to solvers/: SUNDIALS types never appear in public headers. Version differences of
// the SUNDIALS API are kept in this file and its .cpp.
#pragma once
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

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

// Throws SolverError if a SUNDIALS set-up call failed.
void check_flag(int flag, const char* call);

}  // namespace ngf::detail
