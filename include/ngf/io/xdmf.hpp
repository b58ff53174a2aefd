// XDMF (version 3) description of a 2D result in an HDF5 file, so that ParaView opens it.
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
  // cell-centred fields stored in the HDF5 file as datasets of shape (ny, nx) (y slowest)
  std::vector<std::string> cell_fields;  // dataset paths, e.g. "/fields/w"
  // optional transient snapshots: datasets of shape (nt, ny, nx) and their times
  std::vector<std::string> series_fields;  // e.g. "/series/w"
  std::vector<double> times;
};

// Writes the XDMF text to `path` atomically (temporary name, then rename). Throws std::runtime_error.
void write_xdmf(const std::string& path, const XdmfGrid2D& grid);

// The XDMF text itself (for tests).
std::string xdmf_text(const XdmfGrid2D& grid);

}  // namespace ngf
