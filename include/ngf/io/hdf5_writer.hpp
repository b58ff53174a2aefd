// HDF5 output of a run, in the schema documented in docs/output.md. The file is written under a
// temporary name and renamed when complete, so a failed run never leaves a valid-looking file.
#pragma once
#include <map>
#include <string>
#include <vector>

namespace ngf {

// Everything that goes into one result file, as plain data (no solver types).
struct ResultData {
  // root attributes
  std::map<std::string, std::string> string_attrs;  // ngf_version, scene, form, mode, geometry, ...
  std::map<std::string, double> double_attrs;       // w_wall, mu_s, ...
  std::map<std::string, long> int_attrs;            // converged, ...
  // /grid: 1D centres and faces (written when non-empty), and further grid datasets (2D axes)
  std::vector<double> centres, faces;
  // shape of one field (e.g. {nz, nr}, slowest first); empty: 1D, one value per cell
  std::vector<std::size_t> field_shape;
  // /fields/<name> with unit; written in the order given
  struct Field {
    std::string name, unit;
    std::vector<double> values;
  };
  std::vector<Field> fields;
  std::vector<Field> grid;   // /grid/<name>, 1D datasets
  std::vector<Field> local;  // /local/<name>; empty: group not written
  // /series (transient runs): times, scalar series, field snapshots (row-major nt x n)
  std::vector<double> times;
  std::vector<Field> series_scalars;  // each of length nt
  std::vector<Field> series_fields;   // each of length nt * n
  // /stages (a scheduled transient): one value per stage in each dataset
  std::vector<Field> stages;
  // /case: the resolved case text
  std::string case_text;
  // /stats: attributes
  std::map<std::string, double> stats;
};

// Writes `data` to `path` (via `path + ".partial"`, then rename). Throws std::runtime_error on failure.
void write_hdf5(const std::string& path, const ResultData& data);

// Writes a text file atomically (temporary name, then rename).
void write_text_atomic(const std::string& path, const std::string& text);

}  // namespace ngf
