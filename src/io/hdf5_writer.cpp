// Writes a run's result file in the HDF5 schema of docs/output.md (HDF5 C API), and text files,
// atomically: everything goes to `path + ".partial"`, renamed to `path` only when complete.
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/io/state_reader.hpp"
#include "hdf5_common.hpp"

#include <hdf5.h>

#include <mutex>

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace ngf {

namespace {

namespace fs = std::filesystem;
using namespace io_detail;

// Raises the error of a failed HDF5 call: names the file and the object.
[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("cannot write HDF5 file '" + path + "': " + what + hdf5_detail());
}

// Closes `h` and raises the error of a failed close, naming the file and the object.
template <class H>
void close_checked(H& h, const std::string& path, const std::string& what) {
  if (!h.close()) fail(path, "cannot close " + what);
}

// Writes the objects of one file; every message names the final path.
class Writer {
 public:
  explicit Writer(std::string path) : path_(std::move(path)) {}
  const std::string& path() const { return path_; }

  File create_file(const std::string& file_name) const {
    PropList fapl(H5Pcreate(H5P_FILE_ACCESS));
    if (!fapl.valid()) fail(path_, "cannot create a file access property list");
    // Closing the file closes anything still open in it, so the file is complete when closed.
    if (H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG) < 0)
      fail(path_, "cannot set the file close degree");
    File file(H5Fcreate(file_name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()));
    if (!file.valid()) fail(path_, "cannot create the file '" + file_name + "'");
    close_checked(fapl, path_, "the file access property list");
    return file;
  }

  // A group that keeps its members in creation order (the order the caller gave).
  Group create_group(hid_t parent, const std::string& name) const {
    PropList gcpl(H5Pcreate(H5P_GROUP_CREATE));
    if (!gcpl.valid()) fail(path_, "cannot create a group creation property list for /" + name);
    if (H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED) < 0)
      fail(path_, "cannot set link creation order for group /" + name);
    Group g(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT));
    if (!g.valid()) fail(path_, "cannot create group /" + name);
    close_checked(gcpl, path_, "the group creation property list of /" + name);
    return g;
  }

  // Fixed-length, null-terminated UTF-8 string type of `size` bytes (at least 1).
  Datatype string_type(std::size_t size, const std::string& what) const {
    Datatype t(H5Tcopy(H5T_C_S1));
    if (!t.valid()) fail(path_, "cannot create the string type of " + what);
    if (H5Tset_size(t.get(), size == H5T_VARIABLE ? size : std::max<std::size_t>(size, 1)) < 0 ||
        H5Tset_strpad(t.get(), H5T_STR_NULLTERM) < 0 || H5Tset_cset(t.get(), H5T_CSET_UTF8) < 0)
      fail(path_, "cannot set up the string type of " + what);
    return t;
  }

  // `obj_name` is the path of the object carrying the attribute ("/" for the root).
  void string_attr(hid_t obj, const std::string& obj_name, const std::string& name,
                   const std::string& value) const {
    const std::string what = "attribute '" + name + "' of " + obj_name;
    // Variable-length UTF-8: h5py reads it as str, not bytes.
    Datatype type = string_type(H5T_VARIABLE, what);
    const char* ptr = value.c_str();
    write_attr(obj, what, name, type.get(), type.get(), &ptr);
    close_checked(type, path_, "the string type of " + what);
  }

  void double_attr(hid_t obj, const std::string& obj_name, const std::string& name,
                   double value) const {
    write_attr(obj, "attribute '" + name + "' of " + obj_name, name, H5T_IEEE_F64LE,
               H5T_NATIVE_DOUBLE, &value);
  }

  void long_attr(hid_t obj, const std::string& obj_name, const std::string& name,
                 long value) const {
    // Stored as a 64-bit little-endian integer, read back from memory as a native long.
    write_attr(obj, "attribute '" + name + "' of " + obj_name, name, H5T_STD_I64LE, H5T_NATIVE_LONG,
               &value);
  }

  // A dataset of doubles with shape `dims` (row-major data) and a string attribute `unit`.
  void double_dataset(hid_t group, const std::string& group_name, const std::string& name,
                      const std::vector<hsize_t>& dims, const double* data,
                      const std::string& unit) const {
    const std::string ds_name = group_name + "/" + name;
    const std::string what = "dataset " + ds_name;
    Space space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
    if (!space.valid()) fail(path_, "cannot create the dataspace of " + what);
    Dataset ds(H5Dcreate2(group, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT,
                          H5P_DEFAULT, H5P_DEFAULT));
    if (!ds.valid()) fail(path_, "cannot create " + what);
    hsize_t count = 1;
    for (hsize_t d : dims) count *= d;
    if (count > 0 && H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
      fail(path_, "cannot write " + what);
    string_attr(ds.get(), ds_name, "unit", unit);
    close_checked(ds, path_, what);
    close_checked(space, path_, "the dataspace of " + what);
  }

  // A scalar dataset holding `text` as one variable-length string.
  void string_dataset(hid_t loc, const std::string& name, const std::string& text) const {
    const std::string what = "dataset /" + name;
    Datatype type = string_type(H5T_VARIABLE, what);
    const char* ptr = text.c_str();
    Space space(H5Screate(H5S_SCALAR));
    if (!space.valid()) fail(path_, "cannot create the dataspace of " + what);
    Dataset ds(H5Dcreate2(loc, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT,
                          H5P_DEFAULT));
    if (!ds.valid()) fail(path_, "cannot create " + what);
    if (H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &ptr) < 0)
      fail(path_, "cannot write " + what);
    close_checked(ds, path_, what);
    close_checked(space, path_, "the dataspace of " + what);
    close_checked(type, path_, "the string type of " + what);
  }

 private:
  void write_attr(hid_t obj, const std::string& what, const std::string& name, hid_t file_type,
                  hid_t mem_type, const void* buf) const {
    Space space(H5Screate(H5S_SCALAR));
    if (!space.valid()) fail(path_, "cannot create the dataspace of " + what);
    Attribute attr(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT));
    if (!attr.valid()) fail(path_, "cannot create " + what);
    if (H5Awrite(attr.get(), mem_type, buf) < 0) fail(path_, "cannot write " + what);
    close_checked(attr, path_, what);
    close_checked(space, path_, "the dataspace of " + what);
  }

  std::string path_;
};

// Checks the data before anything is created, so bad input leaves no file behind.
void validate(const std::string& path, const ResultData& d) {
  auto bad = [&](const std::string& msg) {
    throw std::runtime_error("cannot write HDF5 file '" + path + "': " + msg);
  };
  auto check_names = [&](const std::vector<ResultData::Field>& fs, const std::string& group) {
    for (const auto& f : fs)
      if (f.name.empty() || f.name.find('/') != std::string::npos || f.name == "." ||
          (group == "/series" && f.name == "time"))
        bad("invalid dataset name '" + f.name + "' in " + group);
  };
  if (!d.field_shape.empty()) {
    std::size_t cells = 1;
    for (std::size_t k : d.field_shape) cells *= k;
    for (const auto* group : {&d.fields, &d.local})
      for (const auto& f : *group)
        if (f.values.size() != cells) bad("field " + f.name + " does not match field_shape");
    for (const auto& f : d.series_fields)
      if (d.times.empty() || f.values.size() != cells * d.times.size())
        bad("series field " + f.name + " does not match nt x field_shape");
  }
  check_names(d.fields, "/fields");
  check_names(d.local, "/local");
  check_names(d.stages, "/stages");
  for (const auto& f : d.stages)
    if (f.values.size() != d.stages.front().values.size()) bad("/stages/" + f.name + " differs in length from the others");
  check_names(d.series_scalars, "/series");
  check_names(d.series_fields, "/series");

  const std::size_t nt = d.times.size();
  if (nt == 0) {
    if (!d.series_scalars.empty() || !d.series_fields.empty())
      bad("series data given without output times (/series/time would be empty)");
    return;
  }
  for (const auto& s : d.series_scalars)
    if (s.values.size() != nt)
      bad("series /series/" + s.name + " has " + std::to_string(s.values.size()) +
          " values, expected nt = " + std::to_string(nt));
  for (const auto& s : d.series_fields)
    if (s.values.size() % nt != 0)
      bad("series field /series/" + s.name + " has " + std::to_string(s.values.size()) +
          " values, not a multiple of nt = " + std::to_string(nt));
}

void write_contents(const Writer& w, hid_t file, const ResultData& d) {
  for (const auto& [name, value] : d.string_attrs) w.string_attr(file, "/", name, value);
  for (const auto& [name, value] : d.double_attrs) w.double_attr(file, "/", name, value);
  for (const auto& [name, value] : d.int_attrs) w.long_attr(file, "/", name, value);

  const auto vec = [](const std::vector<double>& v) {
    return std::vector<hsize_t>{static_cast<hsize_t>(v.size())};
  };
  {
    Group g = w.create_group(file, "grid");
    if (!d.centres.empty()) w.double_dataset(g.get(), "/grid", "centres", vec(d.centres), d.centres.data(), "m");
    if (!d.faces.empty()) w.double_dataset(g.get(), "/grid", "faces", vec(d.faces), d.faces.data(), "m");
    for (const auto& f : d.grid) w.double_dataset(g.get(), "/grid", f.name, vec(f.values), f.values.data(), f.unit);
    close_checked(g, w.path(), "group /grid");
  }
  std::vector<hsize_t> shape(d.field_shape.begin(), d.field_shape.end());
  const auto field_dims = [&](const std::vector<double>& v) { return shape.empty() ? vec(v) : shape; };
  const auto field_group = [&](const std::string& name, const std::vector<ResultData::Field>& fs) {
    Group g = w.create_group(file, name);
    for (const auto& f : fs)
      w.double_dataset(g.get(), "/" + name, f.name, field_dims(f.values), f.values.data(), f.unit);
    close_checked(g, w.path(), "group /" + name);
  };
  field_group("fields", d.fields);
  if (!d.local.empty()) field_group("local", d.local);
  if (!d.stages.empty()) {
    Group g = w.create_group(file, "stages");
    for (const auto& f : d.stages) w.double_dataset(g.get(), "/stages", f.name, vec(f.values), f.values.data(), f.unit);
    close_checked(g, w.path(), "group /stages");
  }

  if (!d.times.empty()) {
    const hsize_t nt = d.times.size();
    Group g = w.create_group(file, "series");
    w.double_dataset(g.get(), "/series", "time", vec(d.times), d.times.data(), "s");
    for (const auto& s : d.series_scalars)
      w.double_dataset(g.get(), "/series", s.name, vec(s.values), s.values.data(), s.unit);
    for (const auto& s : d.series_fields) {
      std::vector<hsize_t> dims{nt, static_cast<hsize_t>(s.values.size()) / nt};
      if (!shape.empty()) {
        dims.resize(1);
        dims.insert(dims.end(), shape.begin(), shape.end());
      }
      w.double_dataset(g.get(), "/series", s.name, dims, s.values.data(), s.unit);
    }
    close_checked(g, w.path(), "group /series");
  }

  w.string_dataset(file, "case", d.case_text);

  Group stats = w.create_group(file, "stats");
  for (const auto& [name, value] : d.stats) w.double_attr(stats.get(), "/stats", name, value);
  close_checked(stats, w.path(), "group /stats");
}

void remove_quietly(const std::string& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

void rename_into_place(const std::string& from, const std::string& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) throw std::runtime_error("cannot rename '" + from + "' to '" + to + "': " + ec.message());
}

}  // namespace

void write_hdf5(const std::string& path, const ResultData& data) {
  // Debian's serial HDF5 is not thread-safe; series members write from several threads.
  // one lock with the reader (io/state_reader.hpp): the library is not thread-safe
  const std::lock_guard<std::mutex> lock(hdf5_mutex());
  validate(path, data);
  const std::string partial = path + ".partial";
  SilenceHdf5Errors silence;
  try {
    const Writer w(path);
    File file = w.create_file(partial);
    write_contents(w, file.get(), data);
    close_checked(file, path, "the file '" + partial + "'");
    rename_into_place(partial, path);
  } catch (...) {
    remove_quietly(partial);
    throw;
  }
}

void write_text_atomic(const std::string& path, const std::string& text) {
  const std::string partial = path + ".partial";
  try {
    {
      std::ofstream out(partial, std::ios::binary | std::ios::trunc);
      if (!out) throw std::runtime_error("cannot create '" + partial + "' (for '" + path + "')");
      out.write(text.data(), static_cast<std::streamsize>(text.size()));
      out.flush();
      if (!out) throw std::runtime_error("cannot write '" + partial + "' (for '" + path + "')");
      out.close();
      if (out.fail())
        throw std::runtime_error("cannot close '" + partial + "' (for '" + path + "')");
    }
    rename_into_place(partial, path);
  } catch (...) {
    remove_quietly(partial);
    throw;
  }
}

}  // namespace ngf
