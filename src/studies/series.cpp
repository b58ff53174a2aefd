// Series runs (see include/ngf/studies/series.hpp).
#include "ngf/studies/series.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <iostream>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <fmt/format.h>

#include "ngf/errors.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/io/result_dir.hpp"
#include "ngf/sim/simulation.hpp"

namespace ngf {

namespace {

struct Member {
  CaseConfig c;
  std::string name, value_text;
  double value = 0.0;
  nlohmann::json summary;
  std::string error;
  bool input_error = false;  // the member's run refused its input (not a solver failure)
};

// The members: the base case with the key set, named after the value, without the series
// (config's series_members, which validated every one at load: a member that is not a valid case
// is an input error of the series, before any member runs).
std::vector<Member> make_members(const CaseConfig& base) {
  std::vector<CaseConfig> cases = series_members(base);
  std::vector<Member> members(cases.size());
  for (std::size_t k = 0; k < cases.size(); ++k) {
    Member& m = members[k];
    m.value = base.series.values[k];
    m.value_text = fmt::format("{}", m.value);
    m.name = cases[k].name;
    m.c = std::move(cases[k]);
  }
  return members;
}

// Runs the members on `threads` threads (members differ in cost: each takes the next one).
void run_members(std::vector<Member>& members, const std::string& dir, int threads, bool progress) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min<int>(threads, static_cast<int>(members.size()));
  std::atomic<std::size_t> next{0};
  std::mutex print;
  std::set<std::string> running;
  std::size_t done = 0;
  // members done and running, on stderr (the table lines go to stdout)
  auto show = [&]() {
    if (progress)
      fmt::print(stderr, "ngf: series: {}/{} done; running: {}\n", done, members.size(),
                 running.empty() ? std::string("-") : fmt::format("{}", fmt::join(running, ", ")));
  };
  auto worker = [&]() {
    for (;;) {
      const std::size_t k = next++;
      if (k >= members.size()) return;
      Member& m = members[k];
      {
        std::lock_guard<std::mutex> lock(print);
        running.insert(m.name);
      }
      const std::string mdir = (std::filesystem::path(dir) / m.name).string();
      try {
        m.summary = run_and_write(m.c, mdir).summary;
      } catch (const std::exception& e) {
        m.error = e.what();
        m.input_error = dynamic_cast<const InputError*>(&e) != nullptr;
        record_run_failure(mdir, m.name, m.input_error ? "input" : "solver", m.error);
      }
      std::lock_guard<std::mutex> lock(print);
      std::cout << fmt::format("  {:<40} {}\n", m.name,
                               m.error.empty() ? fmt::format("{} ({:.2f} s)", m.summary["state"].get<std::string>(),
                                                             m.summary["solve_wall_time_s"].get<double>())
                                               : "FAILED: " + m.error);
      std::cout.flush();
      running.erase(m.name);
      ++done;
      show();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
}

// The table of the members' summaries (DIR/series.csv, DIR/series.json); returns the number of
// failed members.
int write_table(const std::vector<Member>& members, const CaseConfig& base, const std::string& dir) {
  const std::string& key = base.series.key;
  // table: the key's value and the scalar entries of each summary (band fit and dome flattened)
  nlohmann::ordered_json table = nlohmann::ordered_json::array();
  std::vector<std::string> cols;
  auto flatten = [](const nlohmann::json& s) {
    std::vector<std::pair<std::string, nlohmann::json>> out;
    for (auto it = s.begin(); it != s.end(); ++it) {
      if (it.value().is_number() || it.value().is_boolean() || it.value().is_string()) out.emplace_back(it.key(), it.value());
      if (it.value().is_object() && it.key() == "band_fit")
        for (auto jt = it.value().begin(); jt != it.value().end(); ++jt)
          out.emplace_back(jt.key() == "rms" || jt.key() == "ok" ? "fit_" + jt.key() : jt.key(), jt.value());
      if (it.value().is_object() && it.key() == "dome_height_m")
        for (auto jt = it.value().begin(); jt != it.value().end(); ++jt) out.emplace_back("dome_" + jt.key() + "_m", jt.value());
    }
    return out;
  };
  int failed = 0;
  for (const Member& m : members) {
    nlohmann::ordered_json row;
    row["member"] = m.name;
    row[key] = m.value;
    if (!m.error.empty()) {
      row["error"] = m.error;
      ++failed;
    } else {
      for (const auto& [k, v] : flatten(m.summary)) row[k] = v;
    }
    for (auto it = row.begin(); it != row.end(); ++it)
      if (std::find(cols.begin(), cols.end(), it.key()) == cols.end()) cols.push_back(it.key());
    table.push_back(row);
  }
  std::string csv;
  for (std::size_t k = 0; k < cols.size(); ++k) csv += (k ? "," : "") + cols[k];
  csv += "\n";
  for (const auto& row : table) {
    for (std::size_t k = 0; k < cols.size(); ++k) {
      if (k) csv += ",";
      if (!row.contains(cols[k]) || row[cols[k]].is_null()) continue;
      const auto& v = row[cols[k]];
      if (v.is_string()) {
        std::string t = v.get<std::string>();
        std::replace(t.begin(), t.end(), '"', '\'');
        csv += "\"" + t + "\"";
      } else {
        csv += v.dump();
      }
    }
    csv += "\n";
  }
  std::filesystem::create_directories(dir);
  write_text_atomic((std::filesystem::path(dir) / "series.csv").string(), csv);
  write_text_atomic((std::filesystem::path(dir) / "series.json").string(),
                    nlohmann::ordered_json({{"case", base.name}, {"key", key}, {"members", table}}).dump(2) + "\n");
  return failed;
}

// The names the series writes into `dir` fit the file system (checked before any member runs).
void check_series_names(const std::vector<Member>& members, const std::string& dir) {
  std::vector<std::string> names{"series.csv", "series.csv.partial", "series.json", "series.json.partial"};
  for (const Member& m : members) {
    names.push_back(m.name + "/");
    for (const std::string& f : result_file_names(m.name)) names.push_back(m.name + "/" + f);
  }
  check_file_names(dir, names, "case.name (the series' member names)");
}

}  // namespace

// A member whose run refused its input makes the series an input error (exit 2), after the
// table of every member is written.
void throw_input_errors(const std::vector<Member>& members, const CaseConfig& base) {
  const auto first = std::find_if(members.begin(), members.end(), [](const Member& m) { return m.input_error; });
  if (first == members.end()) return;
  const auto n = std::count_if(members.begin(), members.end(), [](const Member& m) { return m.input_error; });
  throw InputError(fmt::format("series '{}': {} member(s) with an input error, the first {} = {}: {}", base.name, n,
                               base.series.key, first->value_text, first->error));
}

int run_series(const CaseConfig& base, const std::string& dir, int threads, bool progress) {
  std::vector<Member> members = make_members(base);
  check_series_names(members, dir);
  run_members(members, dir, threads, progress);
  const int failed = write_table(members, base, dir);
  throw_input_errors(members, base);
  return failed;
}

}  // namespace ngf
