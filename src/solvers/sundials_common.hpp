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

// Throws SolverError if a SUNDIALS set-up call failed.
void check_flag(int flag, const char* call);

}  // namespace ngf::detail
