// The Simulation: one life cycle for every scene and mode,
//   setup  -> the scene on its grid, the model, the initial state, solver options;
//   solve  -> steady (KINSOL with grid sequencing), transient (IDA with observers), or
//             transient-to-steady (IDA until the steady detector fires, then a KINSOL polish);
//   verify -> finite values, our own steady residual check, no collapse to g = 0;
//   collect-> fields, the scene's diagnostics, the summary and the result data;
//   write  -> the result files (resolved case, HDF5, XDMF for 2D, summary.json).
// Studies (ngf check, series, benchmarks) drive Simulations instead of loops of their own.
#pragma once
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/io/result_dir.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/sim/observers.hpp"
#include "ngf/sim/protocol.hpp"
#include "ngf/solvers/ida_driver.hpp"
#include "ngf/solvers/kinsol_driver.hpp"

namespace ngf {

enum class EndState { steady, transient, arrested };
std::string to_string(EndState s);

struct RunResult {
  nlohmann::json summary;
  ResultData data;
  std::vector<double> y;  // final state vector
  bool converged = false;
  EndState state = EndState::steady;
  std::string resolved_case;  // the resolved case text (also data.case_text)
};

class Simulation {
 public:
  explicit Simulation(CaseConfig c);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // Life cycle; each stage runs the ones before it if they have not run.
  void setup();
  void solve();
  void verify();
  RunResult collect();
  // setup -> solve -> verify -> collect. Throws InputError / SolverError.
  RunResult run();

  // Before solve(): the initial state instead of the scene's (a restart, a perturbed state).
  void set_initial_state(std::vector<double> y0);
  // Before solve(): an extra observer of transient runs (kept alive by the Simulation).
  void add_observer(std::shared_ptr<Observer> obs);
  // Before setup(): print transient progress to stderr.
  void report_progress(bool on) { progress_ = on; }
  // Before solve(): the time, wall travel, stage and its start time to start a transient at (a
  // restart from a checkpoint; stage -1: the stage of time t in the plan).
  void set_start_time(double t, double travel = 0.0, long stage = -1, double stage_start = 0.0) {
    t_begin_ = t;
    travel_start_ = travel;
    resume_stage_ = stage;
    resume_stage_start_ = stage_start;
  }
  // Before solve(): where output.checkpoint_s / checkpoint_steps write the checkpoint.
  void set_checkpoint_path(std::string path) { checkpoint_path_ = std::move(path); }

  const CaseConfig& config() const { return c_; }
  const Scene& scene() const { return *scene_; }
  const AntiPlaneModel& model() const;          // after setup()
  const SceneGrid& scene_grid() const;          // after setup()
  const std::vector<double>& state() const { return y_; }       // after solve()
  // The state IDA ended at, before any KINSOL polish (transient modes).
  const std::vector<double>& transient_end_state() const { return y_ida_; }
  EndState end_state() const { return state_; }
  double t_final() const { return t_final_; }
  const SolverStats& ida_stats() const { return ida_stats_; }
  const SolverStats& kinsol_stats() const { return kin_stats_; }
  // The KINSOL options of the case (tolerance, iterations, method, the collapse test), after setup().
  const KinsolOptions& kinsol_options() const { return kopt_; }
  // The resolved case: every key with the value used.
  std::string resolved_case() const;

 private:
  struct Sequenced;
  Sequenced steady_sequenced(const GridSize& g, Form form, const SceneGrid& sg, const AntiPlaneModel& model) const;
  void solve_steady();
  void solve_transient();
  // `handed`: the converged KINSOL solve of a hand-over (solver.handover), which ended the run.
  void finish_transient(double t, bool arrested, bool steady, const KinsolResult* handed = nullptr);
  void start_from_file();
  void maybe_checkpoint(double t, const double* y, double travel, std::size_t stage, double stage_start, long steps,
                        std::chrono::steady_clock::time_point& last) const;
  void write_checkpoint(const std::string& path, const std::vector<double>& y, double t, double travel,
                        std::size_t stage, double stage_start) const;
  double residual_tolerance() const;
  void fill_summary(nlohmann::json& s, double seconds) const;
  void fill_data(ResultData& d, const Fields& f, double seconds) const;
  // The final state passes the steady residual check (for a transient: its end state happens to
  // be steady; an arrested state never is).
  bool converged() const { return state_ != EndState::arrested && res_norm_ <= res_tol_; }

  CaseConfig c_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<SceneGrid> grid_;
  std::unique_ptr<AntiPlaneModel> model_;
  std::vector<SolvedLevel> levels_;  // the coarser sequencing levels, coarsest first (Richardson, extrapolation)
  std::vector<std::shared_ptr<Observer>> observers_;
  std::unique_ptr<TimeLoop> loop_;
  std::unique_ptr<Protocol> protocol_;
  std::unique_ptr<ProtocolLoads> loads_;
  nlohmann::json stage_report_;                 // per stage of a transient (summary.json "stages")
  std::vector<ResultData::Field> stage_data_;   // the same in /stages
  double t_begin_ = 0.0, travel_start_ = 0.0, travel_final_ = 0.0;  // the start of a transient (a restart)
  long resume_stage_ = -1;
  double resume_stage_start_ = 0.0;
  std::string checkpoint_path_, initial_note_;
  mutable std::unique_ptr<Scene> report_scene_;
  struct SteadyProgress {
    ProgressLine line;
    std::string level, levels;
    long evals = 0;
  };
  std::shared_ptr<SteadyProgress> steady_progress_;
  const Scene& report_scene() const;
  std::vector<double> y0_, y_, y_ida_;
  bool y0_given_ = false, progress_ = false;
  bool set_up_ = false, solved_ = false, verified_ = false;
  KinsolOptions kopt_;
  double arrest_log_g_ = 0.0;
  EndState state_ = EndState::steady;
  std::string path_;
  SolverStats ida_stats_, kin_stats_;
  double t_final_ = 0.0, polish_dw_ = NAN, polish_dlng_ = NAN;
  double res_norm_ = 0.0, res_tol_ = 0.0, seconds_ = 0.0;
  std::chrono::steady_clock::time_point t_start_;
};

// The result files of a run (docs/output.md). `dir` is a directory being staged (a
// ResultDirectory's staging directory, or a member's directory inside it): nothing in it is
// seen by readers until it is committed.
//
// Writes <name>.resolved.toml, <name>.h5, <name>.xdmf (2D), summary.json into `dir`, each under
// the run id `run_id` (a fresh one when empty): summary.json "run_id", the HDF5 root attribute
// `run_id` and the first comment line of the resolved case (also in /case), which `r` then holds.
// A file that cannot be written is an input error.
void write_result(RunResult& r, const std::string& name, const std::string& dir, const std::string& run_id = "");
// Runs a case and writes its result into `dir`; after a failure of the run, the resolved case
// is written there (for the error record) and the error rethrown.
// `checkpoint` is where output.checkpoint_s / checkpoint_steps write (default: <output.dir>.checkpoint.h5).
RunResult run_and_write(const CaseConfig& c, const std::string& dir, bool progress = false, const std::string& run_id = "",
                        const std::string& checkpoint = "");
// The names a run of case `name` writes, with their temporary names, for a check that they fit
// the file system before the solve (check_file_names).
std::vector<std::string> result_file_names(const std::string& name);

// After a failure of a series member (its directory `dir` inside the staged series): removes
// what the member wrote but its resolved case, and records the failure in DIR/error.json.
void record_run_failure(const std::string& dir, const std::string& name, const std::string& kind,
                        const std::string& message);
// After a failed run: the staged output is reduced to the failure record, DIR/error.json (case,
// error kind, message, run id) and the resolved case when it was written, and committed, so that
// the target holds the record instead of the previous result. Returns the record's path. Throws
// when the record cannot be written or committed.
std::string record_run_failure(ResultDirectory& out, const std::string& name, const std::string& kind,
                               const std::string& message);

}  // namespace ngf
