// Unit tests of the structured axes: the stretched maps keep the end points, are monotone,
// put the small cells where asked, and keep neighbouring cell sizes within 1 + O(h).
#include <gtest/gtest.h>

#include <cmath>

#include "ngf/errors.hpp"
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
