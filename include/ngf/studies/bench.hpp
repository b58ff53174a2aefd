// `ngf bench`: wall time of the steady solve and of the transient start-up to steady state for
// each shipped single-run case (1D at n cells, the split-bottom cell on its own grid), as minimum
// over repeats and as a multiple of one factorisation plus solve of the same Jacobian measured in
// the same run; and the work-precision study (`ngf bench --wp`).
#pragma once
#include <string>
#include <vector>

namespace ngf {
struct CaseConfig;
// The cost floor of a case's scene and grid: the wall time of one Jacobian evaluation,
// factorisation and solve at state y (minimum of `repeats`; 0: 20 in 1D, 5 in 2D).
double cost_floor(const CaseConfig& c, const std::vector<double>& y, int repeats = 0);

// Runs the benchmark on the shipped cases in `cases_dir`; prints a table, writes CSV to `csv_path`.
int run_bench(const std::string& cases_dir, const std::string& csv_path, int repeats, long n_cells);

// The work-precision benchmark (`ngf bench --wp`): for every single-run case in `cases_dir` (or
// those named in `only`): a steady grid-refinement sweep per solver strategy against a cached
// continuum reference, the strategies on one grid with their controls swept against the
// converged discrete state, and an IDA rtol sweep against an rtol = 1e-10 run. Writes
// wp_steady.csv, wp_solver.csv, wp_transient.csv and wp.md (tables) into `out_dir`.
struct WorkPrecisionOptions {
  std::string cases_dir = "cases";
  std::string out_dir = "out/bench/wp";
  int repeats = 3;
  bool smoke = false;             // tiny grids and sweeps (CTest)
  std::vector<std::string> only;  // case names (file stems); empty: all
};
int run_work_precision(const WorkPrecisionOptions& opt);
}  // namespace ngf
