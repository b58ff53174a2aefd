// The output directory of a run as one unit (see include/ngf/io/result_dir.hpp).
#include "ngf/io/result_dir.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fmt/core.h>
#include <random>
#include <regex>
#include <set>
#include <stdexcept>
#include <system_error>

namespace ngf {

namespace {

namespace fs = std::filesystem;

std::string os_reason(int err) { return std::strerror(err); }

// The files ngf writes into a result directory (besides <case>.h5/.xdmf/.resolved.toml).
const std::set<std::string>& fixed_output_names() {
  static const std::set<std::string> names{"summary.json", "error.json",     "series.csv", "series.json",
                                           "check.json",   "check_fields.h5", "check.txt",  "check.png",
                                           "onset.json",   "onset.h5",        "onset.png"};
  return names;
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// Lock files and staging directories of results nested in a directory: `.X.ngf-lock`,
// `.X.ngf-stage-<pid>-<id>[-old]`.
bool is_lock_name(const std::string& n) { return n.size() > 10 && n[0] == '.' && ends_with(n, ".ngf-lock"); }
bool is_stage_name(const std::string& n) {
  static const std::regex re(R"(\..+\.ngf-stage-[0-9]+-[0-9a-f]{16}(-old)?)");
  return std::regex_match(n, re);
}
// A staging directory of the target named `base` (not of a target whose name merely starts so).
bool is_stage_of(const std::string& n, const std::string& base) {
  static const std::regex tail(R"([0-9]+-[0-9a-f]{16}(-old)?)");
  const std::string prefix = "." + base + ".ngf-stage-";
  return n.rfind(prefix, 0) == 0 && std::regex_match(n.substr(prefix.size()), tail);
}

// A file of an ngf result: a fixed name, a resolved case, an HDF5/XDMF file of the case `name`
// or beside the resolved case of its name, or one of these under its temporary name (`.partial`).
bool is_output_file(std::string n, const std::set<std::string>& siblings, const std::string& name) {
  if (ends_with(n, ".partial")) n.resize(n.size() - 8);
  if (fixed_output_names().count(n) || ends_with(n, ".resolved.toml") || is_lock_name(n)) return true;
  for (const char* ext_c : {".h5", ".xdmf"}) {
    const std::string ext = ext_c;
    const std::string stem = ends_with(n, ext) ? n.substr(0, n.size() - ext.size()) : "";
    if (!stem.empty() && (stem == name || siblings.count(stem + ".resolved.toml"))) return true;
  }
  return false;
}

// The first entry under `dir` that is not part of an ngf result of the case `name` (a path
// relative to `dir`), or "" when there is none; a subdirectory is a result named after itself
// (a series member). Symbolic links are never ngf's.
std::string foreign_entry(const fs::path& dir, const std::string& name) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (e.is_symlink()) return n;
    if (e.is_directory()) {
      if (is_stage_name(n)) continue;
      const std::string inner = foreign_entry(e.path(), n);
      if (!inner.empty()) return n + "/" + inner;
    } else if (!e.is_regular_file() || !is_output_file(n, names, name)) {
      return n;
    }
  }
  return {};
}

// `target` as an absolute path with symbolic links resolved, without a trailing separator.
fs::path resolve(const std::string& target) {
  if (target.empty()) throw OutputDirectoryError("the output directory is empty: give a directory (--out DIR)");
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(target), ec);
  if (ec) throw OutputDirectoryError(fmt::format("cannot resolve the output directory '{}': {}", target, ec.message()));
  if (!p.has_filename()) p = p.parent_path();
  if (p.filename().empty() || p == p.root_path())
    throw OutputDirectoryError(fmt::format("the output directory '{}' is a file system root: choose a subdirectory", target));
  return p;
}

// Replacing the working directory (or a directory holding it) would pull it from under the user.
void refuse_working_directory(const fs::path& p, const std::string& target) {
  std::error_code ec;
  const fs::path cwd = fs::canonical(fs::current_path(ec), ec);
  if (ec) return;
  const auto rel = cwd.lexically_relative(p);
  if (!rel.empty() && *rel.begin() != "..")
    throw OutputDirectoryError(fmt::format(
        "the output directory '{}' is the working directory or contains it; ngf replaces its output directory "
        "as a whole: choose a subdirectory (e.g. --out out/NAME)",
        target));
}

// A target that is not a directory, or holds files that are not an ngf result, is never replaced.
void refuse_foreign_target(const fs::path& p, const std::string& target, const std::string& name) {
  if (fs::exists(fs::symlink_status(p)) && !fs::is_directory(p))
    throw OutputDirectoryError(fmt::format("the output directory '{}' exists and is not a directory", target));
  if (!fs::is_directory(p)) return;
  std::string foreign;
  try {
    foreign = foreign_entry(p, name);
  } catch (const fs::filesystem_error& e) {
    throw OutputDirectoryError(fmt::format("cannot read the output directory '{}': {}", target, e.code().message()));
  }
  if (!foreign.empty())
    throw OutputDirectoryError(fmt::format(
        "'{}' holds files that are not an ngf result (e.g. '{}'); choose an empty or new output directory", target, foreign));
}

// Opens (creating) a lock file and takes its exclusive lock; -1 with errno EWOULDBLOCK when
// another process holds it and `wait` is false.
int take_lock(const fs::path& file, bool wait, const std::string& target) {
  const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0)
    throw OutputDirectoryError(
        fmt::format("cannot create the lock file '{}' of the output directory '{}': {}", file.string(), target, os_reason(errno)));
  int rc;
  do rc = ::flock(fd, LOCK_EX | (wait ? 0 : LOCK_NB));
  while (rc != 0 && errno == EINTR);
  if (rc == 0) return fd;
  const int err = errno;
  ::close(fd);
  if (err == EWOULDBLOCK) return -1;
  throw OutputDirectoryError(fmt::format("cannot lock '{}' (output directory '{}'): {}", file.string(), target, os_reason(err)));
}

std::string read_pid(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return "unknown";
  char buf[32] = {};
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  std::string s = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s.empty() ? "unknown" : s;
}

void write_pid(int fd) {
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) == 0 && ::pwrite(fd, pid.data(), pid.size(), 0) == static_cast<ssize_t>(pid.size())) return;
  // the pid is only for the message of a refused run: not worth failing for
}

void remove_quietly(const fs::path& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
}

}  // namespace

std::string new_run_id() {
  std::random_device rd;
  const unsigned long long v = (static_cast<unsigned long long>(rd()) << 32) ^ rd();
  return fmt::format("{:016x}", v);
}

void check_file_names(const std::string& dir, const std::vector<std::string>& names, const std::string& origin,
                      const std::string& shown_dir) {
  const std::string shown = shown_dir.empty() ? dir : shown_dir;
  std::vector<fs::path> created;
  auto undo = [&] {
    for (auto it = created.rbegin(); it != created.rend(); ++it) remove_quietly(*it);
  };
  for (const std::string& n : names) {
    const bool is_dir = ends_with(n, "/");
    const fs::path p = fs::path(dir) / (is_dir ? n.substr(0, n.size() - 1) : n);
    const int rc = is_dir ? ::mkdir(p.c_str(), 0755) : ::open(p.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    const int err = errno;
    if (rc >= 0) {
      if (!is_dir) ::close(rc);
      created.push_back(p);
      continue;
    }
    if (err == EEXIST) continue;
    undo();
    const std::string where = (fs::path(shown) / n).string();
    if (err == ENAMETOOLONG)
      throw InputError(fmt::format("{} makes the output name '{}' too long for the file system ({}); shorten {}", origin,
                                   where, os_reason(err), origin));
    throw InputError(fmt::format("cannot create the output file '{}' (named after {}): {}", where, origin, os_reason(err)));
  }
  undo();
}

void check_writable_directory(const std::string& given, const std::string& what) {
  const std::string dir = given.empty() ? "." : given;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw OutputDirectoryError(fmt::format("cannot create the directory '{}' ({}): {}", dir, what, ec.message()));
  const fs::path probe = fs::path(dir) / fmt::format(".ngf-probe-{}-{}", ::getpid(), new_run_id());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw OutputDirectoryError(fmt::format("cannot write into the directory '{}' ({}): {}", dir, what, os_reason(errno)));
  ::close(fd);
  ::unlink(probe.c_str());
}

ResultDirectory::ResultDirectory(const std::string& target, const std::string& name)
    : target_(target), name_(name), run_id_(new_run_id()) {
  const fs::path p = resolve(target);
  refuse_working_directory(p, target);
  refuse_foreign_target(p, target, name_);  // before anything is created beside it
  path_ = p.string();
  parent_ = p.parent_path().string();
  base_ = p.filename().string();
  std::error_code ec;
  fs::create_directories(parent_, ec);
  if (ec)
    throw OutputDirectoryError(
        fmt::format("cannot create the directory '{}' (for the output directory '{}'): {}", parent_, target, ec.message()));
  const fs::path lock = fs::path(parent_) / ("." + base_ + ".ngf-lock");
  lock_fd_ = take_lock(lock, false, target);
  if (lock_fd_ < 0)
    throw OutputDirectoryError(fmt::format(
        "output directory '{}' is in use by another ngf run (pid {}); wait for it or choose another --out", target,
        read_pid(lock)));
  write_pid(lock_fd_);
  try {
    refuse_foreign_target(p, target, name_);  // again, now that no other ngf run can change it
    // Staging directories of this target left by killed runs (no other run can own one: we hold the lock).
    for (const auto& e : fs::directory_iterator(parent_))
      if (is_stage_of(e.path().filename().string(), base_)) remove_quietly(e.path());
    staging_ = (fs::path(parent_) / fmt::format(".{}.ngf-stage-{}-{}", base_, ::getpid(), run_id_)).string();
    if (::mkdir(staging_.c_str(), 0755) != 0)
      throw OutputDirectoryError(fmt::format("cannot write into '{}' (for the output directory '{}'): {}", parent_, target,
                                             os_reason(errno)));
  } catch (const fs::filesystem_error& e) {
    ::close(lock_fd_);
    throw OutputDirectoryError(fmt::format("cannot use the output directory '{}': {}", target, e.what()));
  } catch (...) {
    ::close(lock_fd_);
    throw;
  }
}

ResultDirectory::~ResultDirectory() {
  if (!committed_ && !keep_staging_ && !staging_.empty()) remove_quietly(staging_);
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void ResultDirectory::check_names(const std::vector<std::string>& names, const std::string& origin) const {
  check_file_names(staging_, names, origin, target_);
}

void ResultDirectory::discard_staged(const std::vector<std::string>& keep) {
  for (const auto& e : fs::directory_iterator(staging_))
    if (std::find(keep.begin(), keep.end(), e.path().filename().string()) == keep.end()) fs::remove_all(e.path());
}

// Moves nested results (X with `.X.ngf-lock` in the target, X not staged) into the staging
// directory, holding each one's lock (kept in `held`; a nested run still writing is waited for);
// returns the names moved.
std::vector<std::string> ResultDirectory::carry_over_nested(std::vector<int>& held) {
  std::vector<std::string> moved;
  if (!fs::is_directory(path_)) return moved;
  for (const auto& e : fs::directory_iterator(path_)) {
    const std::string n = e.path().filename().string();
    const std::string x = is_lock_name(n) ? n.substr(1, n.size() - 10) : "";  // ".X.ngf-lock" -> "X"
    if (x.empty() || fs::exists(fs::symlink_status(fs::path(staging_) / x))) continue;
    held.push_back(take_lock(e.path(), true, target_ + "/" + x));
    if (!fs::is_directory(fs::symlink_status(fs::path(path_) / x))) continue;
    fs::rename(fs::path(path_) / x, fs::path(staging_) / x);
    moved.push_back(x);
  }
  return moved;
}

void ResultDirectory::swap_into_place() {
  if (!fs::exists(fs::symlink_status(path_))) {
    if (::rename(staging_.c_str(), path_.c_str()) != 0)
      throw OutputDirectoryError(fmt::format("cannot move the result '{}' to '{}': {}", staging_, target_, os_reason(errno)));
    return;
  }
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, path_.c_str(), RENAME_EXCHANGE) == 0) return;
  const int err = errno;
  if (err != EINVAL && err != ENOSYS)
    throw OutputDirectoryError(fmt::format("cannot replace '{}' by the result '{}': {}", target_, staging_, os_reason(err)));
  // A file system without the exchange: the old result moves aside (a staging name, so that the
  // next run removes it if this one is killed now), then the new one into place.
  const std::string old = staging_ + "-old";
  if (::rename(path_.c_str(), old.c_str()) != 0)
    throw OutputDirectoryError(fmt::format("cannot move the previous result '{}' aside: {}", target_, os_reason(errno)));
  if (::rename(staging_.c_str(), path_.c_str()) != 0) {
    const int err2 = errno;
    ::rename(old.c_str(), path_.c_str());  // the previous result back
    throw OutputDirectoryError(fmt::format("cannot move the result '{}' to '{}': {}", staging_, target_, os_reason(err2)));
  }
  staging_ = old;
}

void ResultDirectory::commit() {
  if (committed_) throw std::logic_error("ResultDirectory::commit: committed twice");
  if (fs::is_directory(path_)) {
    const std::string foreign = foreign_entry(path_, name_);
    if (!foreign.empty()) {
      keep_staging_ = true;
      throw OutputDirectoryError(fmt::format(
          "'{}' now holds files that are not an ngf result (e.g. '{}'); the result is left in '{}' (the next run into "
          "'{}' removes it)",
          target_, foreign, staging_, target_));
    }
  }
  std::vector<int> held;
  std::vector<std::string> moved;
  try {
    moved = carry_over_nested(held);
    swap_into_place();
  } catch (...) {
    std::error_code ec;
    for (const std::string& x : moved) fs::rename(fs::path(staging_) / x, fs::path(path_) / x, ec);
    for (int fd : held) ::close(fd);
    throw;
  }
  committed_ = true;
  for (int fd : held) ::close(fd);
  remove_quietly(staging_);  // the previous result, now at the staging path
}

}  // namespace ngf
