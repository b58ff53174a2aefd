// The files of a run's result, and the record a failed run leaves (see simulation.hpp).
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fmt/core.h>
#include <thread>

#include "ngf/errors.hpp"
#include "ngf/io/result_dir.hpp"
#include "ngf/io/xdmf.hpp"
#include "ngf/sim/simulation.hpp"

namespace ngf {

namespace {

namespace fs = std::filesystem;

// Test hook: NGF_TEST_SLOW_OUTPUT_MS = N makes the writer sleep N ms before each file of a
// result, so that a test can kill a run at any instant of its output stage
// (tests/check_output_transaction.py). Not meant for any other use.
void slow_output_hook() {
  static const long ms = [] {
    const char* v = std::getenv("NGF_TEST_SLOW_OUTPUT_MS");
    return v ? std::strtol(v, nullptr, 10) : 0L;
  }();
  if (ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(ms));
}

std::string with_run_id(const std::string& resolved_case, const std::string& run_id) {
  return fmt::format("# run_id = {} (the run that wrote this file; also in summary.json and the HDF5 file)\n{}", run_id,
                     resolved_case);
}

void write_xdmf_beside(const ResultData& d, const std::string& name, const std::string& base) {
  XdmfGrid2D x;
  x.h5_file = name + ".h5";
  if (d.field_shape.empty()) {  // 1D: a column one cell wide
    const auto c = d.string_attrs.find("coordinate");
    set_column(x, d.faces, c != d.string_attrs.end() ? c->second : "x");
  } else {
    for (const auto& f : d.grid) {
      if (f.name == "r_faces") x.x_faces = f.values;
      if (f.name == "z_faces") x.y_faces = f.values;
    }
  }
  for (const auto& f : d.fields) x.cell_fields.push_back("/fields/" + f.name);
  for (const auto& f : d.series_fields) x.series_fields.push_back("/series/" + f.name);
  if (!x.series_fields.empty()) x.times = d.times;
  write_xdmf(base + ".xdmf", x);
}

}  // namespace

void write_result(RunResult& r, const std::string& name, const std::string& dir, const std::string& run_id) {
  const std::string id = run_id.empty() ? new_run_id() : run_id;
  if (r.resolved_case.rfind("# run_id = ", 0) != 0) r.resolved_case = with_run_id(r.resolved_case, id);
  r.data.case_text = r.resolved_case;
  r.data.string_attrs["run_id"] = id;
  r.summary["run_id"] = id;
  // An output that cannot be written is a problem of the given directory: an input error.
  try {
    fs::create_directories(dir);
    const std::string base = (fs::path(dir) / name).string();
    slow_output_hook();
    write_text_atomic(base + ".resolved.toml", r.resolved_case);
    slow_output_hook();
    write_hdf5(base + ".h5", r.data);
    if (!r.data.field_shape.empty() || !r.data.faces.empty()) {  // an XDMF file beside it for ParaView
      slow_output_hook();
      write_xdmf_beside(r.data, name, base);
    }
    slow_output_hook();
    write_text_atomic((fs::path(dir) / "summary.json").string(), r.summary.dump(2) + "\n");
  } catch (const std::exception& e) {
    throw InputError(fmt::format("cannot write the results to '{}': {}", dir, e.what()));
  }
}

RunResult run_and_write(const CaseConfig& c, const std::string& dir, bool progress, const std::string& run_id,
                        const std::string& checkpoint) {
  const std::string id = run_id.empty() ? new_run_id() : run_id;
  Simulation sim(c);
  sim.report_progress(progress);
  if (!checkpoint.empty()) sim.set_checkpoint_path(checkpoint);
  RunResult r;
  try {
    r = sim.run();
  } catch (...) {
    try {  // the failure record keeps the resolved case
      fs::create_directories(dir);
      write_text_atomic((fs::path(dir) / (c.name + ".resolved.toml")).string(), with_run_id(sim.resolved_case(), id));
    } catch (...) {
    }
    throw;
  }
  write_result(r, c.name, dir, id);
  return r;
}

std::vector<std::string> result_file_names(const std::string& name) {
  std::vector<std::string> names;
  for (const std::string& f : {name + ".resolved.toml", name + ".h5", name + ".xdmf", std::string("summary.json"),
                              std::string("error.json")}) {
    names.push_back(f);
    names.push_back(f + ".partial");
  }
  return names;
}

void record_run_failure(const std::string& dir, const std::string& name, const std::string& kind,
                        const std::string& message) {
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!name.empty())
    for (const char* ext : {".h5", ".xdmf"}) fs::remove(fs::path(dir) / (name + ext), ec);
  fs::remove(fs::path(dir) / "summary.json", ec);
  const nlohmann::json j = {{"case", name}, {"error", kind}, {"message", message}};
  try {
    write_text_atomic((fs::path(dir) / "error.json").string(), j.dump(2) + "\n");
  } catch (...) {
  }
}

std::string record_run_failure(ResultDirectory& out, const std::string& name, const std::string& kind,
                               const std::string& message) {
  const std::string resolved = name + ".resolved.toml";
  out.discard_staged({resolved});
  const nlohmann::json j = {{"case", name}, {"error", kind}, {"message", message}, {"run_id", out.run_id()}};
  write_text_atomic((fs::path(out.staging()) / "error.json").string(), j.dump(2) + "\n");
  out.commit();
  return (fs::path(out.target()) / "error.json").string();
}

}  // namespace ngf
