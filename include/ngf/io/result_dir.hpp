// The output directory of a run as one unit (a transaction). Every file of a result is written
// into a private staging directory beside the target, `<parent>/.<dir>.ngf-stage-<pid>-<run id>`,
// and the target is then replaced by it in one step (a directory rename; Linux exchanges the two
// when the target exists). A reader of the target therefore sees the previous result, the new
// one, or none, never a mix. A lock file beside the target, `<parent>/.<dir>.ngf-lock` (it stays
// there: it must outlive the swap of the directory), is held while the run lasts, so a second run
// into the same directory is refused at once instead of racing.
#pragma once
#include <string>
#include <vector>

#include "ngf/errors.hpp"

namespace ngf {

// An output directory that cannot be used: in use by another run, not writable, holding files
// that are not an ngf result. Nothing has been written into it or removed from it, so there is
// no error record either.
class OutputDirectoryError : public InputError {
 public:
  using InputError::InputError;
};

// A fresh random run id: 16 lower-case hex digits.
std::string new_run_id();

// Creates each of `names` (paths relative to `dir`; a name ending in '/' is a directory) and
// removes it again, so that names that do not fit the file system fail before a solve. `origin`
// is what the names are made of (e.g. "case.name"). Throws InputError naming it and the path
// (shown under `shown_dir` when given: the target a staging directory stands for).
void check_file_names(const std::string& dir, const std::vector<std::string>& names, const std::string& origin,
                      const std::string& shown_dir = "");

// Creates `dir` if needed and checks that a file can be created in it; throws
// OutputDirectoryError naming `dir`, `what` it is for and the reason.
void check_writable_directory(const std::string& dir, const std::string& what);

class ResultDirectory {
 public:
  // Takes the lock of `target` (OutputDirectoryError if another run holds it), refuses a target
  // that is not a directory, holds files that are not an ngf result, or is (or contains) the
  // working directory, removes the staging directories that killed runs left, and creates a
  // fresh staging directory (the check that the parent is writable). `name` is the case whose
  // result goes there: its <name>.h5 and <name>.xdmf count as ngf's (as do those beside a
  // resolved case of their name).
  explicit ResultDirectory(const std::string& target, const std::string& name = "");
  // Removes the staging directory unless committed; releases the lock.
  ~ResultDirectory();
  ResultDirectory(const ResultDirectory&) = delete;
  ResultDirectory& operator=(const ResultDirectory&) = delete;

  const std::string& target() const { return target_; }    // as given
  const std::string& staging() const { return staging_; }  // where the result is written
  const std::string& run_id() const { return run_id_; }
  bool committed() const { return committed_; }

  // check_file_names in the staging directory.
  void check_names(const std::vector<std::string>& names, const std::string& origin) const;
  // Removes everything staged except the entries named in `keep`.
  void discard_staged(const std::vector<std::string>& keep = {});
  // Replaces the target by the staging directory in one step and removes the previous result.
  // Results nested in the target by runs of their own (a subdirectory X with its lock file
  // `.X.ngf-lock` inside the target, e.g. `ngf check`'s default `check/`) are carried over,
  // under their lock. OutputDirectoryError if the target holds files that are not an ngf result
  // by now (the staged result is then left where it is, and the message says where).
  void commit();

 private:
  std::vector<std::string> carry_over_nested(std::vector<int>& held);
  void swap_into_place();

  std::string target_, name_, path_, parent_, base_, staging_, run_id_;
  int lock_fd_ = -1;
  bool committed_ = false, keep_staging_ = false;
};

}  // namespace ngf
