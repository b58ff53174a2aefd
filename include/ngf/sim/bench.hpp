// `ngf bench`: wall time of the steady solve and of the transient start-up to steady state for
// each 1D scene, as minimum over repeats and as a multiple of one factorisation plus solve
// of the same Jacobian measured in the same run.
#pragma once
#include <string>

namespace ngf {
// Runs the benchmark on the shipped cases in `cases_dir`; prints a table, writes CSV to `csv_path`.
int run_bench(const std::string& cases_dir, const std::string& csv_path, int repeats, long n_cells);

// Accuracy per cost of the steady split-bottom solve (H = 50 mm unconfined, split_width = d):
// max probe error of omega/omega0 (plain and Richardson-extrapolated) against a reference from
// 320 x 160 and 480 x 240 cells (Richardson, computed once and cached in `reference_path` with its
// provenance), wall time (minimum of `repeats`) and its multiple of one factorisation plus solve.
int run_bench_sbsc(const std::string& case_path, const std::string& csv_path, const std::string& reference_path,
                   int repeats);
}
