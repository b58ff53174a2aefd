// Conservative remapping of cell averages between two structured tensor grids that cover the same
// domain (a restart on another grid). Each source cell carries a linear reconstruction about its
// volume centroid; each target cell gets the exact volume-weighted average of it over the target
// cell (overlaps of tensor cells are rectangles, so the integrals are closed-form).
//
// What holds (tests/test_remap.cpp), with the default RemapEnds::bounded:
// - conservation: sum(target average * target volume) equals the source's sum to round-off;
// - bounds: every target average lies within [min, max] of the source averages, and within the
//   range of the source cells it overlaps and their neighbours (no new extrema);
// - identity: the same faces in, the same values out, bitwise (and a constant stays bitwise);
// - exactness: a linear field (in x and y) is reproduced exactly in every target cell that
//   overlaps only interior source cells (not the first or last cell of an axis), on any grids;
//   in the outermost source cells the average of a monotone profile is an extremum of its
//   neighbourhood, so the limiter flattens it and the remap is first order there;
// - second order for smooth fields in the volume-weighted L1 error (the outermost cells are a
//   strip of width h with an O(h) error); the max error is O(h^2) away from the outermost
//   source cells, O(h) with them.
// RemapEnds::linear lets the outermost cells extrapolate their one-sided slope to the domain's
// ends: linear fields are then exact in every cell and the max error is O(h^2), but a target
// cell that overlaps an outermost source cell may exceed the source's range (by at most the
// extrapolation over that cell). Both conserve and keep the bounds everywhere else.
//
// Slopes: the central difference of the neighbouring averages over their centroid distance (one-
// sided in the outermost cells), scaled by one Barth-Jespersen factor per cell so that the
// reconstruction at every corner of the cell stays within the range of the averages of the cell
// and its neighbours (3 in 1D, the 3 x 3 block in 2D). Minmod or MC applied per direction bound
// the face values, but on stretched grids and at the corners of 2D cells they can overshoot.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "ngf/mesh/grid.hpp"

namespace ngf {

// A structured tensor grid given by its faces; cells are indexed c = i + nx j. No y faces: a 1D
// grid (one row of cells of unit depth along y).
struct CellFaces {
  std::vector<double> x, y;
  int nx() const { return static_cast<int>(x.size()) - 1; }
  int ny() const { return y.empty() ? 1 : static_cast<int>(y.size()) - 1; }
  int cells() const { return nx() * ny(); }
  bool one_dimensional() const { return y.empty(); }
};

// How the outermost source cells are reconstructed (see above).
enum class RemapEnds { bounded, linear };

// The volumes of the cells: (x_e - x_w) dy planar, int r dr dy axisymmetric (x = r), dy = 1 in 1D.
std::vector<double> cell_volumes(const CellFaces& grid, Geometry geometry);

// The remap from one grid to another, set up once (the overlaps of the two grids) and applied to
// any number of fields. Throws InputError for invalid faces (fewer than 2, not finite, not
// strictly increasing, r < 0 in the axisymmetric geometry), a 1D grid against a 2D one, and
// grids whose extents differ by more than 1e-9 of the extent along an axis (the messages call the
// axes by `axis_names`). Within that tolerance the target's outermost faces are taken as the
// source's, so the totals agree to round-off.
class ConservativeRemap {
 public:
  ConservativeRemap(CellFaces from, CellFaces to, Geometry geometry, RemapEnds ends = RemapEnds::bounded,
                    std::pair<std::string, std::string> axis_names = {"x", "y"});

  // The target cell averages of the source cell averages `values` (from.cells() of them, all
  // finite; else InputError). A round-off excursion beyond the range of the reconstruction (the
  // source's [min, max] with RemapEnds::bounded) is clipped.
  std::vector<double> apply(const std::vector<double>& values) const;

  const CellFaces& from() const { return from_; }
  const CellFaces& to() const { return to_; }
  Geometry geometry() const { return geometry_; }

 private:
  // The part of a target cell (along one axis) that lies in source cell `src`, by its moments
  // about the source cell's centroid: m0 = int m dx, m1 = int m (x - centroid) dx (metric m = r
  // along an axisymmetric x, else 1).
  struct Piece {
    int src;
    double m0, m1;
  };
  // One axis: the pieces of target cell k are pieces[begin[k]] .. pieces[begin[k + 1] - 1];
  // `volume[k]` is the sum of their m0; the source cells' centroids and their extents from it.
  struct AxisMap {
    std::vector<Piece> pieces;
    std::vector<int> begin;
    std::vector<double> volume;
    std::vector<double> centroid, to_lo, to_hi;
  };
  // The limited slopes of every source cell, and the range of the reconstruction.
  void slopes(const std::vector<double>& u, std::vector<double>& sx, std::vector<double>& sy, double& lo,
              double& hi) const;

  CellFaces from_, to_;
  Geometry geometry_;
  RemapEnds ends_;
  bool identity_ = false;
  AxisMap mx_, my_;
};

// One-off remap: ConservativeRemap(from, to, geometry, ends).apply(values).
std::vector<double> remap(const std::vector<double>& values, const CellFaces& from, const CellFaces& to,
                          Geometry geometry, RemapEnds ends = RemapEnds::bounded);

}  // namespace ngf
