// Pieces of the run loop shared by the 1D and 2D runners (internal to sim/).
#pragma once
#include <nlohmann/json.hpp>
#include <vector>

#include "ngf/config/case.hpp"
#include "ngf/solvers/ida_driver.hpp"
#include "ngf/solvers/kinsol_driver.hpp"

namespace ngf::detail {

// Largest ln g of an interleaved (w, ln g) state.
double max_log_g(const std::vector<double>& y);
// max over cells of |t0 dg/dt| / g = |t0 du/dt|: a relative rate, the steady-state measure.
double steady_measure(const double* yp, long size, double t0);
bool all_finite(const std::vector<double>& v);
nlohmann::json stats_json(const SolverStats& s);

// KINSOL options from the case, with the collapse test for ln g below log(arrest_ratio g_nominal).
KinsolOptions kinsol_options(const Case& c, double g_nominal, double& arrest_log_g);
// IDA options from the case (resolves solver.t_end); t0 sets the default output times.
IdaOptions ida_options(Case& c, double t0);
// Residual tolerance of a final state: solver.ftol, or for an unpolished steady state found by
// IDA the level that the steady-state detector and IDA's tolerances guarantee.
double residual_tolerance(const Case& c);

}  // namespace ngf::detail
