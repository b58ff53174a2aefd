// Structured cell-centred grids: a 1D axis (uniform or stretched) and the geometry metric.
#pragma once
#include <string>
#include <vector>

namespace ngf {

// Planar: metric m = 1, coordinate y. Axisymmetric: metric m = r, coordinate r.
enum class Geometry { planar, axisymmetric };

// Where a stretched axis puts its small cells.
enum class Cluster { none, low, high, both, interior };

struct AxisSpec {
  double lo = 0.0;           // (m)
  double hi = 1.0;           // (m)
  int n = 100;               // number of cells
  Cluster cluster = Cluster::none;
  double beta = 0.0;         // stretching strength (0: uniform)
  double center = 0.0;       // Cluster::interior: the point where cells are smallest (m)
  double end_beta = 0.0;     // Cluster::interior: extra tanh clustering towards both ends (0: none)
  // Positions strictly inside (lo, hi) that must be faces: kinks of boundary data or coefficients,
  // so that no cell straddles one. Each is given the face index round(pin_base s_k) of the pin_base
  // grid (s_k its parameter in the unpinned map), scaled by n / pin_base; the parameter is then
  // remapped piecewise linearly between pins. So every grid n = pin_base 2^k has the same map (the
  // coarser grids of a sequencing hierarchy are subsets of the finer ones) and the error expands
  // regularly in h. pin_base = 0: n.
  std::vector<double> pins{};
  int pin_base = 0;
};

// A 1D axis of n cells. Faces come from a smooth map of a uniform parameter (tanh towards the
// ends, sinh about an interior point), so the
// ratio of neighbouring cell sizes is 1 + O(h) and the finite-volume scheme stays second order;
// centres are the midpoints of their faces. With pins the map is smooth between pins (a pin is a
// face where the ratio of neighbouring sizes may jump by a fixed factor, the same on every grid).
class Axis {
 public:
  explicit Axis(const AxisSpec& spec);
  // One cell [0, 1]: the unit depth of a 1D grid (a row of cells with no faces along y).
  static Axis unit_depth();
  int n() const { return static_cast<int>(centres_.size()); }
  double lo() const { return faces_.front(); }
  double hi() const { return faces_.back(); }
  const std::vector<double>& faces() const { return faces_; }      // n + 1 (m)
  const std::vector<double>& centres() const { return centres_; }  // n (m)
  double width(int i) const { return faces_[i + 1] - faces_[i]; }
  double min_width() const;
  double max_width() const;

 private:
  Axis() = default;
  std::vector<double> faces_, centres_;
};

std::string to_string(Geometry g);
std::string to_string(Cluster c);

}  // namespace ngf
