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

// The parameter of face f of an axis with pins: piecewise linear through (0, 0), (f_k, s_k) and
// (n, 1), where s_k is the pin's parameter in the unpinned map and f_k its face index.
struct PinnedParameter {
  std::vector<int> faces;       // f_k
  std::vector<double> s;        // s_k
  int n = 0;

  template <class Map>
  PinnedParameter(const AxisSpec& spec, const Map& map) : n(spec.n) {
    if (spec.pins.empty()) return;
    const int base = spec.pin_base > 0 && spec.pin_base <= spec.n ? spec.pin_base : spec.n;
    int prev_j = 0;
    double prev_x = spec.lo;
    for (double x : spec.pins) {
      if (!(x > prev_x && x < spec.hi))
        throw InputError(fmt::format("grid: the face positions to keep must increase strictly inside the axis "
                                     "({:.6g} after {:.6g}, axis [{:.6g}, {:.6g}])", x, prev_x, spec.lo, spec.hi));
      double a = 0.0, b = 1.0;  // map is increasing: bisection to round-off
      for (int it = 0; it < 200 && b - a > 1e-16; ++it) (map(0.5 * (a + b)) < x ? a : b) = 0.5 * (a + b);
      const double sk = 0.5 * (a + b);
      // (a pin within half a cell of the end is kept in the last cell but one)
      const int j = std::max(prev_j + 1, std::min(base - 1, static_cast<int>(std::lround(base * sk))));
      const int f = static_cast<int>(std::lround(static_cast<double>(j) * spec.n / base));
      const int f_prev = faces.empty() ? 0 : faces.back();
      if (j >= base || f <= f_prev || f >= spec.n)
        throw InputError(fmt::format("grid: {} cells are too few to put a face on each of the {} positions the "
                                     "scene keeps (at {:.6g} m); refine the grid", std::min(base, spec.n),
                                     spec.pins.size(), x));
      faces.push_back(f);
      s.push_back(sk);
      prev_j = j;
      prev_x = x;
    }
  }

  double operator()(int f) const {
    int f0 = 0, f1 = n;
    double s0 = 0.0, s1 = 1.0;
    for (std::size_t k = 0; k <= faces.size(); ++k) {
      f1 = k < faces.size() ? faces[k] : n;
      s1 = k < faces.size() ? s[k] : 1.0;
      if (f <= f1) break;
      f0 = f1;
      s0 = s1;
    }
    return s0 + (s1 - s0) * (f - f0) / static_cast<double>(f1 - f0);
  }
};

}  // namespace

Axis::Axis(const AxisSpec& spec) {
  if (spec.n < 3) throw InputError("grid: " + std::to_string(spec.n) + " cells; at least 3 are needed");
  if (!(spec.hi > spec.lo)) throw InputError("grid: the domain end must exceed its start");
  if (spec.beta < 0.0 || spec.beta > 20.0)
    throw InputError("grid.beta = " + std::to_string(spec.beta) + ": must lie in [0, 20]");
  const double p = (spec.center - spec.lo) / (spec.hi - spec.lo);
  if (spec.cluster == Cluster::interior && !(p > 0.0 && p < 1.0))
    throw InputError("grid: the clustering point must lie inside the domain");
  // interior clustering may be composed with a clustering towards both ends (walls): the
  // composition of two smooth monotone maps is smooth, so the scheme stays second order
  const auto map = [&](double s) {
    const double s_end = spec.cluster == Cluster::interior ? stretch(s, Cluster::both, spec.end_beta, 0.5) : s;
    return spec.lo + (spec.hi - spec.lo) * stretch(s_end, spec.cluster, spec.beta, p);
  };
  const PinnedParameter sigma(spec, map);
  faces_.resize(spec.n + 1);
  for (int f = 0; f <= spec.n; ++f) faces_[f] = map(sigma(f));
  for (std::size_t k = 0; k < sigma.faces.size(); ++k) faces_[sigma.faces[k]] = spec.pins[k];  // exactly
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
