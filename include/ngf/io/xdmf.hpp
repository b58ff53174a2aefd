// XDMF (version 3) description of a result in an HDF5 file, so that ParaView opens it with either
// of its readers: the "XDMF Reader" (Xdmf2 library) and "Xdmf3 Reader S/T".
#pragma once
#include <string>
#include <vector>

namespace ngf {

struct XdmfGrid2D {
  std::string h5_file;          // file name of the HDF5 file, relative to the XDMF file
  std::string x_name = "r";     // coordinate names for the labels
  std::string y_name = "z";
  std::vector<double> x_faces;  // cell faces along x (nx + 1), m; written as node coordinates
  std::vector<double> y_faces;  // (ny + 1)
  // How a field is stored: false: datasets of shape (ny, nx) (y slowest); true: a 1D result shown
  // as a column one cell wide (nx = 1), datasets of shape (ny).
  bool column = false;
  // cell-centred fields stored in the HDF5 file, e.g. "/fields/w"
  std::vector<std::string> cell_fields;
  // optional transient snapshots: datasets of shape (nt, <field shape>), and their times
  std::vector<std::string> series_fields;  // e.g. "/series/w"
  std::vector<double> times;
};

// Sets `grid` up for a 1D result: a column one cell wide whose cells along y are those of
// `faces`, named `coordinate`; the width (x, 0 to a tenth of the column's length) is only for
// the display.
void set_column(XdmfGrid2D& grid, const std::vector<double>& faces, const std::string& coordinate);

// Writes the XDMF text to `path` atomically (temporary name, then rename). Throws
// std::invalid_argument on bad input, std::runtime_error when the file cannot be written.
void write_xdmf(const std::string& path, const XdmfGrid2D& grid);

// The XDMF text itself (for tests).
std::string xdmf_text(const XdmfGrid2D& grid);

}  // namespace ngf
