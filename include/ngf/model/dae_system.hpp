// The interface through which the solvers see a problem: one residual F(t, y, y') and its
// analytic Jacobian dF/dy + cj dF/dy', shared by IDA (transient) and KINSOL (steady, y' = 0).
#pragma once
#include <cstddef>
#include <vector>

namespace ngf {

// Receives Jacobian entries; entries at the same position add up.
class JacobianSink {
 public:
  virtual ~JacobianSink() = default;
  virtual void add(long row, long col, double value) = 0;
};

class DaeSystem {
 public:
  virtual ~DaeSystem() = default;
  virtual long size() const = 0;
  // Band widths of the Jacobian; -1 if the system is not banded (a sparse solver is used then).
  virtual int lower_bandwidth() const = 0;
  virtual int upper_bandwidth() const = 0;
  // Residual. Returns 0 on success, > 0 for a recoverable failure (e.g. a non-finite value
  // after an over-long step: the solver retries with a smaller step), < 0 for a fatal one.
  virtual int residual(double t, const double* y, const double* yp, double* F) const = 0;
  virtual int jacobian(double t, double cj, const double* y, const double* yp,
                       JacobianSink& J) const = 0;
  // Sparsity of the Jacobian for a non-banded system, as compressed rows (row_ptr of size n + 1,
  // sorted column indices per row). Every entry the Jacobian adds must lie in the pattern.
  virtual void sparsity(std::vector<long>& row_ptr, std::vector<long>& cols) const {
    row_ptr.clear();
    cols.clear();
  }
  // 1 for differential unknowns, 0 for algebraic ones.
  virtual void differential_ids(double* id) const = 0;
  // dF_k/dy'_k of every row (0 where a row does not depend on y'; a steady-only form reports
  // its pseudo-time term). The residual must depend on y' only through these diagonal, constant
  // coefficients: the Jacobian of IDACalcIC's Newton iteration is built from them.
  virtual void derivative_coefficients(double* c) const = 0;
  // Typical magnitudes of the unknowns and of the residual entries (for tolerances and scaling).
  virtual void unknown_scales(double* s) const = 0;
  virtual void residual_scales(double* s) const = 0;
  // False when the system has no time derivative at all (a steady-only form).
  virtual bool is_transient() const = 0;
};

}  // namespace ngf
