// The state of an earlier run, read back from its HDF5 result (docs/output.md; a checkpoint file in
// the same layout reads the same way), and that state carried over to another grid: the pieces of
// initial.kind = "file" (a restart).
#pragma once
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "ngf/discretization/remap.hpp"
#include "ngf/mesh/grid.hpp"

namespace ngf {

// Which state of the file: the final fields (/fields/w, /fields/g), a snapshot of /series/w,
// /series/g by index (0 the first; negative counts from the end, -1 the last), or the snapshot
// whose time is nearest to a given time (of two equally near, the earlier; the time chosen is in
// StoredState::time and ::description, so a caller may refuse a snapshot too far away).
struct StateSelector {
  enum class Kind { final_fields, index, time };
  Kind kind = Kind::final_fields;
  long index = -1;
  double time = 0.0;  // (s)

  static StateSelector final_fields() { return {}; }
  static StateSelector snapshot(long index) { return {Kind::index, index, 0.0}; }
  static StateSelector nearest(double time) { return {Kind::time, -1, time}; }
};

// One state read from a result file. Cells are c = i + nx j (i along x: y or r in 1D, r in the
// split-bottom cell; j along z), as in the model's state vector.
struct StoredState {
  std::string path;                              // the file read
  std::string scene, geometry, coordinate;       // root attributes ("" when the file has none)
  std::string mode, state;                       // root attributes: run mode, end state
  int nx = 0, ny = 0;                            // cells along x and y; ny = 0 for a 1D result
  std::vector<double> x_faces, y_faces;          // (m) nx + 1, and ny + 1 (empty in 1D)
  std::vector<double> w, ln_g;                   // per cell: w (w_unit), ln g (g in 1/s, > 0)
  double time = 0.0;                             // (s) of the state (see read_state)
  int snapshot = -1;                             // index in /series (0 .. snapshots - 1); -1: the final fields
  int snapshots = 0;                             // number of snapshots in the file
  std::string description;                       // e.g. "'out/a/annular.h5': snapshot 3 of 41 (t = 0.1 s)"
  // The final fields of a transient or a checkpoint: root attributes wall_travel, stage, stage_start
  std::optional<double> wall_travel, stage_start;
  std::optional<long> stage;

  int cells() const { return nx * (ny == 0 ? 1 : ny); }
  CellFaces faces() const { return {x_faces, y_faces}; }
};

// Reads one state of the result file `path` (or of the result directory `path`: the <name>.h5
// beside its <name>.resolved.toml). The time of the final fields is the root attribute `t_final`
// when the file has one, else, for a transient mode, the last output time (the series always ends
// with the final state), else 0 (a steady result). Every failure is an InputError that names the
// file and what is wrong: no such file, not an HDF5 file, not an ngf result (no /fields/w or
// /fields/g), a grid or field of the wrong size, no snapshots, a snapshot index out of range,
// a non-finite w, a g that is not finite and positive.
StoredState read_state(const std::string& path, const StateSelector& which = {});

// The state carried over to a target grid (faces x, y; no y faces for 1D) of the given geometry,
// w and ln g remapped separately (conservative; bounded or linear at the domain's ends: see
// remap.hpp). The same faces give the stored values back bitwise. InputError when the stored
// geometry (when the file names one) or the dimension differs, or when the domains differ; the
// message names the file.
struct RemappedState {
  std::vector<double> w, ln_g;  // per target cell
};
RemappedState remap_state(const StoredState& s, const CellFaces& target, Geometry geometry,
                          RemapEnds ends = RemapEnds::bounded);

// The lock that serialises every use of the HDF5 library in the process (the serial library is
// not thread-safe, and members of a series read and write from several threads). read_state holds
// it; write_hdf5 must hold the same one.
std::mutex& hdf5_mutex();

}  // namespace ngf
