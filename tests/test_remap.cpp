// Unit tests of the conservative remap between tensor grids: totals kept to round-off, no new
// extrema, the same grid in and out bitwise, linear fields exact away from the outermost source
// cells, second order for smooth fields, and mismatched or invalid grids refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "ngf/discretization/remap.hpp"
#include "ngf/errors.hpp"

using namespace ngf;

namespace {

using Field2 = std::function<double(double, double)>;

// n cells on [lo, hi] from the smooth map x(s) = s + a sin(2 pi s) / (2 pi) (|a| < 1: sizes vary
// by the factor (1 + a) / (1 - a), smoothly, so a family n, 2n, ... refines one map).
std::vector<double> smooth_faces(double lo, double hi, int n, double a) {
  std::vector<double> f(n + 1);
  for (int k = 0; k <= n; ++k) {
    const double s = double(k) / n;
    f[k] = lo + (hi - lo) * (s + a * std::sin(2.0 * M_PI * s) / (2.0 * M_PI));
  }
  f.front() = lo;
  f.back() = hi;
  return f;
}

// n cells on [lo, hi] of random sizes (ratios up to 4 between neighbours): no smooth map at all.
std::vector<double> random_faces(double lo, double hi, int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> width(0.5, 2.0);
  std::vector<double> f(n + 1, 0.0);
  for (int k = 1; k <= n; ++k) f[k] = f[k - 1] + width(gen);
  for (double& x : f) x = lo + (hi - lo) * x / f.back();
  f.front() = lo;
  f.back() = hi;
  return f;
}

// The exact volume-weighted cell averages of f (5-point Gauss-Legendre per direction and cell:
// exact for the linear fields, error ~h^10 for the smooth ones).
std::vector<double> averages(const CellFaces& g, Geometry geo, const Field2& f) {
  static const double xg[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
  static const double wg[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                               0.2369268850561891};
  const std::vector<double> y = g.one_dimensional() ? std::vector<double>{0.0, 1.0} : g.y;
  std::vector<double> out(g.cells());
  for (int j = 0; j < g.ny(); ++j)
    for (int i = 0; i < g.nx(); ++i) {
      double num = 0.0, den = 0.0;
      for (int a = 0; a < 5; ++a)
        for (int b = 0; b < 5; ++b) {
          const double x = 0.5 * (g.x[i] + g.x[i + 1]) + 0.5 * (g.x[i + 1] - g.x[i]) * xg[a];
          const double yy = 0.5 * (y[j] + y[j + 1]) + 0.5 * (y[j + 1] - y[j]) * xg[b];
          const double w = wg[a] * wg[b] * (geo == Geometry::axisymmetric ? x : 1.0);
          num += w * f(x, yy);
          den += w;
        }
      out[i + g.nx() * j] = num / den;
    }
  return out;
}

double total(const std::vector<double>& u, const CellFaces& g, Geometry geo) {
  const std::vector<double> v = cell_volumes(g, geo);
  double s = 0.0;
  for (std::size_t c = 0; c < u.size(); ++c) s += u[c] * v[c];
  return s;
}

double total_abs(const std::vector<double>& u, const CellFaces& g, Geometry geo) {
  const std::vector<double> v = cell_volumes(g, geo);
  double s = 0.0;
  for (std::size_t c = 0; c < u.size(); ++c) s += std::abs(u[c]) * v[c];
  return s;
}

// Volume-weighted L1 norm of a - b, over the total volume.
double l1_error(const std::vector<double>& a, const std::vector<double>& b, const CellFaces& g, Geometry geo) {
  const std::vector<double> v = cell_volumes(g, geo);
  double e = 0.0, vol = 0.0;
  for (std::size_t c = 0; c < a.size(); ++c) {
    e += std::abs(a[c] - b[c]) * v[c];
    vol += v[c];
  }
  return e / vol;
}

std::vector<double> random_values(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(-1.0, 3.0);
  std::vector<double> u(n);
  for (double& x : u) x = d(gen);
  return u;
}

// The test domains: an annulus-like radial span, one from the axis (r = 0), and a 2D cell.
struct Domain {
  double x0, x1, y0, y1;
};
constexpr Domain annulus{0.005, 0.07, 0.0, 0.03};
constexpr Domain from_axis{0.0, 0.1, -0.02, 0.05};

CellFaces grid(const Domain& d, bool two_d, int nx, int ny, unsigned seed) {
  CellFaces g{random_faces(d.x0, d.x1, nx, seed), {}};
  if (two_d) g.y = random_faces(d.y0, d.y1, ny, seed + 101);
  return g;
}

const char* name(Geometry g) { return g == Geometry::axisymmetric ? "axisymmetric" : "planar"; }

// The source cells a target cell overlaps, with their neighbours: the range its value must lie in.
std::pair<double, double> local_range(const CellFaces& s, const CellFaces& t, const std::vector<double>& u, int k,
                                      int l) {
  const auto span = [](const std::vector<double>& f, double a, double b) {
    const int n = static_cast<int>(f.size()) - 1;
    int lo = 0, hi = n - 1;
    while (lo + 1 < n && f[lo + 1] <= a) ++lo;
    while (hi > 0 && f[hi] >= b) --hi;
    return std::pair<int, int>{std::max(lo - 1, 0), std::min(hi + 1, n - 1)};
  };
  const auto [i0, i1] = span(s.x, t.x[k], t.x[k + 1]);
  const auto [j0, j1] = s.one_dimensional() ? std::pair<int, int>{0, 0} : span(s.y, t.y[l], t.y[l + 1]);
  double lo = INFINITY, hi = -INFINITY;
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      lo = std::min(lo, u[i + s.nx() * j]);
      hi = std::max(hi, u[i + s.nx() * j]);
    }
  return {lo, hi};
}

}  // namespace

// Sum of average x volume kept to round-off: planar and axisymmetric, 1D and 2D, coarse to fine,
// fine to coarse, non-nested random grids, for a rough field (the limiter acting everywhere) and
// a smooth one.
TEST(Remap, ConservesTheTotalToRoundOff) {
  const Field2 smooth = [](double x, double y) { return std::exp(20.0 * x) * std::cos(30.0 * y) + 2.0; };
  for (Geometry geo : {Geometry::planar, Geometry::axisymmetric})
    for (bool two_d : {false, true})
      for (const Domain& d : {annulus, from_axis})
        for (auto [ns, nt] : {std::pair{23, 61}, std::pair{61, 23}, std::pair{40, 41}}) {
          const CellFaces s = grid(d, two_d, ns, ns / 2 + 3, 7 + ns), t = grid(d, two_d, nt, nt / 2 + 1, 11 + nt);
          for (const auto& u : {random_values(s.cells(), 3), averages(s, geo, smooth)})
            for (RemapEnds ends : {RemapEnds::bounded, RemapEnds::linear}) {
              const std::vector<double> out = remap(u, s, t, geo, ends);
              ASSERT_EQ(out.size(), static_cast<std::size_t>(t.cells()));
              EXPECT_NEAR(total(out, t, geo), total(u, s, geo), 1e-14 * total_abs(u, s, geo))
                  << name(geo) << (two_d ? " 2D " : " 1D ") << ns << " -> " << nt;
            }
        }
}

// The same faces in: the same values out, bitwise. Faces equal but for one ulp (the general path)
// give them to round-off.
TEST(Remap, SameGridGivesTheSameValues) {
  for (Geometry geo : {Geometry::planar, Geometry::axisymmetric})
    for (bool two_d : {false, true}) {
      const CellFaces s = grid(annulus, two_d, 37, 19, 5);
      const std::vector<double> u = random_values(s.cells(), 9);
      EXPECT_EQ(remap(u, s, s, geo), u) << name(geo);
      CellFaces t = s;
      for (std::size_t k = 1; k + 1 < t.x.size(); ++k) t.x[k] = std::nextafter(t.x[k], INFINITY);
      const std::vector<double> out = remap(u, s, t, geo);
      for (std::size_t c = 0; c < u.size(); ++c) EXPECT_NEAR(out[c], u[c], 1e-12) << name(geo) << " cell " << c;
    }
}

// A constant stays that constant, bitwise (round-off excursions are clipped to the source range).
TEST(Remap, ConstantStaysConstant) {
  for (Geometry geo : {Geometry::planar, Geometry::axisymmetric}) {
    const CellFaces s = grid(from_axis, true, 30, 17, 1), t = grid(from_axis, true, 47, 9, 2);
    const std::vector<double> out = remap(std::vector<double>(s.cells(), -3.7), s, t, geo);
    for (double v : out) EXPECT_EQ(v, -3.7);
  }
}

// A linear field a + b x + c y is exact in every target cell that overlaps only interior source
// cells, on random non-uniform grids (the central slope over centroid distances is exact there and
// the limiter leaves it alone). In the outermost source cells the average of a monotone field is
// an extremum of its neighbourhood, so the limiter flattens it: a target cell inside the first
// source cell gets that cell's average, and the remap is first order there.
TEST(Remap, LinearFieldsAreExactAwayFromTheOutermostSourceCells) {
  const Field2 lin = [](double x, double y) { return 1.5 - 40.0 * x + 25.0 * y; };
  for (Geometry geo : {Geometry::planar, Geometry::axisymmetric})
    for (bool two_d : {false, true})
      for (auto [ns, nt] : {std::pair{20, 57}, std::pair{57, 20}}) {
        const CellFaces s = grid(from_axis, two_d, ns, ns / 2, 21), t = grid(from_axis, two_d, nt, nt / 2, 22);
        const std::vector<double> out = remap(averages(s, geo, lin), s, t, geo), exact = averages(t, geo, lin);
        int checked = 0;
        for (int l = 0; l < t.ny(); ++l)
          for (int k = 0; k < t.nx(); ++k) {
            const bool inner_x = t.x[k] >= s.x[1] && t.x[k + 1] <= s.x[s.nx() - 1];
            const bool inner_y = !two_d || (t.y[l] >= s.y[1] && t.y[l + 1] <= s.y[s.ny() - 1]);
            if (!inner_x || !inner_y) continue;
            EXPECT_NEAR(out[k + t.nx() * l], exact[k + t.nx() * l], 1e-13)
                << name(geo) << (two_d ? " 2D " : " 1D ") << ns << " -> " << nt << " cell " << k << ", " << l;
            ++checked;
          }
        EXPECT_GT(checked, t.cells() / 3);
      }
  // 1D, coarse to fine: the target cells inside source cell 0 get its average
  const CellFaces s{smooth_faces(0.0, 1.0, 10, 0.0), {}}, t{smooth_faces(0.0, 1.0, 40, 0.0), {}};
  const std::vector<double> u = averages(s, Geometry::planar, lin), out = remap(u, s, t, Geometry::planar);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(out[k], u[0], 1e-14);
}

// RemapEnds::linear: a linear field is exact in every target cell, the outermost ones included
// (the first target cell of the case above now exceeds the source's range, as the field does).
TEST(Remap, LinearEndsMakeLinearFieldsExactEverywhere) {
  const Field2 lin = [](double x, double y) { return 1.5 - 40.0 * x + 25.0 * y; };
  for (Geometry geo : {Geometry::planar, Geometry::axisymmetric})
    for (bool two_d : {false, true})
      for (auto [ns, nt] : {std::pair{20, 57}, std::pair{57, 20}}) {
        const CellFaces s = grid(from_axis, two_d, ns, ns / 2, 21), t = grid(from_axis, two_d, nt, nt / 2, 22);
        const std::vector<double> out = remap(averages(s, geo, lin), s, t, geo, RemapEnds::linear);
        const std::vector<double> exact = averages(t, geo, lin);
        for (std::size_t c = 0; c < out.size(); ++c)
          EXPECT_NEAR(out[c], exact[c], 1e-13) << name(geo) << (two_d ? " 2D " : " 1D ") << ns << " -> " << nt
                                               << " cell " << c;
      }
  const CellFaces s{smooth_faces(0.0, 1.0, 10, 0.0), {}}, t{smooth_faces(0.0, 1.0, 40, 0.0), {}};
  const std::vector<double> u = averages(s, Geometry::planar, lin);
  EXPECT_GT(remap(u, s, t, Geometry::planar, RemapEnds::linear)[0], *std::max_element(u.begin(), u.end()));
}

// No new extrema: every target value lies in the range of the source cells it overlaps and their
// neighbours (the 3 x 3 block in 2D), so within the source's [min, max]; also for a step.
TEST(Remap, BoundsAreKept) {
  for (Geometry geo : {Geometry::planar, Geometry::axisymmetric})
    for (bool two_d : {false, true})
      for (auto [ns, nt] : {std::pair{25, 70}, std::pair{70, 25}, std::pair{33, 34}}) {
        const CellFaces s = grid(from_axis, two_d, ns, ns / 2, 31 + ns), t = grid(from_axis, two_d, nt, nt / 3, 32);
        const Field2 step = [](double x, double y) { return (x > 0.043 && y < 0.011) ? 1.0 : 0.0; };
        for (const auto& u : {random_values(s.cells(), 4), averages(s, geo, step)}) {
          const std::vector<double> out = remap(u, s, t, geo);
          const auto [umin, umax] = std::minmax_element(u.begin(), u.end());
          for (int l = 0; l < t.ny(); ++l)
            for (int k = 0; k < t.nx(); ++k) {
              const double v = out[k + t.nx() * l];
              EXPECT_GE(v, *umin);
              EXPECT_LE(v, *umax);
              const auto [lo, hi] = local_range(s, t, u, k, l);
              EXPECT_GE(v, lo - 1e-14) << name(geo) << " cell " << k << ", " << l;
              EXPECT_LE(v, hi + 1e-14) << name(geo) << " cell " << k << ", " << l;
            }
          // RemapEnds::linear: the same, but for the target cells that overlap an outermost source cell
          const std::vector<double> open = remap(u, s, t, geo, RemapEnds::linear);
          for (int l = 0; l < t.ny(); ++l)
            for (int k = 0; k < t.nx(); ++k) {
              const bool inner_x = t.x[k] >= s.x[1] && t.x[k + 1] <= s.x[s.nx() - 1];
              const bool inner_y = !two_d || (t.y[l] >= s.y[1] && t.y[l + 1] <= s.y[s.ny() - 1]);
              if (!inner_x || !inner_y) continue;
              const auto [lo, hi] = local_range(s, t, u, k, l);
              EXPECT_GE(open[k + t.nx() * l], lo - 1e-14) << name(geo) << " linear ends, cell " << k << ", " << l;
              EXPECT_LE(open[k + t.nx() * l], hi + 1e-14) << name(geo) << " linear ends, cell " << k << ", " << l;
            }
        }
      }
}

// Second order for a smooth field with interior extrema (where the limiter acts): the L1 error
// against the exact target averages on a family of smoothly stretched, non-nested grids (source n,
// target 5n/3 cells of another map) falls with observed order > 1.8 between the finest pairs;
// with RemapEnds::linear so does the max error (bounded ends: O(h) in the outermost cells).
TEST(Remap, SecondOrderForSmoothFields) {
  const Field2 f = [](double x, double y) {
    return std::sin(60.0 * x + 0.4) * std::cos(40.0 * y - 0.3) + 30.0 * x + std::exp(10.0 * y);
  };
  for (Geometry geo : {Geometry::planar, Geometry::axisymmetric})
    for (bool two_d : {false, true})
      for (RemapEnds ends : {RemapEnds::bounded, RemapEnds::linear}) {
        std::vector<double> l1, linf;
        const std::vector<int> ns = two_d ? std::vector<int>{12, 24, 48, 96} : std::vector<int>{24, 48, 96, 192, 384};
        for (int n : ns) {
          const int m = 5 * n / 3;
          CellFaces s{smooth_faces(from_axis.x0, from_axis.x1, n, 0.4), {}};
          CellFaces t{smooth_faces(from_axis.x0, from_axis.x1, m, -0.3), {}};
          if (two_d) {
            s.y = smooth_faces(from_axis.y0, from_axis.y1, n, -0.5);
            t.y = smooth_faces(from_axis.y0, from_axis.y1, m, 0.2);
          }
          const std::vector<double> out = remap(averages(s, geo, f), s, t, geo, ends), exact = averages(t, geo, f);
          l1.push_back(l1_error(out, exact, t, geo));
          double e = 0.0;
          for (std::size_t c = 0; c < out.size(); ++c) e = std::max(e, std::abs(out[c] - exact[c]));
          linf.push_back(e);
        }
        const auto orders = [](const std::vector<double>& err) {
          std::vector<double> p;
          for (std::size_t k = 1; k < err.size(); ++k) p.push_back(std::log2(err[k - 1] / err[k]));
          return p;
        };
        const auto text = [](const std::vector<double>& p) {
          std::string t;
          for (double x : p) t += " " + std::to_string(x).substr(0, 4);
          return t;
        };
        const std::vector<double> p1 = orders(l1), pinf = orders(linf);
        const std::string what = std::string(name(geo)) + (two_d ? " 2D" : " 1D") +
                                 (ends == RemapEnds::linear ? ", linear ends" : ", bounded ends");
        std::cout << "[ remap ] " << what << ": L1 error " << l1.front() << " .. " << l1.back() << ", orders"
                  << text(p1) << "; max error " << linf.front() << " .. " << linf.back() << ", orders" << text(pinf)
                  << "\n";
        EXPECT_GT(p1[p1.size() - 1], 1.8) << what;
        EXPECT_GT(p1[p1.size() - 2], 1.8) << what;
        if (ends == RemapEnds::linear) {
          EXPECT_GT(pinf[pinf.size() - 1], 1.8) << what;
          EXPECT_GT(pinf[pinf.size() - 2], 1.8) << what;
        }
      }
}

// Grids over different domains are refused, naming both extents; within 1e-9 of the extent they
// are the same domain (the totals still agree to round-off).
TEST(Remap, MismatchedDomainsAreRefused) {
  const CellFaces s = grid(annulus, true, 20, 10, 1);
  CellFaces t = grid(annulus, true, 30, 12, 2);
  t.x.back() = 0.0701;
  try {
    remap(std::vector<double>(s.cells(), 1.0), s, t, Geometry::axisymmetric);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("[0.005, 0.07]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("[0.005, 0.0701]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("spans x in"), std::string::npos) << msg;
  }
  t = grid(annulus, true, 30, 12, 2);
  t.y.front() = -0.001;
  EXPECT_THROW(ConservativeRemap(s, t, Geometry::planar, RemapEnds::bounded, {"r", "z"}), InputError);
  try {
    ConservativeRemap(s, t, Geometry::planar, RemapEnds::bounded, {"r", "z"});
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("spans z in"), std::string::npos) << e.what();
  }
  t = grid(annulus, true, 30, 12, 2);
  t.x.back() *= 1.0 + 1e-11;
  t.y.front() = -1e-13;
  const std::vector<double> u = random_values(s.cells(), 5);
  EXPECT_NEAR(total(remap(u, s, t, Geometry::axisymmetric), t, Geometry::axisymmetric),
              total(u, s, Geometry::axisymmetric), 1e-9 * total_abs(u, s, Geometry::axisymmetric));
}

TEST(Remap, InvalidInputIsRefused) {
  const CellFaces s = grid(annulus, false, 20, 0, 1), t = grid(annulus, false, 30, 0, 2);
  const CellFaces t2 = grid(annulus, true, 30, 5, 2);
  EXPECT_THROW(ConservativeRemap(s, t2, Geometry::planar), InputError);  // 1D against 2D
  CellFaces bad = t;
  std::swap(bad.x[3], bad.x[4]);
  EXPECT_THROW(ConservativeRemap(s, bad, Geometry::planar), InputError);  // not increasing
  bad = t;
  bad.x[5] = NAN;
  EXPECT_THROW(ConservativeRemap(s, bad, Geometry::planar), InputError);
  EXPECT_THROW(ConservativeRemap(s, CellFaces{{0.005}, {}}, Geometry::planar), InputError);  // no cell
  const CellFaces neg{{-0.01, 0.02, 0.05}, {}}, neg2{{-0.01, 0.05}, {}};
  EXPECT_THROW(ConservativeRemap(neg, neg2, Geometry::axisymmetric), InputError);  // r < 0
  EXPECT_NO_THROW(ConservativeRemap(neg, neg2, Geometry::planar));
  const ConservativeRemap map(s, t, Geometry::planar);
  EXPECT_THROW(map.apply(std::vector<double>(19, 1.0)), InputError);  // wrong size
  std::vector<double> u(20, 1.0);
  u[7] = INFINITY;
  EXPECT_THROW(map.apply(u), InputError);
}
