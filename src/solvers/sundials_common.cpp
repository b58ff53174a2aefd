// RAII wrappers of SUNDIALS objects and Jacobian sinks (see sundials_common.hpp).
#include "sundials_common.hpp"

#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <algorithm>

#include <cmath>
#include <stdexcept>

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

void check_flag(int flag, const char* call) {
  if (flag < 0) throw SolverError(std::string(call) + " failed", flag);
}

}  // namespace ngf::detail
