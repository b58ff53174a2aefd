// Pieces of the run loop shared by the 1D and 2D runners (internal to sim/).
#pragma once
#include <nlohmann/json.hpp>
#include <vector>

#include "ngf/config/case.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/sim/runner.hpp"
#include "ngf/solvers/ida_driver.hpp"
#include "ngf/solvers/kinsol_driver.hpp"

namespace ngf::detail {

// Largest ln g of an interleaved (w, ln g) state.
double max_log_g(const std::vector<double>& y);
// max over cells of |t0 dg/dt| / g = |t0 du/dt|: a relative rate, the steady-state measure.
double steady_measure(const double* yp, long size, double t0);
bool all_finite(const std::vector<double>& v);
nlohmann::json stats_json(const SolverStats& s);

// KINSOL options from the case, with the collapse test for ln g below the arrest level: log of
// arrest_ratio g_nominal, but at least three decades below the largest ln g of the initial state
// y0 (when given), so that a tiny seed fluidity is not taken for an arrest before it can grow.
KinsolOptions kinsol_options(const Case& c, double g_nominal, double& arrest_log_g,
                             const std::vector<double>* y0 = nullptr);
// IDA options from the case (resolves solver.t_end); t0 sets the default output times.
IdaOptions ida_options(Case& c, double t0);
// Residual tolerance of a final state: solver.ftol, or for an unpolished steady state found by
// IDA 2 ss_tol + rtol + atol (the detector's level plus IDA's tolerance; IDA meets the latter
// in a weighted RMS norm, so keep rtol at ss_tol / 10 or below).
double residual_tolerance(const Case& c);

// One level of a sequenced steady solve, from `start`: the prolonged coarse solution when there
// was a coarser level (`coarse_path` not empty), else the scene's first guess. A failing
// prolonged start is retried from the first guess (solver.steady_method = "auto": from the
// scene's estimate). On the coarsest level, with solver.steady_method = "auto", a first guess
// that is not the estimate (`first_desc` says what it is, e.g. a uniform g) and fails is retried
// from the estimate, and the path says so. Adds the coarse levels' statistics and writes the
// path ("<coarse path>; <this level> on <grid>").
KinsolResult finish_sequenced(const DaeSystem& sys, const std::vector<double>& start,
                              const std::vector<double>& first_guess, const std::vector<double>& estimate,
                              const std::string& first_desc, const KinsolOptions& kopt, double t0,
                              const std::string& coarse_path, const SolverStats& coarse_stats,
                              const std::string& grid, std::string& path);

// The reduced form solved from the dynamic steady state `dynamic` (the forms differ at second
// order; Newton on the reduced form's kink at mu = mu_s is harder from further away).
KinsolResult reduced_from_dynamic(const DaeSystem& reduced, const KinsolResult& dynamic, const std::string& dynamic_path,
                                  const KinsolOptions& kopt, double t0, std::string& path);

// The end of a transient run: sets out.state ("arrested", "steady", "transient") and the solve
// path; for transient-to-steady, refuses a run that did not reach the detector and polishes the
// state with KINSOL when solver.polish is set (y replaced; the largest changes of w, in units of
// w_scale, and of ln g are returned in dw, dlng).
void finish_transient(const Case& c, const DaeSystem& sys, const IdaResult& r, bool arrested, bool steady,
                      const KinsolOptions& kopt, std::vector<double>& y, RunOutput& out, std::string& path,
                      SolverStats& kin_stats, double& dw, double& dlng);

// Verification of the final state: finite, and for a steady state our own residual check.
// Sets out.converged and out.y; returns the residual norm and its tolerance.
void verify_final_state(const Case& c, const DaeSystem& sys, const std::vector<double>& y, double t_final,
                        RunOutput& out, double& res_norm, double& res_tol);

// The summary entries every scene writes.
void common_summary(nlohmann::json& s, const Case& c, const std::string& scene, const RunOutput& out, double res_norm,
                    double res_tol, const std::string& path, double seconds);

// No output passed off as a result may hold a non-finite value: throws SolverError otherwise.
void check_outputs_finite(const ResultData& data, const nlohmann::json& summary, double t_final);

}  // namespace ngf::detail
