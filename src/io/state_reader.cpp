// Reads a state back from a result file (HDF5 C API) and carries it to another grid (see
// include/ngf/io/state_reader.hpp).
#include "ngf/io/state_reader.hpp"

#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <optional>
#include <utility>

#include "ngf/errors.hpp"
#include "hdf5_common.hpp"

namespace ngf {

std::mutex& hdf5_mutex() {
  static std::mutex m;
  return m;
}

namespace {

namespace fs = std::filesystem;

using namespace io_detail;

std::string dims_text(const std::vector<hsize_t>& d) {
  std::string s = "(";
  for (std::size_t k = 0; k < d.size(); ++k) s += (k ? ", " : "") + std::to_string(d[k]);
  return s + ")";
}

// The objects of one open result file; every message names the file.
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)), file_(open(path_)) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(fmt::format("cannot read the state of '{}': {}", path_, what));
  }
  const std::string& path() const { return path_; }

  // Whether the object `name` ("/a/b") exists, checked link by link (H5Lexists fails on a path
  // whose parent is missing).
  bool exists(const std::string& name) const {
    std::size_t pos = 0;
    while (pos != std::string::npos) {
      pos = name.find('/', pos + 1);
      const std::string prefix = name.substr(0, pos);
      const htri_t e = H5Lexists(file_.get(), prefix.c_str(), H5P_DEFAULT);
      if (e < 0) fail("cannot look up " + prefix + hdf5_detail());
      if (e == 0) return false;
    }
    return true;
  }

  // The shape of dataset `name`, checked to hold floating-point numbers.
  std::vector<hsize_t> shape(const std::string& name) const {
    const Dataset ds = open_dataset(name);
    const Datatype type(H5Dget_type(ds.get()));
    if (!type.valid()) fail("cannot read the type of " + name + hdf5_detail());
    if (H5Tget_class(type.get()) != H5T_FLOAT) fail(name + " does not hold floating-point numbers");
    const Space space(H5Dget_space(ds.get()));
    if (!space.valid()) fail("cannot read the dataspace of " + name + hdf5_detail());
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0) fail("cannot read the rank of " + name + hdf5_detail());
    std::vector<hsize_t> dims(rank);
    if (rank > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0)
      fail("cannot read the shape of " + name + hdf5_detail());
    return dims;
  }

  // All of dataset `name` (shape checked by the caller), as doubles.
  std::vector<double> read(const std::string& name, std::size_t count) const {
    const Dataset ds = open_dataset(name);
    std::vector<double> v(count);
    if (count > 0 && H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      fail("cannot read " + name + hdf5_detail());
    return v;
  }

  // Row k of dataset `name` of shape (nt, ...): the `count` values of one snapshot, read alone
  // (a long series need not fit in memory).
  std::vector<double> read_row(const std::string& name, const std::vector<hsize_t>& dims, hsize_t k) const {
    const Dataset ds = open_dataset(name);
    const Space file_space(H5Dget_space(ds.get()));
    if (!file_space.valid()) fail("cannot read the dataspace of " + name + hdf5_detail());
    std::vector<hsize_t> start(dims.size(), 0), count = dims;
    start[0] = k;
    count[0] = 1;
    if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0)
      fail("cannot select snapshot " + std::to_string(k) + " of " + name + hdf5_detail());
    hsize_t n = 1;
    for (std::size_t d = 1; d < dims.size(); ++d) n *= dims[d];
    const Space mem_space(H5Screate_simple(1, &n, nullptr));
    if (!mem_space.valid()) fail("cannot create a dataspace for " + name + hdf5_detail());
    std::vector<double> v(n);
    if (n > 0 && H5Dread(ds.get(), H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(), H5P_DEFAULT, v.data()) < 0)
      fail("cannot read snapshot " + std::to_string(k) + " of " + name + hdf5_detail());
    return v;
  }

  // A root string attribute (variable or fixed length), or "" when there is none.
  std::string string_attr(const char* name) const {
    const htri_t e = H5Aexists(file_.get(), name);
    if (e < 0) fail(std::string("cannot look up the root attribute '") + name + "'" + hdf5_detail());
    if (e == 0) return {};
    const Attribute attr(H5Aopen(file_.get(), name, H5P_DEFAULT));
    if (!attr.valid()) fail(std::string("cannot open the root attribute '") + name + "'" + hdf5_detail());
    const Datatype type(H5Aget_type(attr.get()));
    if (!type.valid() || H5Tget_class(type.get()) != H5T_STRING)
      fail(std::string("the root attribute '") + name + "' is not a string");
    const htri_t vlen = H5Tis_variable_str(type.get());
    if (vlen < 0) fail(std::string("cannot read the type of the root attribute '") + name + "'" + hdf5_detail());
    const Datatype mem(H5Tget_native_type(type.get(), H5T_DIR_ASCEND));
    if (!mem.valid()) fail(std::string("cannot read the type of the root attribute '") + name + "'" + hdf5_detail());
    if (vlen > 0) {
      char* ptr = nullptr;
      if (H5Aread(attr.get(), mem.get(), &ptr) < 0)
        fail(std::string("cannot read the root attribute '") + name + "'" + hdf5_detail());
      std::string s = ptr ? ptr : "";
      H5free_memory(ptr);
      return s;
    }
    const std::size_t size = H5Tget_size(type.get());
    std::string s(size, '\0');
    if (size > 0 && H5Aread(attr.get(), mem.get(), s.data()) < 0)
      fail(std::string("cannot read the root attribute '") + name + "'" + hdf5_detail());
    return s.substr(0, s.find('\0'));
  }

  // A root numeric attribute as a double, if the file has it.
  std::optional<double> double_attr(const char* name) const {
    const htri_t e = H5Aexists(file_.get(), name);
    if (e < 0) fail(std::string("cannot look up the root attribute '") + name + "'" + hdf5_detail());
    if (e == 0) return std::nullopt;
    const Attribute attr(H5Aopen(file_.get(), name, H5P_DEFAULT));
    if (!attr.valid()) fail(std::string("cannot open the root attribute '") + name + "'" + hdf5_detail());
    const Datatype type(H5Aget_type(attr.get()));
    const Space space(H5Aget_space(attr.get()));
    if (!type.valid() || !space.valid()) fail(std::string("cannot read the root attribute '") + name + "'");
    const H5T_class_t cls = H5Tget_class(type.get());
    if ((cls != H5T_FLOAT && cls != H5T_INTEGER) || H5Sget_simple_extent_npoints(space.get()) != 1)
      fail(std::string("the root attribute '") + name + "' is not a number");
    double v = 0.0;
    if (H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &v) < 0)
      fail(std::string("cannot read the root attribute '") + name + "'" + hdf5_detail());
    return v;
  }

 private:
  static hid_t open(const std::string& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw InputError(fmt::format("cannot read the state of '{}': no such file", path));
    if (!fs::is_regular_file(path, ec))
      throw InputError(fmt::format("cannot read the state of '{}': not a regular file", path));
    if (H5Fis_hdf5(path.c_str()) <= 0)
      throw InputError(fmt::format("cannot read the state of '{}': not an HDF5 file", path));
    const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id < 0) throw InputError(fmt::format("cannot read the state of '{}': cannot open it{}", path, hdf5_detail()));
    return id;
  }

  Dataset open_dataset(const std::string& name) const {
    Dataset ds(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT));
    if (!ds.valid()) fail("cannot open " + name + hdf5_detail());
    return ds;
  }

  std::string path_;
  File file_;
};

// A result directory: the <name>.h5 beside its <name>.resolved.toml.
std::string result_file_in(const std::string& dir) {
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string f = e.path().filename().string();
    const std::string suffix = ".resolved.toml";
    if (f.size() > suffix.size() && f.compare(f.size() - suffix.size(), suffix.size(), suffix) == 0) {
      const fs::path h5 = e.path().parent_path() / (f.substr(0, f.size() - suffix.size()) + ".h5");
      if (fs::is_regular_file(h5, ec)) found.push_back(h5.string());
    }
  }
  if (ec) throw InputError(fmt::format("cannot read the state of '{}': cannot list the directory: {}", dir, ec.message()));
  if (found.size() == 1) return found.front();
  if (found.empty()) {
    const bool failed = fs::exists(fs::path(dir) / "error.json", ec);
    throw InputError(fmt::format("cannot read the state of '{}': the directory holds no result (<case>.h5 beside "
                                 "<case>.resolved.toml){}",
                                 dir, failed ? "; its error.json records a failed run" : ""));
  }
  throw InputError(fmt::format("cannot read the state of '{}': the directory holds {} results; name the .h5 file",
                               dir, found.size()));
}

// The faces of one axis: finite and strictly increasing, n + 1 of them for n >= 1 cells.
std::vector<double> read_faces(const Reader& r, const std::string& name) {
  const std::vector<hsize_t> d = r.shape(name);
  if (d.size() != 1 || d[0] < 2) r.fail(name + " has shape " + dims_text(d) + ", expected (n + 1) with n >= 1");
  std::vector<double> f = r.read(name, d[0]);
  for (std::size_t k = 0; k < f.size(); ++k)
    if (!std::isfinite(f[k]) || (k > 0 && !(f[k] > f[k - 1])))
      r.fail(fmt::format("{} is not finite and strictly increasing (face {} = {:.17g})", name, k, f[k]));
  return f;
}

// w and g of one state: w finite, g finite and positive, returned as ln g.
void take_fields(const Reader& r, const std::string& where, std::vector<double> w, const std::vector<double>& g,
                 int nx, StoredState& s) {
  const auto cell = [&](std::size_t c) {
    return s.ny == 0 ? fmt::format("cell {}", c) : fmt::format("cell {} (i = {}, j = {})", c, c % nx, c / nx);
  };
  for (std::size_t c = 0; c < w.size(); ++c)
    if (!std::isfinite(w[c])) r.fail(fmt::format("w is not finite at {} of {}", cell(c), where));
  s.ln_g.resize(g.size());
  for (std::size_t c = 0; c < g.size(); ++c) {
    if (!(std::isfinite(g[c]) && g[c] > 0.0))
      r.fail(fmt::format("g = {:.6g} at {} of {}: the fluidity must be finite and positive", g[c], cell(c), where));
    s.ln_g[c] = std::log(g[c]);
  }
  s.w = std::move(w);
}

StoredState read_file(const std::string& path, const StateSelector& which) {
  const Reader r(path);
  StoredState s;
  s.path = path;
  if (!r.exists("/fields/w") || !r.exists("/fields/g"))
    r.fail("not an ngf result (no /fields/w and /fields/g)");
  s.scene = r.string_attr("scene");
  s.geometry = r.string_attr("geometry");
  s.coordinate = r.string_attr("coordinate");
  s.mode = r.string_attr("mode");
  s.state = r.string_attr("state");

  // The grid: 2D results have /grid/r_faces and /grid/z_faces, fields of shape (nz, nr).
  std::vector<hsize_t> field_dims;
  if (r.exists("/grid/r_faces")) {
    if (!r.exists("/grid/z_faces")) r.fail("has /grid/r_faces but no /grid/z_faces");
    s.x_faces = read_faces(r, "/grid/r_faces");
    s.y_faces = read_faces(r, "/grid/z_faces");
    s.nx = static_cast<int>(s.x_faces.size()) - 1;
    s.ny = static_cast<int>(s.y_faces.size()) - 1;
    field_dims = {static_cast<hsize_t>(s.ny), static_cast<hsize_t>(s.nx)};
  } else if (r.exists("/grid/faces")) {
    s.x_faces = read_faces(r, "/grid/faces");
    s.nx = static_cast<int>(s.x_faces.size()) - 1;
    field_dims = {static_cast<hsize_t>(s.nx)};
  } else {
    r.fail("has no grid (/grid/faces, or /grid/r_faces and /grid/z_faces)");
  }
  const std::string grid_text = s.ny == 0 ? fmt::format("({}) from /grid/faces", s.nx)
                                          : fmt::format("(nz, nr) = ({}, {}) from /grid/z_faces and /grid/r_faces",
                                                        s.ny, s.nx);
  const auto n = static_cast<std::size_t>(s.cells());

  // The snapshots: /series/time (nt) with /series/w and /series/g of shape (nt, field shape).
  std::vector<double> times;
  const bool has_times = r.exists("/series/time");
  if (has_times) {
    const std::vector<hsize_t> d = r.shape("/series/time");
    if (d.size() != 1) r.fail("/series/time has shape " + dims_text(d) + ", expected (nt)");
    times = r.read("/series/time", d[0]);
  }
  const bool has_snapshots = has_times && r.exists("/series/w") && r.exists("/series/g");
  if (has_snapshots) s.snapshots = static_cast<int>(times.size());

  if (which.kind == StateSelector::Kind::final_fields) {
    for (const char* name : {"/fields/w", "/fields/g"}) {
      const std::vector<hsize_t> d = r.shape(name);
      if (d != field_dims)
        r.fail(fmt::format("{} has shape {}, expected the grid {}", name, dims_text(d), grid_text));
    }
    take_fields(r, "/fields", r.read("/fields/w", n), r.read("/fields/g", n), s.nx, s);
    if (const auto t = r.double_attr("t_final")) s.time = *t;
    else if (s.mode != "steady" && !times.empty()) s.time = times.back();
    // where a transient stood (a checkpoint's stage; the travel of its driving wall)
    s.wall_travel = r.double_attr("wall_travel");
    s.stage_start = r.double_attr("stage_start");
    if (const auto k = r.double_attr("stage")) s.stage = static_cast<long>(*k);
    s.snapshot = -1;
    s.description = s.mode == "steady" ? fmt::format("'{}': the final fields (a steady result)", path)
                                       : fmt::format("'{}': the final fields (t = {:.6g} s)", path, s.time);
    return s;
  }

  if (!has_snapshots) {
    if (!has_times)
      r.fail(fmt::format("has no snapshots (no /series): {} holds only the final fields",
                         s.mode.empty() ? "the result" : "a result of mode " + s.mode));
    r.fail("has no field snapshots (/series/w, /series/g; written by transient runs with output.snapshots = true)");
  }
  std::vector<hsize_t> series_dims{static_cast<hsize_t>(times.size())};
  series_dims.insert(series_dims.end(), field_dims.begin(), field_dims.end());
  for (const char* name : {"/series/w", "/series/g"}) {
    const std::vector<hsize_t> d = r.shape(name);
    if (d != series_dims)
      r.fail(fmt::format("{} has shape {}, expected {}: nt = {} from /series/time and the grid {}", name, dims_text(d),
                         dims_text(series_dims), times.size(), grid_text));
  }
  const long nt = static_cast<long>(times.size());
  if (nt == 0) r.fail("has no snapshots (/series/time is empty)");
  long k = 0;
  std::string how;
  if (which.kind == StateSelector::Kind::index) {
    k = which.index < 0 ? nt + which.index : which.index;
    if (k < 0 || k >= nt)
      r.fail(fmt::format("snapshot index {} is out of range: the file has {} snapshots (0 .. {}, or -1 .. -{} from "
                         "the end)",
                         which.index, nt, nt - 1, nt));
  } else {
    if (!std::isfinite(which.time)) r.fail(fmt::format("the requested time {} is not finite", which.time));
    for (long q = 0; q < nt; ++q) {
      if (!std::isfinite(times[q])) r.fail(fmt::format("/series/time[{}] is not finite", q));
      if (std::abs(times[q] - which.time) < std::abs(times[k] - which.time)) k = q;
    }
    how = fmt::format(", the nearest to the requested t = {:.6g} s", which.time);
  }
  const std::string where = fmt::format("/series snapshot {}", k);
  take_fields(r, where, r.read_row("/series/w", series_dims, k), r.read_row("/series/g", series_dims, k), s.nx, s);
  s.time = times[k];
  s.snapshot = static_cast<int>(k);
  s.description = fmt::format("'{}': snapshot {} of {} (t = {:.6g} s{})", path, k, nt, s.time, how);
  return s;
}

}  // namespace

StoredState read_state(const std::string& path, const StateSelector& which) {
  std::error_code ec;
  const std::string file = fs::is_directory(path, ec) ? result_file_in(path) : path;
  const std::lock_guard<std::mutex> lock(hdf5_mutex());
  const SilenceHdf5Errors silence;
  return read_file(file, which);
}

RemappedState remap_state(const StoredState& s, const CellFaces& target, Geometry geometry, RemapEnds ends) {
  const auto fail = [&](const std::string& what) {
    throw InputError(fmt::format("cannot start from the state of '{}': {}", s.path, what));
  };
  if (!s.geometry.empty() && s.geometry != to_string(geometry))
    fail(fmt::format("the result is {}, the case {}", s.geometry, to_string(geometry)));
  if ((s.ny == 0) != target.one_dimensional())
    fail(fmt::format("the result is {}, the case {}", s.ny == 0 ? "1D" : "2D", target.one_dimensional() ? "1D" : "2D"));
  const bool two_d = s.ny != 0;
  std::pair<std::string, std::string> names{two_d ? "r" : (s.coordinate.empty() ? "x" : s.coordinate), "z"};
  try {
    const ConservativeRemap map(s.faces(), target, geometry, ends, names);
    return {map.apply(s.w), map.apply(s.ln_g)};
  } catch (const InputError& e) {
    fail(e.what());
  }
  return {};
}

}  // namespace ngf
