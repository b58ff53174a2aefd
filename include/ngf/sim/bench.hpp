// `ngf bench`: wall time of the steady solve and of the transient start-up to steady state for
// each 1D scene, as minimum over repeats and as a multiple of one factorisation plus solve
// of the same Jacobian measured in the same run.
#pragma once
#include <string>

namespace ngf {
// Runs the benchmark on the shipped cases in `cases_dir`; prints a table, writes CSV to `csv_path`.
int run_bench(const std::string& cases_dir, const std::string& csv_path, int repeats, long n_cells);
}
