// Series runs: a case whose [series] section names a key and a list of values runs once per
// value (members in parallel on the available cores), each into DIR/<member>/, and writes a table
// of the members' summaries (DIR/series.csv, DIR/series.json).
#pragma once
#include <string>

#include "ngf/config/config.hpp"

namespace ngf {

// Runs every member; returns the number of members that failed (their errors are in the table).
// Throws InputError, after the table is written, if a member's run refused its input.
// `threads` <= 0: one per hardware thread. `progress`: members done and running on stderr.
int run_series(const CaseConfig& base, const std::string& dir, int threads = 0, bool progress = false);

}  // namespace ngf
