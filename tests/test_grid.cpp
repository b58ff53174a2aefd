// Unit tests of the structured axes: the stretched maps keep the end points, are monotone,
// put the small cells where asked, and keep neighbouring cell sizes within 1 + O(h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "ngf/errors.hpp"
#include "ngf/discretization/interpolation.hpp"
#include "ngf/mesh/grid.hpp"

using namespace ngf;

namespace {
double max_neighbour_ratio(const Axis& a) {
  double r = 1.0;
  for (int i = 1; i < a.n(); ++i) r = std::max(r, std::max(a.width(i) / a.width(i - 1), a.width(i - 1) / a.width(i)));
  return r;
}
int argmin_width(const Axis& a) {
  int k = 0;
  for (int i = 1; i < a.n(); ++i)
    if (a.width(i) < a.width(k)) k = i;
  return k;
}
}  // namespace

TEST(Grid, ClusteringPutsSmallCellsWhereAsked) {
  const Axis low({0.0, 1.0, 50, Cluster::low, 3.0});
  EXPECT_EQ(argmin_width(low), 0);
  const Axis high({0.0, 1.0, 50, Cluster::high, 3.0});
  EXPECT_EQ(argmin_width(high), 49);
  const Axis mid({0.005, 0.07, 64, Cluster::interior, 4.0, 0.0475});
  const double xm = mid.centres()[argmin_width(mid)];
  EXPECT_NEAR(xm, 0.0475, mid.width(argmin_width(mid)));
  for (const Axis* a : {&low, &high, &mid}) {
    EXPECT_DOUBLE_EQ(a->faces().front(), a->lo());
    for (int i = 0; i < a->n(); ++i) EXPECT_GT(a->width(i), 0.0);
  }
}

TEST(Grid, InteriorWithWallClusteringIsSmoothAndRefinesTheEnds) {
  const AxisSpec plain{0.005, 0.07, 64, Cluster::interior, 3.0, 0.0475, 0.0};
  AxisSpec walls = plain;
  walls.end_beta = 2.0;
  const Axis a(plain), b(walls);
  EXPECT_LT(b.width(0), a.width(0));
  EXPECT_LT(b.width(63), a.width(63));
  EXPECT_DOUBLE_EQ(b.faces().back(), 0.07);
  // smooth maps: neighbouring ratios 1 + O(h), falling as the grid is refined
  const AxisSpec fine{0.005, 0.07, 256, Cluster::interior, 3.0, 0.0475, 2.0};
  const double r64 = max_neighbour_ratio(b), r256 = max_neighbour_ratio(Axis(fine));
  EXPECT_LT(r64, 1.2);
  EXPECT_LT(r256 - 1.0, 0.5 * (r64 - 1.0));
}

TEST(Grid, BadAxesAreInputErrors) {
  EXPECT_THROW(Axis({0.0, 1.0, 2}), InputError);
  EXPECT_THROW(Axis({1.0, 0.0, 10}), InputError);
  EXPECT_THROW(Axis({0.0, 1.0, 10, Cluster::interior, 2.0, 1.5}), InputError);
  EXPECT_THROW(Axis({0.0, 1.0, 100, Cluster::both, 20.0}), InputError);  // cells 1e8 apart
}

// Kept faces (pins): each pin is a face of every grid, the grids n = base 2^k share one map (the
// faces of n are every other face of 2n), and away from the pins the map stays smooth.
TEST(Grid, PinsAreFacesOfEveryGridAndRefinementKeepsTheMap) {
  AxisSpec s{0.005, 0.07, 20, Cluster::interior, 3.0, 0.0475, 0.0};
  s.pins = {0.0475 - 0.0012, 0.0475 + 0.0012};
  s.pin_base = 20;
  std::vector<double> prev;
  for (int n : {20, 40, 80, 160, 320}) {
    s.n = n;
    const Axis a(s);
    for (double p : s.pins) {
      const auto& f = a.faces();
      EXPECT_TRUE(std::find(f.begin(), f.end(), p) != f.end()) << "pin " << p << " is not a face of n = " << n;
    }
    if (!prev.empty()) {
      for (std::size_t k = 0; k < prev.size(); ++k) EXPECT_NEAR(a.faces()[2 * k], prev[k], 1e-15) << "n = " << n;
    }
    prev = a.faces();
    // a pin is a face where the size ratio jumps by a fixed factor; elsewhere the ratio -> 1
    EXPECT_LT(max_neighbour_ratio(a), 2.0) << n;
  }
  // not a multiple of the base: the pins are still faces
  s.n = 70;
  const Axis odd(s);
  for (double p : s.pins) EXPECT_TRUE(std::find(odd.faces().begin(), odd.faces().end(), p) != odd.faces().end());
  // a pin near an end stays inside: the last cell but one of the base grid
  AxisSpec top{0.0, 0.05, 60, Cluster::low, 1.5, 0.0, 0.0};
  top.pins = {0.05 - 0.0012};
  top.pin_base = 10;
  const Axis t(top);
  EXPECT_DOUBLE_EQ(t.faces()[54], 0.05 - 0.0012);
}

TEST(Grid, PinsOutsideTheAxisOrTooManyAreInputErrors) {
  AxisSpec s{0.0, 1.0, 10};
  s.pins = {0.5, 0.4};
  EXPECT_THROW(Axis{s}, InputError);
  s.pins = {1.5};
  EXPECT_THROW(Axis{s}, InputError);
  s.n = 3;
  s.pins = {0.2, 0.3, 0.4, 0.5};
  EXPECT_THROW(Axis{s}, InputError);
}

// Probe interpolation: exact for cubics on stretched centres, order 4 on a smooth field, and held
// (bilinear) outside the centres.
TEST(Interpolation, BicubicIsExactForCubicsAndFourthOrder) {
  const auto field = [](const Axis& ax, const Axis& ay, auto fn) {
    std::vector<double> f(ax.n() * ay.n());
    for (int j = 0; j < ay.n(); ++j)
      for (int i = 0; i < ax.n(); ++i) f[i + ax.n() * j] = fn(ax.centres()[i], ay.centres()[j]);
    return f;
  };
  const Axis ax({0.005, 0.07, 17, Cluster::interior, 3.0, 0.0475}), ay({0.0, 0.05, 11, Cluster::low, 1.5});
  const auto cubic = [](double x, double y) { return 1.0 + 3 * x - 40 * x * x * y + 900 * x * x * x - 2e3 * y * y * y; };
  const auto f = field(ax, ay, cubic);
  for (double x : {0.006, 0.03, 0.0475, 0.069})
    for (double y : {0.003, 0.025, 0.047}) {
      if (x < ax.centres().front() || x > ax.centres().back() || y < ay.centres().front() || y > ay.centres().back()) continue;
      EXPECT_NEAR(bicubic(ax.centres(), ay.centres(), f, x, y), cubic(x, y), 1e-12) << x << " " << y;
    }
  const auto smooth = [](double x, double y) { return std::sin(90 * x) * std::cos(40 * y); };
  double e_prev = 0.0;
  for (int n : {16, 32, 64}) {
    const Axis bx({0.005, 0.07, n, Cluster::interior, 3.0, 0.0475}), by({0.0, 0.05, n, Cluster::low, 1.5});
    const double e = std::abs(bicubic(bx.centres(), by.centres(), field(bx, by, smooth), 0.0401, 0.0333) - smooth(0.0401, 0.0333));
    if (e_prev > 0.0) {
      EXPECT_GT(e_prev / e, 10.0) << n;  // order 4: 16 per halving
    }
    e_prev = e;
  }
  EXPECT_DOUBLE_EQ(bicubic(ax.centres(), ay.centres(), f, 0.001, 0.02), bilinear(ax.centres(), ay.centres(), f, 0.001, 0.02));
}
