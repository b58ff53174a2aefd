// RAII wrappers of SUNDIALS objects and Jacobian sinks (see sundials_common.hpp).
#include "sundials_common.hpp"

#include <ida/ida.h>
#include <kinsol/kinsol.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <typeinfo>
#if __has_include(<cxxabi.h>)
#include <cxxabi.h>
#endif

#include "ngf/errors.hpp"

namespace ngf::detail {

Context::Context() {
  if (SUNContext_Create(nullptr, &ctx) != 0) throw SolverError("SUNContext_Create failed");
}
Context::~Context() { SUNContext_Free(&ctx); }

Vector::Vector(long n, SUNContext ctx) {
  v = N_VNew_Serial(n, ctx);
  if (!v) throw SolverError("N_VNew_Serial failed (out of memory?)");
}
Vector::~Vector() { N_VDestroy(v); }

LinearAlgebra::LinearAlgebra(const DaeSystem& sys, N_Vector tmpl, SUNContext ctx) {
  const int ml = sys.lower_bandwidth(), mu = sys.upper_bandwidth();
  if (ml < 0 || mu < 0) {
    banded = false;
    sys.sparsity(row_ptr, cols);
    const long n = sys.size();
    if (static_cast<long>(row_ptr.size()) != n + 1) throw SolverError("sparse system without a sparsity pattern");
    A = SUNSparseMatrix(n, n, static_cast<long>(cols.size()), CSR_MAT, ctx);
    if (!A) throw SolverError("SUNSparseMatrix failed (out of memory?)");
    LS = SUNLinSol_KLU(tmpl, A, ctx);
    if (!LS) {
      SUNMatDestroy(A);
      A = nullptr;
      throw SolverError("SUNLinSol_KLU failed");
    }
    // AMD ordering: 2-3 times faster than the default COLAMD on the coupled (w, g) Jacobian.
    if (SUNLinSol_KLUSetOrdering(LS, 0) != 0) throw SolverError("SUNLinSol_KLUSetOrdering failed");
    return;
  }
  banded = true;
  A = SUNBandMatrix(sys.size(), mu, ml, ctx);
  if (!A) throw SolverError("SUNBandMatrix failed");
  LS = SUNLinSol_Band(tmpl, A, ctx);
  if (!LS) {
    SUNMatDestroy(A);
    A = nullptr;
    throw SolverError("SUNLinSol_Band failed");
  }
}

LinearAlgebra::~LinearAlgebra() {
  if (LS) SUNLinSolFree(LS);
  if (A) SUNMatDestroy(A);
}

namespace {
class BandSink final : public JacobianSink {
 public:
  explicit BandSink(SUNMatrix A) : A_(A), mu_(SM_UBAND_B(A)), ml_(SM_LBAND_B(A)) {}
  void add(long row, long col, double value) override {
    if (col - row > mu_ || row - col > ml_) throw std::logic_error("Jacobian entry outside the band");
    SM_ELEMENT_B(A_, row, col) += value;
  }

 private:
  SUNMatrix A_;
  long mu_, ml_;
};
}  // namespace

namespace {
// Adds into a CSR matrix of fixed pattern (binary search within the row).
class CsrSink final : public JacobianSink {
 public:
  CsrSink(SUNMatrix A) : ptr_(SM_INDEXPTRS_S(A)), idx_(SM_INDEXVALS_S(A)), data_(SM_DATA_S(A)) {}
  void add(long row, long col, double value) override {
    const sunindextype* b = idx_ + ptr_[row];
    const sunindextype* e = idx_ + ptr_[row + 1];
    const sunindextype* p = std::lower_bound(b, e, static_cast<sunindextype>(col));
    if (p == e || *p != col) throw std::logic_error("Jacobian entry outside the sparsity pattern");
    data_[p - idx_] += value;
  }

 private:
  const sunindextype* ptr_;
  const sunindextype* idx_;
  double* data_;
};
}  // namespace

namespace {
// Zeroes A (restoring the fixed pattern of a sparse matrix) and lets `fill` add the entries.
template <class Fill>
int fill_matrix(const DaeSystem& sys, SUNMatrix A, const LinearAlgebra* la, Fill&& fill) {
  if (SUNMatGetID(A) == SUNMATRIX_BAND) {
    SUNMatZero(A);
    BandSink sink(A);
    return fill(sink);
  }
  // SUNDIALS zeroes the whole sparse matrix, index arrays included, before calling us: restore
  // the fixed pattern every time (explicit zeros kept, so the symbolic factorisation stays valid).
  std::vector<long> row_ptr_local, cols_local;
  const std::vector<long>* rp = la ? &la->row_ptr : &row_ptr_local;
  const std::vector<long>* cl = la ? &la->cols : &cols_local;
  if (!la) sys.sparsity(row_ptr_local, cols_local);
  sunindextype* ptr = SM_INDEXPTRS_S(A);
  sunindextype* idx = SM_INDEXVALS_S(A);
  std::copy(rp->begin(), rp->end(), ptr);
  std::copy(cl->begin(), cl->end(), idx);
  std::fill(SM_DATA_S(A), SM_DATA_S(A) + cl->size(), 0.0);
  CsrSink sink(A);
  return fill(sink);
}

// Forwards the entries of the columns that `drop` marks 0 and drops the others.
class ColumnMaskSink final : public JacobianSink {
 public:
  ColumnMaskSink(JacobianSink& inner, const double* drop) : inner_(inner), drop_(drop) {}
  void add(long row, long col, double value) override {
    if (drop_[col] == 0.0) inner_.add(row, col, value);
  }

 private:
  JacobianSink& inner_;
  const double* drop_;
};
}  // namespace

int fill_jacobian(const DaeSystem& sys, double t, double cj, const double* y, const double* yp,
                  SUNMatrix A, const LinearAlgebra* la) {
  return fill_matrix(sys, A, la, [&](JacobianSink& sink) { return sys.jacobian(t, cj, y, yp, sink); });
}

int fill_ic_jacobian(const DaeSystem& sys, double t, double cj, const double* y, const double* yp, SUNMatrix A,
                     const LinearAlgebra* la, const double* id, const double* coef) {
  return fill_matrix(sys, A, la, [&](JacobianSink& sink) {
    ColumnMaskSink algebraic(sink, id);
    const int flag = sys.jacobian(t, 0.0, y, yp, algebraic);  // dF/dy, algebraic columns only
    if (flag != 0) return flag;
    for (long k = 0; k < sys.size(); ++k)
      if (id[k] != 0.0) sink.add(k, k, cj * coef[k]);  // cj dF/dy' in the differential ones
    return 0;
  });
}

namespace {
// Accumulates out_r -= J_rc v_c over the algebraic rows and differential columns (a Jacobian-vector
// product without a matrix).
class AlgebraicRhsSink final : public JacobianSink {
 public:
  AlgebraicRhsSink(const double* id, const double* v, double* out) : id_(id), v_(v), out_(out) {}
  void add(long row, long col, double value) override {
    if (id_[row] == 0.0 && id_[col] != 0.0) out_[row] -= value * v_[col];
  }

 private:
  const double *id_, *v_;
  double* out_;
};
}  // namespace

bool consistent_algebraic_derivatives(const DaeSystem& sys, double t, double cj, const double* y, double* yp,
                                      const LinearAlgebra& la, const double* id, const double* coef, N_Vector tmpl) {
  const long n = sys.size();
  N_Vector b = N_VClone(tmpl), x = N_VClone(tmpl);
  if (!b || !x) {
    if (b) N_VDestroy(b);
    if (x) N_VDestroy(x);
    return false;
  }
  double* bb = N_VGetArrayPointer(b);
  std::fill(bb, bb + n, 0.0);
  AlgebraicRhsSink rhs(id, yp, bb);
  bool ok = sys.jacobian(t, 0.0, y, yp, rhs) == 0 &&
            fill_ic_jacobian(sys, t, cj, y, yp, la.A, &la, id, coef) == 0 && SUNLinSolSetup(la.LS, la.A) == 0 &&
            SUNLinSolSolve(la.LS, la.A, x, b, 0.0) == 0;
  const double* xx = N_VGetArrayPointer(x);
  for (long k = 0; ok && k < n; ++k) ok = std::isfinite(xx[k]);
  if (ok)
    for (long k = 0; k < n; ++k)
      if (id[k] == 0.0) yp[k] = xx[k];
  N_VDestroy(b);
  N_VDestroy(x);
  return ok;
}

void check_flag(int flag, const char* call) {
  if (flag < 0) throw SolverError(std::string(call) + " failed", flag);
}

namespace {
// Copies and frees the name SUNDIALS allocated; "NONE" (its answer for a flag it has no name
// for) becomes "".
std::string take_name(char* name) {
  if (!name) return "";
  std::string s(name);
  std::free(name);
  return s == "NONE" ? "" : s;
}
}  // namespace

std::string ida_flag_name(int flag) {
  std::string s = take_name(IDAGetReturnFlagName(flag));
  if (!s.empty()) return s;
  switch (flag) {
    case IDA_NLS_INIT_FAIL: return "IDA_NLS_INIT_FAIL";
    case IDA_BAD_K: return "IDA_BAD_K";
    case IDA_BAD_DKY: return "IDA_BAD_DKY";
    case IDA_VECTOROP_ERR: return "IDA_VECTOROP_ERR";
    case IDA_CONTEXT_ERR: return "IDA_CONTEXT_ERR";
    default: return "unknown IDA flag";
  }
}

std::string kin_flag_name(int flag) {
  std::string s = take_name(KINGetReturnFlagName(flag));
  if (!s.empty()) return s;
  switch (flag) {
    case KIN_SYSFUNC_FAIL: return "KIN_SYSFUNC_FAIL";
    case KIN_FIRST_SYSFUNC_ERR: return "KIN_FIRST_SYSFUNC_ERR";
    case KIN_REPTD_SYSFUNC_ERR: return "KIN_REPTD_SYSFUNC_ERR";
    case KIN_VECTOROP_ERR: return "KIN_VECTOROP_ERR";
    case KIN_CONTEXT_ERR: return "KIN_CONTEXT_ERR";
    default: return "unknown KINSOL flag";
  }
}

namespace {
// "std::runtime_error" rather than the mangled "St13runtime_error".
std::string type_name(const std::type_info& t) {
#if __has_include(<cxxabi.h>)
  int status = 0;
  char* d = abi::__cxa_demangle(t.name(), nullptr, nullptr, &status);
  if (status == 0 && d) {
    std::string s(d);
    std::free(d);
    return s;
  }
  std::free(d);
#endif
  return t.name();
}
}  // namespace

void CallbackError::capture(const char* cb) noexcept {
  if (set) return;
  set = true;
  callback = cb;
  try {
    exception = std::current_exception();
    try {
      std::rethrow_exception(exception);
    } catch (const std::exception& e) {
      type = type_name(typeid(e));
      what = e.what();
    } catch (...) {
      type = "an exception not derived from std::exception";
    }
  } catch (...) {
    // Out of memory while copying the message: the flag and the callback name remain.
  }
}

void CallbackError::note(const char* cb, const std::string& message) noexcept {
  if (set) return;
  set = true;
  callback = cb;
  try {
    what = message;
  } catch (...) {
  }
}

std::string CallbackError::describe() const {
  if (type.empty()) return fmt::format("{} failed: {}", callback, what);
  if (what.empty()) return fmt::format("{} threw {}", callback, type);
  return fmt::format("{} threw {}: {}", callback, type, what);
}

void CallbackError::rethrow(const std::string& context, int flag, double t) const {
  // Bad input found while evaluating keeps its type, hence its exit code, and its message first
  // (it names the key and the fix).
  if (exception) {
    try {
      std::rethrow_exception(exception);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{} (thrown by the {}; {})", e.what(), callback, context));
    } catch (...) {
    }
  }
  throw SolverError(fmt::format("{}: {}", context, describe()), flag, t,
                    "the failure is the model's, not the solver's: see the message; report the case if it "
                    "does not point at an input");
}

}  // namespace ngf::detail
