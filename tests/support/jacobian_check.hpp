// Test support: the analytic Jacobian of a DaeSystem against central finite differences of its
// residual, with the structure checks of its band or sparsity pattern.
#pragma once
#include <vector>

#include "ngf/model/dae_system.hpp"

namespace ngf::test {

// Max relative error of the analytic Jacobian dF/dy + cj dF/dy' against central differences at
// y (y' random), with a round-off allowance; every entry is checked (gtest EXPECTs), and so is
// the structure: for a banded system no analytic entry and no non-zero difference lies outside
// the band; for a sparse one the pattern is well formed (sorted, unique, diagonal present,
// structurally symmetric) and holds every position the Jacobian adds and every non-zero
// difference.
double jacobian_error(const DaeSystem& m, std::vector<double> y, double cj);

}  // namespace ngf::test
