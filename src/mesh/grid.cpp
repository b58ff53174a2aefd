// Structured 1D axes (see include/ngf/mesh/grid.hpp).
#include "ngf/mesh/grid.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>

#include "ngf/errors.hpp"

namespace ngf {

namespace {
// Map of the uniform parameter s in [0, 1] onto [0, 1], clustering points where asked; p is the
// interior clustering point as a fraction of the axis. The interior map is
// p (1 + sinh(beta (s - B)) / sinh(beta B)), with B chosen so that s = 1 maps to 1.
double stretch(double s, Cluster c, double beta, double p) {
  if (c == Cluster::none || beta < 1e-8) return s;
  if (c == Cluster::interior) {
    const double B = 0.5 / beta * std::log((1.0 + (std::exp(beta) - 1.0) * p) / (1.0 + (std::exp(-beta) - 1.0) * p));
    return p * (1.0 + std::sinh(beta * (s - B)) / std::sinh(beta * B));
  }
  switch (c) {
    case Cluster::low: return 1.0 + std::tanh(beta * (s - 1.0)) / std::tanh(beta);
    case Cluster::high: return std::tanh(beta * s) / std::tanh(beta);
    case Cluster::both: return 0.5 * (1.0 + std::tanh(beta * (s - 0.5)) / std::tanh(0.5 * beta));
    default: return s;
  }
}
}  // namespace

Axis::Axis(const AxisSpec& spec) {
  if (spec.n < 3) throw InputError("grid: " + std::to_string(spec.n) + " cells; at least 3 are needed");
  if (!(spec.hi > spec.lo)) throw InputError("grid: the domain end must exceed its start");
  if (spec.beta < 0.0 || spec.beta > 20.0)
    throw InputError("grid.beta = " + std::to_string(spec.beta) + ": must lie in [0, 20]");
  const double p = (spec.center - spec.lo) / (spec.hi - spec.lo);
  if (spec.cluster == Cluster::interior && !(p > 0.0 && p < 1.0))
    throw InputError("grid: the clustering point must lie inside the domain");
  faces_.resize(spec.n + 1);
  for (int f = 0; f <= spec.n; ++f) {
    const double s = static_cast<double>(f) / spec.n;
    // interior clustering may be composed with a clustering towards both ends (walls): the
    // composition of two smooth monotone maps is smooth, so the scheme stays second order
    const double s_end = spec.cluster == Cluster::interior ? stretch(s, Cluster::both, spec.end_beta, 0.5) : s;
    faces_[f] = spec.lo + (spec.hi - spec.lo) * stretch(s_end, spec.cluster, spec.beta, p);
  }
  faces_.front() = spec.lo;
  faces_.back() = spec.hi;
  centres_.resize(spec.n);
  for (int i = 0; i < spec.n; ++i) centres_[i] = 0.5 * (faces_[i] + faces_[i + 1]);
  for (int i = 0; i < spec.n; ++i)
    if (!(width(i) > 0.0)) throw InputError("grid: stretching too strong, a cell has zero width");
  // Beyond this the fluidity rows mix terms of very different size and Newton meets round-off.
  if (max_width() > 1e6 * min_width())
    throw InputError(fmt::format("grid: stretching too strong: the largest cell is {:.3g} times the smallest (at most 1e6); "
                                 "lower the stretching strength (grid.beta; split_bottom: grid.r_beta, grid.r_wall_beta or grid.z_beta)",
                                 max_width() / min_width()));
}

Axis Axis::unit_depth() {
  Axis a;
  a.faces_ = {0.0, 1.0};
  a.centres_ = {0.5};
  return a;
}

double Axis::min_width() const {
  double w = width(0);
  for (int i = 1; i < n(); ++i) w = std::min(w, width(i));
  return w;
}

double Axis::max_width() const {
  double w = width(0);
  for (int i = 1; i < n(); ++i) w = std::max(w, width(i));
  return w;
}

std::string to_string(Geometry g) { return g == Geometry::planar ? "planar" : "axisymmetric"; }

std::string to_string(Cluster c) {
  switch (c) {
    case Cluster::none: return "none";
    case Cluster::low: return "low";
    case Cluster::high: return "high";
    case Cluster::both: return "both";
    case Cluster::interior: return "interior";
  }
  return "none";
}

}  // namespace ngf
