// The files of a run's result, and the record a failed run leaves (see simulation.hpp).
#include <filesystem>
#include <fmt/core.h>

#include "ngf/errors.hpp"
#include "ngf/io/xdmf.hpp"
#include "ngf/sim/simulation.hpp"

namespace ngf {

void write_result(const RunResult& r, const std::string& name, const std::string& dir) {
  namespace fs = std::filesystem;
  // An output that cannot be written is a problem of the given directory: an input error.
  try {
    fs::create_directories(dir);
    const std::string base = (fs::path(dir) / name).string();
    write_text_atomic(base + ".resolved.toml", r.resolved_case);
    write_hdf5(base + ".h5", r.data);
    if (!r.data.field_shape.empty()) {  // 2D: an XDMF file beside it for ParaView
      XdmfGrid2D x;
      x.h5_file = name + ".h5";
      for (const auto& f : r.data.grid) {
        if (f.name == "r_faces") x.x_faces = f.values;
        if (f.name == "z_faces") x.y_faces = f.values;
      }
      for (const auto& f : r.data.fields) x.cell_fields.push_back("/fields/" + f.name);
      for (const auto& f : r.data.series_fields) x.series_fields.push_back("/series/" + f.name);
      if (!x.series_fields.empty()) x.times = r.data.times;
      write_xdmf(base + ".xdmf", x);
    }
    write_text_atomic((fs::path(dir) / "summary.json").string(), r.summary.dump(2) + "\n");
  } catch (const std::exception& e) {
    throw InputError(fmt::format("cannot write the results to '{}': {}", dir, e.what()));
  }
}

RunResult run_and_write(const CaseConfig& c, const std::string& dir, bool progress) {
  Simulation sim(c);
  sim.report_progress(progress);
  RunResult r = sim.run();
  write_result(r, c.name, dir);
  return r;
}

void record_run_failure(const std::string& dir, const std::string& name, const std::string& kind,
                        const std::string& message) {
  namespace fs = std::filesystem;
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!name.empty())
    for (const char* ext : {".h5", ".xdmf", ".resolved.toml"}) fs::remove(fs::path(dir) / (name + ext), ec);
  for (const char* f : {"summary.json", "series.csv", "series.json"}) fs::remove(fs::path(dir) / f, ec);
  const nlohmann::json j = {{"case", name}, {"error", kind}, {"message", message}};
  try {
    write_text_atomic((fs::path(dir) / "error.json").string(), j.dump(2) + "\n");
  } catch (...) {
  }
}

}  // namespace ngf
