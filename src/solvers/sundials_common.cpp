// RAII wrappers of SUNDIALS objects and Jacobian sinks (see sundials_common.hpp).
#include "sundials_common.hpp"

#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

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
  if (ml < 0 || mu < 0) throw SolverError("sparse (non-banded) systems are not supported yet");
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

int fill_jacobian(const DaeSystem& sys, double t, double cj, const double* y, const double* yp,
                  SUNMatrix A) {
  SUNMatZero(A);
  BandSink sink(A);
  return sys.jacobian(t, cj, y, yp, sink);
}

void check_flag(int flag, const char* call) {
  if (flag < 0) throw SolverError(std::string(call) + " failed", flag);
}

}  // namespace ngf::detail
