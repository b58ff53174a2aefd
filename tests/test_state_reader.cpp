// Tests of reading a state back from a result file: files written by the project's own writer
// (ResultData) and by real runs, read back as the final fields, a snapshot by index and by time;
// every bad file or request is an InputError naming the file; the state carried to another grid.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "ngf/errors.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/io/state_reader.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/sim/simulation.hpp"

namespace fs = std::filesystem;
using namespace ngf;

namespace {

class StateReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("ngf_test_state_reader_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// A 1D transient result of n cells on [0.01, 0.05] with nt snapshots: w = c + 10 k (snapshot k;
// the final fields k = nt), g = 2^-(c + k).
ResultData result_1d(int n = 5, int nt = 4) {
  ResultData d;
  d.string_attrs = {{"scene", "annular"}, {"geometry", "axisymmetric"}, {"coordinate", "r"}, {"mode", "transient"},
                    {"state", "transient"}};
  for (int k = 0; k <= n; ++k) d.faces.push_back(0.01 + 0.04 * k / n);
  for (int c = 0; c < n; ++c) d.centres.push_back(0.5 * (d.faces[c] + d.faces[c + 1]));
  const auto w = [](int c, int k) { return c + 10.0 * k; };
  const auto g = [](int c, int k) { return std::ldexp(1.0, -(c + k)); };
  std::vector<double> fw, fg, sw, sg;
  for (int c = 0; c < n; ++c) {
    fw.push_back(w(c, nt));
    fg.push_back(g(c, nt));
  }
  for (int k = 0; k < nt; ++k)
    for (int c = 0; c < n; ++c) {
      sw.push_back(w(c, k));
      sg.push_back(g(c, k));
    }
  d.fields = {{"w", "rad/s", fw}, {"g", "1/s", fg}};
  for (int k = 0; k < nt; ++k) d.times.push_back(k == 0 ? 0.0 : std::pow(10.0, k - 2));  // 0, 0.1, 1, 10
  d.series_scalars = {{"max_g", "1/s", std::vector<double>(nt, 1.0)}};
  d.series_fields = {{"w", "rad/s", sw}, {"g", "1/s", sg}};
  d.case_text = "# test\n";
  return d;
}

// A steady 2D result (nz, nr) = (3, 4): w = i + 100 j, g = 1 + i + 10 j at cell i + nr j.
ResultData result_2d() {
  ResultData d;
  d.string_attrs = {{"scene", "split_bottom"}, {"geometry", "axisymmetric"}, {"coordinate", "r,z"}, {"mode", "steady"}};
  const int nr = 4, nz = 3;
  std::vector<double> rf, zf, w, g;
  for (int i = 0; i <= nr; ++i) rf.push_back(0.02 * i);
  for (int j = 0; j <= nz; ++j) zf.push_back(0.01 * j);
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nr; ++i) {
      w.push_back(i + 100.0 * j);
      g.push_back(1.0 + i + 10.0 * j);
    }
  d.grid = {{"r_faces", "m", rf}, {"z_faces", "m", zf}};
  d.field_shape = {static_cast<std::size_t>(nz), static_cast<std::size_t>(nr)};
  d.fields = {{"w", "rad/s", w}, {"g", "1/s", g}};
  d.case_text = "# test\n";
  return d;
}

// The message of the InputError that `f` throws ("" if it throws none).
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_F(StateReaderTest, FinalFieldsOfA1DResult) {
  const ResultData d = result_1d();
  const std::string p = file("a.h5");
  write_hdf5(p, d);
  const StoredState s = read_state(p);
  EXPECT_EQ(s.path, p);
  EXPECT_EQ(s.scene, "annular");
  EXPECT_EQ(s.geometry, "axisymmetric");
  EXPECT_EQ(s.mode, "transient");
  EXPECT_EQ(s.nx, 5);
  EXPECT_EQ(s.ny, 0);
  EXPECT_EQ(s.x_faces, d.faces);
  EXPECT_TRUE(s.y_faces.empty());
  EXPECT_EQ(s.w, d.fields[0].values);
  ASSERT_EQ(s.ln_g.size(), 5u);
  for (int c = 0; c < 5; ++c) EXPECT_NEAR(s.ln_g[c], std::log(d.fields[1].values[c]), 1e-15);
  EXPECT_EQ(s.snapshot, -1);
  EXPECT_EQ(s.snapshots, 4);
  EXPECT_EQ(s.time, 10.0);  // no t_final attribute: the last output time of a transient
  EXPECT_NE(s.description.find("final fields"), std::string::npos) << s.description;
  EXPECT_NE(s.description.find(p), std::string::npos) << s.description;
}

TEST_F(StateReaderTest, TheTimeOfTheFinalFields) {
  ResultData d = result_1d();
  d.double_attrs["t_final"] = 12.5;
  write_hdf5(file("t.h5"), d);
  EXPECT_EQ(read_state(file("t.h5")).time, 12.5);  // the attribute, when the file has one
  d = result_2d();
  write_hdf5(file("s.h5"), d);
  EXPECT_EQ(read_state(file("s.h5")).time, 0.0);  // steady
}

TEST_F(StateReaderTest, SnapshotsByIndexAndByTime) {
  const std::string p = file("a.h5");
  write_hdf5(p, result_1d());
  for (long k : {0L, 2L, 3L, -1L, -4L}) {
    const StoredState s = read_state(p, StateSelector::snapshot(k));
    const long q = k < 0 ? 4 + k : k;
    EXPECT_EQ(s.snapshot, q);
    EXPECT_EQ(s.time, q == 0 ? 0.0 : std::pow(10.0, q - 2));
    for (int c = 0; c < 5; ++c) {
      EXPECT_EQ(s.w[c], c + 10.0 * q);
      EXPECT_NEAR(s.ln_g[c], -(c + q) * std::log(2.0), 1e-14);
    }
    EXPECT_NE(s.description.find("snapshot " + std::to_string(q) + " of 4"), std::string::npos) << s.description;
  }
  // the nearest output time (0, 0.1, 1, 10); of two equally near, the earlier
  for (auto [t, q] : {std::pair{0.3, 1}, std::pair{0.6, 2}, std::pair{5.5, 2}, std::pair{-5.0, 0}, std::pair{1e9, 3},
                      std::pair{10.0, 3}}) {
    const StoredState s = read_state(p, StateSelector::nearest(t));
    EXPECT_EQ(s.snapshot, q) << "t = " << t;
    EXPECT_EQ(s.w[1], 1 + 10.0 * q);
    EXPECT_NE(s.description.find("nearest"), std::string::npos) << s.description;
  }
}

TEST_F(StateReaderTest, A2DResultIsReadInTheModelsCellOrder) {
  const std::string p = file("s.h5");
  write_hdf5(p, result_2d());
  const StoredState s = read_state(p);
  EXPECT_EQ(s.nx, 4);
  EXPECT_EQ(s.ny, 3);
  EXPECT_EQ(s.x_faces.size(), 5u);
  EXPECT_EQ(s.y_faces.size(), 4u);
  EXPECT_EQ(s.cells(), 12);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(s.w[i + 4 * j], i + 100.0 * j);
      EXPECT_NEAR(s.ln_g[i + 4 * j], std::log(1.0 + i + 10.0 * j), 1e-15);
    }
  // a steady result has no snapshots
  const std::string msg = input_error([&] { read_state(p, StateSelector::snapshot(0)); });
  EXPECT_NE(msg.find(p), std::string::npos) << msg;
  EXPECT_NE(msg.find("no snapshots"), std::string::npos) << msg;
  EXPECT_NE(msg.find("steady"), std::string::npos) << msg;
}

// Real runs: a steady annulus (the final fields are the solver's state vector) and a transient one
// (the last snapshot is the final state; the final fields' time is t_final_s of summary.json), and
// a transient split-bottom cell (snapshots of shape (nt, nz, nr)).
TEST_F(StateReaderTest, ResultsOfRealRuns) {
  {
    Simulation sim(load_case_file("cases/annular.toml", {"grid.n=20"}));
    RunResult r = sim.run();
    write_result(r, "annular", file("steady"));
    const StoredState s = read_state(file("steady"));  // the result directory
    EXPECT_EQ(s.path, file("steady/annular.h5"));
    EXPECT_EQ(s.nx, 20);
    EXPECT_EQ(s.x_faces, r.data.faces);
    for (int c = 0; c < 20; ++c) {
      EXPECT_EQ(s.w[c], r.y[AntiPlaneModel::iw(c)]);
      EXPECT_NEAR(s.ln_g[c], r.y[AntiPlaneModel::iu(c)], 1e-15 * std::max(1.0, std::abs(r.y[AntiPlaneModel::iu(c)])));
    }
    EXPECT_EQ(s.time, 0.0);
  }
  {
    Simulation sim(load_case_file("cases/annular.toml",
                                  {"grid.n=20", "case.mode=\"transient\"", "solver.t_end=2", "solver.n_out=5"}));
    RunResult r = sim.run();
    write_result(r, "annular", file("transient"));
    const StoredState fin = read_state(file("transient/annular.h5"));
    const StoredState last = read_state(file("transient/annular.h5"), StateSelector::snapshot(-1));
    EXPECT_EQ(fin.time, r.summary["t_final_s"].get<double>());
    EXPECT_EQ(last.time, fin.time);
    EXPECT_EQ(last.w, fin.w);
    EXPECT_EQ(last.ln_g, fin.ln_g);
    EXPECT_EQ(fin.snapshots, static_cast<int>(r.data.times.size()));
    const StoredState first = read_state(file("transient/annular.h5"), StateSelector::nearest(0.0));
    EXPECT_EQ(first.snapshot, 0);
    EXPECT_NE(first.ln_g, fin.ln_g);
  }
  {
    Simulation sim(load_case_file("cases/split_bottom.toml", {"grid.nr=12", "grid.nz=6", "case.mode=\"transient\"",
                                                               "solver.t_end=0.5", "solver.n_out=3"}));
    RunResult r = sim.run();
    write_result(r, "split_bottom", file("split"));
    const StoredState s = read_state(file("split"), StateSelector::snapshot(-1));
    EXPECT_EQ(s.nx, 12);
    EXPECT_EQ(s.ny, 6);
    const StoredState fin = read_state(file("split"));
    for (int c = 0; c < 72; ++c) {
      EXPECT_EQ(fin.w[c], r.y[AntiPlaneModel::iw(c)]);
      EXPECT_NEAR(fin.ln_g[c], r.y[AntiPlaneModel::iu(c)], 1e-15 * std::max(1.0, std::abs(r.y[AntiPlaneModel::iu(c)])));
    }
    EXPECT_EQ(s.w, fin.w);
    EXPECT_EQ(s.ln_g, fin.ln_g);
  }
}

// Every failure names the file and what is wrong.
TEST_F(StateReaderTest, BadFilesAndRequestsAreInputErrors) {
  const auto expect = [](const std::string& msg, const std::string& path, const std::string& what) {
    EXPECT_NE(msg.find("'" + path + "'"), std::string::npos) << "message: " << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << "message: " << msg << "\nexpected: " << what;
  };
  const std::string missing = file("missing.h5");
  expect(input_error([&] { read_state(missing); }), missing, "no such file");

  const std::string text = file("text.h5");
  std::ofstream(text) << "not hdf5\n";
  expect(input_error([&] { read_state(text); }), text, "not an HDF5 file");

  ResultData d = result_1d();
  d.fields = {{"mode", "1", std::vector<double>(5, 1.0)}};  // e.g. onset.h5
  const std::string other = file("other.h5");
  write_hdf5(other, d);
  expect(input_error([&] { read_state(other); }), other, "not an ngf result");

  const std::string good = file("good.h5");
  write_hdf5(good, result_1d());
  expect(input_error([&] { read_state(good, StateSelector::snapshot(4)); }), good, "has 4 snapshots");
  expect(input_error([&] { read_state(good, StateSelector::snapshot(-5)); }), good, "has 4 snapshots");
  expect(input_error([&] { read_state(good, StateSelector::nearest(NAN)); }), good, "not finite");

  d = result_1d();
  d.series_fields.clear();  // output.snapshots = false
  const std::string nosnap = file("nosnap.h5");
  write_hdf5(nosnap, d);
  expect(input_error([&] { read_state(nosnap, StateSelector::snapshot(0)); }), nosnap, "no field snapshots");
  EXPECT_EQ(read_state(nosnap).w.size(), 5u);  // the final fields are there

  for (double bad : {0.0, -1.0, double(NAN), double(INFINITY)}) {
    d = result_1d();
    d.fields[1].values[2] = bad;
    const std::string p = file("badg.h5");
    write_hdf5(p, d);
    expect(input_error([&] { read_state(p); }), p, "finite and positive");
    expect(input_error([&] { read_state(p); }), p, "cell 2");
    EXPECT_NO_THROW(read_state(p, StateSelector::snapshot(1)));
    d.series_fields[1].values[5 * 1 + 3] = bad;  // snapshot 1, cell 3
    write_hdf5(p, d);
    expect(input_error([&] { read_state(p, StateSelector::snapshot(1)); }), p, "cell 3 of /series snapshot 1");
  }
  d = result_1d();
  d.fields[0].values[0] = NAN;
  const std::string badw = file("badw.h5");
  write_hdf5(badw, d);
  expect(input_error([&] { read_state(badw); }), badw, "w is not finite");

  // sizes that do not match the grid
  d = result_1d();
  d.faces.push_back(0.06);
  const std::string faces = file("faces.h5");
  write_hdf5(faces, d);
  expect(input_error([&] { read_state(faces); }), faces, "/fields/w has shape (5), expected the grid (6)");
  expect(input_error([&] { read_state(faces, StateSelector::snapshot(0)); }), faces, "/series/w has shape (4, 5)");
  d = result_1d();
  d.faces[3] = d.faces[2];
  const std::string flat = file("flat.h5");
  write_hdf5(flat, d);
  expect(input_error([&] { read_state(flat); }), flat, "strictly increasing");
  d = result_2d();
  d.grid[1].values.push_back(0.04);  // 4 rows of z cells for fields of 3
  const std::string two = file("two.h5");
  write_hdf5(two, d);
  expect(input_error([&] { read_state(two); }), two, "/fields/w has shape (3, 4), expected the grid (nz, nr) = (4, 4)");
  d = result_1d();
  d.faces.clear();
  const std::string nogrid = file("nogrid.h5");
  write_hdf5(nogrid, d);
  expect(input_error([&] { read_state(nogrid); }), nogrid, "has no grid");

  // a directory without a result
  const std::string empty = file("emptydir");
  fs::create_directories(empty);
  std::ofstream(empty + "/error.json") << "{}\n";
  expect(input_error([&] { read_state(empty); }), empty, "failed run");
}

// Reads from several threads at once (members of a series) are serialised.
TEST_F(StateReaderTest, ReadsFromSeveralThreads) {
  const std::string p = file("a.h5");
  write_hdf5(p, result_1d(200, 20));
  const StoredState ref = read_state(p, StateSelector::snapshot(7));
  std::vector<int> ok(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int k = 0; k < 25; ++k) {
        const StoredState s = read_state(p, StateSelector::snapshot(7));
        ok[t] += s.w == ref.w && s.ln_g == ref.ln_g;
      }
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(ok[t], 25);
}

// The state carried to another grid: the same grid gives the state back; a finer grid keeps the
// totals of w and ln g; another geometry, dimension or domain is refused, naming the file.
TEST_F(StateReaderTest, RemapToAnotherGrid) {
  const std::string p = file("a.h5");
  write_hdf5(p, result_1d(8, 2));
  const StoredState s = read_state(p);
  const RemappedState same = remap_state(s, s.faces(), Geometry::axisymmetric);
  EXPECT_EQ(same.w, s.w);
  EXPECT_EQ(same.ln_g, s.ln_g);

  CellFaces fine;
  for (int k = 0; k <= 29; ++k) fine.x.push_back(0.01 + 0.04 * std::pow(k / 29.0, 1.3));
  const RemappedState r = remap_state(s, fine, Geometry::axisymmetric);
  ASSERT_EQ(r.w.size(), 29u);
  const auto total = [](const std::vector<double>& u, const CellFaces& g) {
    const std::vector<double> v = cell_volumes(g, Geometry::axisymmetric);
    double t = 0.0;
    for (std::size_t c = 0; c < u.size(); ++c) t += u[c] * v[c];
    return t;
  };
  EXPECT_NEAR(total(r.w, fine), total(s.w, s.faces()), 1e-14 * std::abs(total(s.w, s.faces())));
  EXPECT_NEAR(total(r.ln_g, fine), total(s.ln_g, s.faces()), 1e-14 * std::abs(total(s.ln_g, s.faces())));

  const auto expect = [&](const std::string& msg, const std::string& what) {
    EXPECT_NE(msg.find("'" + p + "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  };
  expect(input_error([&] { remap_state(s, fine, Geometry::planar); }), "the result is axisymmetric, the case planar");
  expect(input_error([&] { remap_state(s, CellFaces{fine.x, {0.0, 1.0}}, Geometry::axisymmetric); }),
         "the result is 1D, the case 2D");
  fine.x.back() = 0.06;
  expect(input_error([&] { remap_state(s, fine, Geometry::axisymmetric); }), "spans r in [0.01, 0.05]");
  expect(input_error([&] { remap_state(s, fine, Geometry::axisymmetric); }), "[0.01, 0.06]");
}
