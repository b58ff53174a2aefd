// Error types of ngf and the process exit codes that distinguish them.
#pragma once
#include <stdexcept>
#include <string>

namespace ngf {

// Exit codes of the `ngf` program.
enum ExitCode : int {
  exit_ok = 0,
  exit_check_failed = 1,  // ngf check ran, and an assertion of the report failed
  exit_input_error = 2,   // bad case file, bad option, bad value
  exit_solver_error = 3,  // a solver failed or the result did not pass verification
  exit_internal_error = 4,
};

// Bad input: names the key, the bad value and what would fix it.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A solver failure: carries the SUNDIALS flag (0 if none), the time reached and advice.
class SolverError : public std::runtime_error {
 public:
  SolverError(const std::string& what, int flag = 0, double time = 0.0, std::string advice = {})
      : std::runtime_error(what), flag_(flag), time_(time), advice_(std::move(advice)) {}
  int flag() const { return flag_; }
  double time() const { return time_; }
  const std::string& advice() const { return advice_; }

 private:
  int flag_;
  double time_;
  std::string advice_;
};

}  // namespace ngf
