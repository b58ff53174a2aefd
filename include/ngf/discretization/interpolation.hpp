// Interpolation of cell-centred fields on structured grids: along one axis and bilinearly on a
// tensor grid, held or extrapolated linearly beyond the outermost centres; cubic on a tensor grid.
#pragma once
#include <vector>

namespace ngf {

// Linear interpolation of a cell-centred field at x; beyond the first and last centres the
// value is held, or extrapolated linearly when `extrapolate` is set.
double interpolate(const std::vector<double>& centres, const std::vector<double>& f, double x,
                   bool extrapolate = false);
// Bilinear interpolation of a cell field on a tensor grid (index i + nx j, xc and yc the centres)
// at (x, y); outside the centres the value is extrapolated linearly when `extrapolate`, else held.
// With one row of cells (yc of size 1) it is `interpolate` along x.
double bilinear(const std::vector<double>& xc, const std::vector<double>& yc, const std::vector<double>& f,
                double x, double y, bool extrapolate = false);

// Cubic interpolation on a tensor grid: the 4 x 4 centres about (x, y) (the stencil shifted inwards
// at the edges), Lagrange weights on the stretched centres. Its error is O(h^4) where f is smooth,
// so a probe's value converges as the field does, with no O(h^2) term that depends on where the
// probe falls between centres. Outside the centres, or on fewer than 4 centres in a direction, it
// is `bilinear` (held).
double bicubic(const std::vector<double>& xc, const std::vector<double>& yc, const std::vector<double>& f,
               double x, double y);

}  // namespace ngf
