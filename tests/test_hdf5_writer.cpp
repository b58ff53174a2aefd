// Tests of the HDF5 result writer: the file is read back with the HDF5 C API and checked against
// docs/output.md; failures must throw and leave neither the file nor its ".partial" behind.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ngf/io/hdf5_writer.hpp"

namespace fs = std::filesystem;

namespace {

// Closes an hid_t at scope exit.
struct H5Id {
  hid_t id;
  herr_t (*close)(hid_t);
  H5Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  ~H5Id() {
    if (id >= 0) close(id);
  }
};

class Hdf5WriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ngf_test_hdf5_writer_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::vector<double> iota(std::size_t n, double start) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = start + static_cast<double>(i);
  return v;
}

ngf::ResultData sample() {
  ngf::ResultData d;
  d.string_attrs = {{"ngf_version", "0.1.0"}, {"scene", "planar_shear"}, {"w_unit", "m/s"},
                    {"note", "µ-rheology"}, {"empty", ""}};
  d.double_attrs = {{"w_wall", 0.25}, {"mu_s", 0.3819}};
  d.int_attrs = {{"converged", 1}, {"big", 1L << 40}};
  d.centres = {0.125, 0.375, 0.625, 0.875};
  d.faces = {0.0, 0.25, 0.5, 0.75, 1.0};
  d.fields = {{"w", "m/s", {1.0, 2.0, 3.0, 4.0}}, {"g", "1/s", {0.5, 0.25, 0.125, 0.0625}}};
  d.local = {{"w", "m/s", {4.0, 3.0, 2.0, 1.0}}};
  d.times = {0.0, 0.5, 1.0};
  d.series_scalars = {{"max_g", "1/s", {0.1, 0.2, 0.3}}};
  d.series_fields = {{"w", "m/s", iota(12, 100.0)}};
  d.case_text = "[scene]\ntype = \"planar_shear\"\n";
  d.stats = {{"steps", 42.0}, {"wall_time", 1.5}};
  return d;
}

std::string read_string_attr(hid_t obj, const char* name) {
  H5Id attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  EXPECT_GE(attr.id, 0) << name;
  if (attr.id < 0) return {};
  H5Id type(H5Aget_type(attr.id), H5Tclose);
  EXPECT_EQ(H5Tget_class(type.id), H5T_STRING) << name;
  EXPECT_GT(H5Tis_variable_str(type.id), 0) << name;  // variable length: h5py reads str
  EXPECT_EQ(H5Tget_cset(type.id), H5T_CSET_UTF8) << name;
  H5Id space(H5Aget_space(attr.id), H5Sclose);
  EXPECT_EQ(H5Sget_simple_extent_type(space.id), H5S_SCALAR) << name;
  char* ptr = nullptr;
  EXPECT_GE(H5Aread(attr.id, type.id, &ptr), 0) << name;
  std::string out = ptr ? ptr : "";
  H5free_memory(ptr);
  return out;
}

template <class T>
T read_scalar_attr(hid_t obj, const char* name, hid_t mem_type, H5T_class_t cls) {
  T v{};
  H5Id attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  EXPECT_GE(attr.id, 0) << name;
  if (attr.id < 0) return v;
  H5Id type(H5Aget_type(attr.id), H5Tclose);
  EXPECT_EQ(H5Tget_class(type.id), cls) << name;
  H5Id space(H5Aget_space(attr.id), H5Sclose);
  EXPECT_EQ(H5Sget_simple_extent_type(space.id), H5S_SCALAR) << name;
  EXPECT_GE(H5Aread(attr.id, mem_type, &v), 0) << name;
  return v;
}

struct Array {
  std::vector<hsize_t> dims;
  std::vector<double> values;
  std::string unit;
};

Array read_dataset(hid_t file, const char* path) {
  Array a;
  H5Id ds(H5Dopen2(file, path, H5P_DEFAULT), H5Dclose);
  EXPECT_GE(ds.id, 0) << path;
  if (ds.id < 0) return a;
  H5Id space(H5Dget_space(ds.id), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.id);
  EXPECT_GE(rank, 1) << path;
  if (rank < 1) return a;
  a.dims.resize(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.id, a.dims.data(), nullptr);
  a.values.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id)));
  EXPECT_GE(H5Dread(ds.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.values.data()), 0)
      << path;
  a.unit = read_string_attr(ds.id, "unit");
  return a;
}

// Open HDF5 objects (files, groups, datasets, attributes) in the process: 0 after the writer.
ssize_t open_hdf5_objects() { return H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL); }

bool link_exists(hid_t file, const char* path) { return H5Lexists(file, path, H5P_DEFAULT) > 0; }

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_F(Hdf5WriterTest, WritesSchemaAndReadsBack) {
  const ngf::ResultData d = sample();
  const std::string path = (dir_ / "run.h5").string();
  ngf::write_hdf5(path, d);
  EXPECT_EQ(open_hdf5_objects(), 0);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));

  H5Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  ASSERT_GE(file.id, 0);

  // root attributes of the three kinds
  for (const auto& [name, value] : d.string_attrs)
    EXPECT_EQ(read_string_attr(file.id, name.c_str()), value) << name;
  EXPECT_EQ(read_scalar_attr<double>(file.id, "w_wall", H5T_NATIVE_DOUBLE, H5T_FLOAT), 0.25);
  EXPECT_EQ(read_scalar_attr<double>(file.id, "mu_s", H5T_NATIVE_DOUBLE, H5T_FLOAT), 0.3819);
  EXPECT_EQ(read_scalar_attr<long>(file.id, "converged", H5T_NATIVE_LONG, H5T_INTEGER), 1);
  EXPECT_EQ(read_scalar_attr<long>(file.id, "big", H5T_NATIVE_LONG, H5T_INTEGER), 1L << 40);

  // grid
  Array centres = read_dataset(file.id, "/grid/centres");
  EXPECT_EQ(centres.dims, (std::vector<hsize_t>{4}));
  EXPECT_EQ(centres.values, d.centres);
  EXPECT_EQ(centres.unit, "m");
  Array faces = read_dataset(file.id, "/grid/faces");
  EXPECT_EQ(faces.dims, (std::vector<hsize_t>{5}));
  EXPECT_EQ(faces.values, d.faces);

  // fields and local
  for (const auto& f : d.fields) {
    Array a = read_dataset(file.id, ("/fields/" + f.name).c_str());
    EXPECT_EQ(a.dims, (std::vector<hsize_t>{4})) << f.name;
    EXPECT_EQ(a.values, f.values) << f.name;
    EXPECT_EQ(a.unit, f.unit) << f.name;
  }
  Array local = read_dataset(file.id, "/local/w");
  EXPECT_EQ(local.values, d.local[0].values);
  EXPECT_EQ(local.unit, "m/s");

  // series
  Array time = read_dataset(file.id, "/series/time");
  EXPECT_EQ(time.dims, (std::vector<hsize_t>{3}));
  EXPECT_EQ(time.values, d.times);
  EXPECT_EQ(time.unit, "s");
  Array max_g = read_dataset(file.id, "/series/max_g");
  EXPECT_EQ(max_g.dims, (std::vector<hsize_t>{3}));
  EXPECT_EQ(max_g.values, d.series_scalars[0].values);
  EXPECT_EQ(max_g.unit, "1/s");
  Array sw = read_dataset(file.id, "/series/w");
  EXPECT_EQ(sw.dims, (std::vector<hsize_t>{3, 4}));
  EXPECT_EQ(sw.values, d.series_fields[0].values);  // row-major: row k is the snapshot at times[k]
  EXPECT_EQ(sw.unit, "m/s");

  // case text: scalar variable-length string
  {
    H5Id ds(H5Dopen2(file.id, "/case", H5P_DEFAULT), H5Dclose);
    ASSERT_GE(ds.id, 0);
    H5Id type(H5Dget_type(ds.id), H5Tclose);
    EXPECT_EQ(H5Tget_class(type.id), H5T_STRING);
    EXPECT_GT(H5Tis_variable_str(type.id), 0);
    H5Id space(H5Dget_space(ds.id), H5Sclose);
    EXPECT_EQ(H5Sget_simple_extent_type(space.id), H5S_SCALAR);
    char* ptr = nullptr;
    ASSERT_GE(H5Dread(ds.id, type.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, &ptr), 0);
    EXPECT_EQ(std::string(ptr ? ptr : ""), d.case_text);
    H5free_memory(ptr);
  }

  // stats
  {
    H5Id g(H5Gopen2(file.id, "/stats", H5P_DEFAULT), H5Gclose);
    ASSERT_GE(g.id, 0);
    EXPECT_EQ(read_scalar_attr<double>(g.id, "steps", H5T_NATIVE_DOUBLE, H5T_FLOAT), 42.0);
    EXPECT_EQ(read_scalar_attr<double>(g.id, "wall_time", H5T_NATIVE_DOUBLE, H5T_FLOAT), 1.5);
  }
}

TEST_F(Hdf5WriterTest, OptionalGroupsOmittedWhenEmpty) {
  ngf::ResultData d = sample();
  d.local.clear();
  d.times.clear();
  d.series_scalars.clear();
  d.series_fields.clear();
  d.case_text.clear();
  const std::string path = (dir_ / "steady.h5").string();
  ngf::write_hdf5(path, d);
  H5Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  ASSERT_GE(file.id, 0);
  EXPECT_TRUE(link_exists(file.id, "/fields"));
  EXPECT_TRUE(link_exists(file.id, "/case"));
  EXPECT_TRUE(link_exists(file.id, "/stats"));
  EXPECT_FALSE(link_exists(file.id, "/local"));
  EXPECT_FALSE(link_exists(file.id, "/series"));
}

TEST_F(Hdf5WriterTest, NonexistentDirectoryThrowsAndLeavesNoFile) {
  const fs::path path = dir_ / "missing" / "run.h5";
  EXPECT_THROW(ngf::write_hdf5(path.string(), sample()), std::runtime_error);
  EXPECT_EQ(open_hdf5_objects(), 0);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path.string() + ".partial"));
  EXPECT_FALSE(fs::exists(dir_ / "missing"));
}

TEST_F(Hdf5WriterTest, SeriesFieldNotDivisibleByNtThrows) {
  ngf::ResultData d = sample();
  d.series_fields[0].values.push_back(1.0);  // 13 values, nt = 3
  const std::string path = (dir_ / "run.h5").string();
  try {
    ngf::write_hdf5(path, d);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/series/w"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));
  EXPECT_TRUE(fs::is_empty(dir_));
}

TEST_F(Hdf5WriterTest, FailureAfterFileCreatedRemovesPartial) {
  ngf::ResultData d = sample();
  d.fields.push_back(d.fields[0]);  // duplicate /fields/w: HDF5 refuses it mid-write
  const std::string path = (dir_ / "run.h5").string();
  try {
    ngf::write_hdf5(path, d);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("/fields/w"), std::string::npos) << msg;
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
  }
  EXPECT_EQ(open_hdf5_objects(), 0);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));
}

TEST_F(Hdf5WriterTest, FailedWriteKeepsPreviousFile) {
  const std::string path = (dir_ / "run.h5").string();
  ngf::write_hdf5(path, sample());
  ngf::ResultData bad = sample();
  bad.fields.push_back(bad.fields[0]);
  EXPECT_THROW(ngf::write_hdf5(path, bad), std::runtime_error);
  EXPECT_FALSE(fs::exists(path + ".partial"));
  H5Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  ASSERT_GE(file.id, 0);
  EXPECT_EQ(read_dataset(file.id, "/fields/w").values, sample().fields[0].values);
}

TEST_F(Hdf5WriterTest, TextAtomic) {
  const fs::path path = dir_ / "summary.json";
  ngf::write_text_atomic(path.string(), "{\"a\": 1}\n");
  EXPECT_EQ(read_text(path), "{\"a\": 1}\n");
  ngf::write_text_atomic(path.string(), "{}");  // replaces
  EXPECT_EQ(read_text(path), "{}");
  EXPECT_FALSE(fs::exists(path.string() + ".partial"));

  const fs::path missing = dir_ / "missing" / "summary.json";
  EXPECT_THROW(ngf::write_text_atomic(missing.string(), "x"), std::runtime_error);
  EXPECT_FALSE(fs::exists(missing));
  EXPECT_FALSE(fs::exists(missing.string() + ".partial"));
}
