// Conservative remap of cell averages between tensor grids (see include/ngf/discretization/remap.hpp).
#include "ngf/discretization/remap.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>

#include "ngf/errors.hpp"

namespace ngf {

namespace {

// The faces of a 1D grid's y axis: one cell of unit depth.
const std::vector<double> unit_depth{0.0, 1.0};

// Moments of [a, b] under the metric (r along an axisymmetric axis, else 1), written as products
// with b - a so that a thin cell far from r = 0 loses no digits to cancellation.
struct Moments {
  double m0, m1;  // int m dx, int m x dx
};
Moments moments(double a, double b, bool radial) {
  const double h = b - a;
  if (!radial) return {h, h * 0.5 * (a + b)};
  return {h * 0.5 * (a + b), h * (a * a + a * b + b * b) / 3.0};
}

void check_faces(const std::vector<double>& f, const char* which, const std::string& axis, bool radial) {
  if (f.size() < 2)
    throw InputError(fmt::format("cannot remap: the {} grid has {} faces along {} (at least 2 needed)", which,
                                 f.size(), axis));
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (!std::isfinite(f[k]))
      throw InputError(fmt::format("cannot remap: face {} of the {} grid along {} is not finite", k, which, axis));
    if (k > 0 && !(f[k] > f[k - 1]))
      throw InputError(fmt::format("cannot remap: the faces of the {} grid along {} do not increase strictly "
                                   "(face {} = {:.17g}, face {} = {:.17g})",
                                   which, axis, k - 1, f[k - 1], k, f[k]));
  }
  if (radial && f.front() < 0.0)
    throw InputError(fmt::format("cannot remap: the {} grid starts at {} = {:.10g} < 0 in the axisymmetric geometry",
                                 which, axis, f.front()));
}

// The two grids cover the same interval, to 1e-9 of its extent.
void check_extents(const std::vector<double>& s, const std::vector<double>& t, const std::string& axis) {
  const double tol = 1e-9 * std::max(s.back() - s.front(), t.back() - t.front());
  if (std::abs(s.front() - t.front()) > tol || std::abs(s.back() - t.back()) > tol)
    throw InputError(fmt::format("cannot remap: the source grid spans {} in [{:.10g}, {:.10g}] but the target grid "
                                 "[{:.10g}, {:.10g}]; the two must cover the same domain",
                                 axis, s.front(), s.back(), t.front(), t.back()));
}

}  // namespace

std::vector<double> cell_volumes(const CellFaces& grid, Geometry geometry) {
  const std::vector<double>& y = grid.one_dimensional() ? unit_depth : grid.y;
  const bool radial = geometry == Geometry::axisymmetric;
  const int nx = grid.nx(), ny = grid.ny();
  std::vector<double> v(static_cast<std::size_t>(nx) * ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      v[i + static_cast<std::size_t>(nx) * j] = moments(grid.x[i], grid.x[i + 1], radial).m0 * (y[j + 1] - y[j]);
  return v;
}

ConservativeRemap::ConservativeRemap(CellFaces from, CellFaces to, Geometry geometry, RemapEnds ends,
                                     std::pair<std::string, std::string> axis_names)
    : from_(std::move(from)), to_(std::move(to)), geometry_(geometry), ends_(ends) {
  const bool radial = geometry_ == Geometry::axisymmetric;
  if (from_.one_dimensional() != to_.one_dimensional())
    throw InputError(fmt::format("cannot remap: the source grid is {} and the target grid {}",
                                 from_.one_dimensional() ? "1D" : "2D", to_.one_dimensional() ? "1D" : "2D"));
  check_faces(from_.x, "source", axis_names.first, radial);
  check_faces(to_.x, "target", axis_names.first, radial);
  check_extents(from_.x, to_.x, axis_names.first);
  if (!from_.one_dimensional()) {
    check_faces(from_.y, "source", axis_names.second, false);
    check_faces(to_.y, "target", axis_names.second, false);
    check_extents(from_.y, to_.y, axis_names.second);
  }
  identity_ = from_.x == to_.x && from_.y == to_.y;

  // The overlaps along one axis, by a merge of the two sorted face lists. The target's end faces
  // are the source's (equal to the tolerance above), so the pieces partition every source cell.
  const auto build = [&](const std::vector<double>& s, std::vector<double> t, bool rad, const std::string& axis) {
    AxisMap m;
    const int ns = static_cast<int>(s.size()) - 1, nt = static_cast<int>(t.size()) - 1;
    t.front() = s.front();
    t.back() = s.back();
    m.centroid.resize(ns);
    m.to_lo.resize(ns);
    m.to_hi.resize(ns);
    for (int i = 0; i < ns; ++i) {
      const Moments c = moments(s[i], s[i + 1], rad);
      m.centroid[i] = c.m1 / c.m0;
      m.to_lo[i] = s[i] - m.centroid[i];
      m.to_hi[i] = s[i + 1] - m.centroid[i];
    }
    m.begin.reserve(nt + 1);
    m.volume.reserve(nt);
    int i = 0;
    for (int k = 0; k < nt; ++k) {
      m.begin.push_back(static_cast<int>(m.pieces.size()));
      const double a = t[k], b = t[k + 1];
      while (i < ns - 1 && s[i + 1] <= a) ++i;
      double vol = 0.0;
      for (int q = i; q < ns && s[q] < b; ++q) {
        const double lo = std::max(a, s[q]), hi = std::min(b, s[q + 1]);
        if (!(hi > lo)) continue;
        const Moments p = moments(lo, hi, rad);
        m.pieces.push_back({q, p.m0, p.m1 - m.centroid[q] * p.m0});
        vol += p.m0;
      }
      if (!(vol > 0.0))
        throw InputError(fmt::format("cannot remap: target cell {} along {} ([{:.10g}, {:.10g}]) has no overlap with "
                                     "the source grid [{:.10g}, {:.10g}]",
                                     k, axis, a, b, s.front(), s.back()));
      m.volume.push_back(vol);
    }
    m.begin.push_back(static_cast<int>(m.pieces.size()));
    return m;
  };
  mx_ = build(from_.x, to_.x, radial, axis_names.first);
  my_ = from_.one_dimensional() ? build(unit_depth, unit_depth, false, axis_names.second)
                                : build(from_.y, to_.y, false, axis_names.second);
}

// Central slopes over the centroid distances (one-sided in the outermost cells), scaled by one
// Barth-Jespersen factor per cell: the linear reconstruction is extreme at the cell's corners, so
// keeping the corners within the range of the cell and its 3 x 3 neighbourhood keeps every value
// of it there. A linear field passes unchanged in interior cells: each corner is a convex
// combination of the cell's, its two side neighbours' and its diagonal neighbour's centroids.
// With RemapEnds::linear the corners on the domain's boundary are left out of the test, so an
// outermost cell keeps its one-sided slope towards the boundary.
void ConservativeRemap::slopes(const std::vector<double>& u, std::vector<double>& sx, std::vector<double>& sy,
                               double& rlo, double& rhi) const {
  const int nx = from_.nx(), ny = from_.ny();
  const auto at = [&](int i, int j) { return u[i + static_cast<std::size_t>(nx) * j]; };
  const auto slope = [](const std::vector<double>& cen, int n, int i, auto&& val) {
    if (n == 1) return 0.0;
    const int lo = std::max(i - 1, 0), hi = std::min(i + 1, n - 1);
    return (val(hi) - val(lo)) / (cen[hi] - cen[lo]);
  };
  sx.assign(u.size(), 0.0);
  sy.assign(u.size(), 0.0);
  rlo = INFINITY;
  rhi = -INFINITY;
  const bool open_ends = ends_ == RemapEnds::linear;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const std::size_t c = i + static_cast<std::size_t>(nx) * j;
      const double gx = slope(mx_.centroid, nx, i, [&](int q) { return at(q, j); });
      const double gy = slope(my_.centroid, ny, j, [&](int q) { return at(i, q); });
      const double uc = u[c];
      double lo = uc, hi = uc;
      for (int q = std::max(j - 1, 0); q <= std::min(j + 1, ny - 1); ++q)
        for (int p = std::max(i - 1, 0); p <= std::min(i + 1, nx - 1); ++p) {
          lo = std::min(lo, at(p, q));
          hi = std::max(hi, at(p, q));
        }
      const bool outer[2][2] = {{open_ends && i == 0 && nx > 1, open_ends && i == nx - 1 && nx > 1},
                                {open_ends && j == 0 && ny > 1, open_ends && j == ny - 1 && ny > 1}};
      const double dxs[2] = {mx_.to_lo[i], mx_.to_hi[i]}, dys[2] = {my_.to_lo[j], my_.to_hi[j]};
      double phi = 1.0;
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
          if (outer[0][a] || outer[1][b]) continue;
          const double d = gx * dxs[a] + gy * dys[b];
          if (uc + d > hi) phi = std::min(phi, (hi - uc) / d);
          else if (uc + d < lo) phi = std::min(phi, (lo - uc) / d);
        }
      sx[c] = phi * gx;
      sy[c] = phi * gy;
      for (double dx : dxs)
        for (double dy : dys) {
          rlo = std::min(rlo, uc + sx[c] * dx + sy[c] * dy);
          rhi = std::max(rhi, uc + sx[c] * dx + sy[c] * dy);
        }
    }
}

std::vector<double> ConservativeRemap::apply(const std::vector<double>& u) const {
  if (u.size() != static_cast<std::size_t>(from_.cells()))
    throw InputError(fmt::format("cannot remap: {} values given for a source grid of {} cells", u.size(),
                                 from_.cells()));
  for (std::size_t c = 0; c < u.size(); ++c)
    if (!std::isfinite(u[c])) throw InputError(fmt::format("cannot remap: the value of source cell {} is not finite", c));
  if (identity_) return u;

  std::vector<double> sx, sy;
  double lo = 0.0, hi = 0.0;
  slopes(u, sx, sy, lo, hi);
  if (ends_ == RemapEnds::bounded) {  // the reconstruction's range is this one but for round-off
    const auto [umin, umax] = std::minmax_element(u.begin(), u.end());
    lo = *umin;
    hi = *umax;
  }
  const int nxs = from_.nx(), nxt = to_.nx(), nyt = to_.ny();
  std::vector<double> out(static_cast<std::size_t>(nxt) * nyt);
  // Per target cell: the exact integral of the reconstruction over each rectangle of overlap,
  // u m0x m0y + sx m1x m0y + sy m0x m1y, summed and divided by the cell's volume.
  for (int l = 0; l < nyt; ++l)
    for (int k = 0; k < nxt; ++k) {
      double acc = 0.0;
      for (int b = my_.begin[l]; b < my_.begin[l + 1]; ++b) {
        const Piece& py = my_.pieces[b];
        const std::size_t row = static_cast<std::size_t>(nxs) * py.src;
        for (int a = mx_.begin[k]; a < mx_.begin[k + 1]; ++a) {
          const Piece& px = mx_.pieces[a];
          const std::size_t c = row + px.src;
          acc += (u[c] * px.m0 + sx[c] * px.m1) * py.m0 + sy[c] * px.m0 * py.m1;
        }
      }
      out[k + static_cast<std::size_t>(nxt) * l] =
          std::clamp(acc / (mx_.volume[k] * my_.volume[l]), lo, hi);
    }
  return out;
}

std::vector<double> remap(const std::vector<double>& values, const CellFaces& from, const CellFaces& to,
                          Geometry geometry, RemapEnds ends) {
  return ConservativeRemap(from, to, geometry, ends).apply(values);
}

}  // namespace ngf
