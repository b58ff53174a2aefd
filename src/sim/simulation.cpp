// The Simulation (see include/ngf/sim/simulation.hpp): one life cycle for every scene.
#include "ngf/sim/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/core.h>
#include <optional>
#include <string_view>

#include "ngf/errors.hpp"
#include "ngf/io/state_reader.hpp"
#include "ngf/version.hpp"

namespace ngf {

namespace {

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

nlohmann::json stats_json(const SolverStats& s) {
  return {{"steps", s.steps},           {"residual_evals", s.residual_evals}, {"jacobian_evals", s.jacobian_evals},
          {"newton_iters", s.newton_iters}, {"error_test_fails", s.error_test_fails},
          {"convergence_fails", s.convergence_fails}, {"wall_seconds", s.wall_seconds}};
}

// Newton iterations per factorisation on a sequenced 2D level (see steady_sequenced).
constexpr int kSequencedSetupCalls = 10;

// A hand-over try (solver.handover) is exact Newton, and on a 2D grid each iteration is a
// factorisation: a try that is not converging is cut short. It runs in chunks of 3, 5 and 4
// iterations (KinsolOptions::chunks), each of which must cut the scaled residual max-norm by 10.
// Split-bottom 120 x 60, KINSOL's norms per iteration: from steady measure 1, 5.3 1.6 0.41 0.07 |
// 2e-3 8e-6 8e-11 (converged); from 2, 11 3.8 1.2 0.83 | 0.75 0.70 0.66 ... (cut: it stalls at 0.59
// after 9 more); at H = 70 mm from 1, 5.4 5.4 1.2 0.89 (cut).
const std::vector<int> kHandoverChunks{3, 5, 4};
constexpr double kHandoverDrop = 0.1;
// After a failed try the level falls by this factor (half a decade).
constexpr double kHandoverStep = 3.1622776601683795;
// A try aims at this fraction of solver.ftol and is accepted at solver.ftol: the detector's polish
// starts within ss_tol of the steady state, and its last Newton step lands far below ftol, while
// from a hand-over Newton stops just below it (split-bottom 120 x 60: max |d ln g| against the
// direct steady solve 9e-10 at ftol, 3.8e-10 through the detector); aiming lower keeps the end
// state as accurate as the detector path's (an iteration more, where one is needed).
constexpr double kHandoverAim = 1e-2;

KinsolOptions::Method method_of(SteadyMethod m) {
  switch (m) {
    case SteadyMethod::newton: return KinsolOptions::Method::newton;
    case SteadyMethod::ptc: return KinsolOptions::Method::ptc;
    case SteadyMethod::automatic: break;
  }
  return KinsolOptions::Method::automatic;
}

// IDA options of a case; without solver.output_times, n_out log-spaced times up to t_end.
IdaOptions ida_options(const CaseConfig& c) {
  IdaOptions o;
  o.rtol = c.solver.rtol;
  o.atol = c.solver.atol;
  o.t_end = c.solver.t_end;
  o.max_steps = c.solver.max_steps;
  o.output_times = c.solver.output_times;
  if (o.output_times.empty()) {
    const long n_out = c.solver.n_out;
    const double t_first = std::min(1e-3 * c.material.t0, o.t_end / n_out);
    o.output_times.push_back(0.0);
    for (long k = 0; k < n_out; ++k)
      o.output_times.push_back(t_first * std::pow(o.t_end / t_first, static_cast<double>(k) / (n_out - 1)));
    o.output_times.back() = o.t_end;  // exactly, not one rounding away
  }
  return o;
}

// One level of a sequenced steady solve, from `start`: the prolonged coarse solution when there
// was a coarser level (`coarse_path` not empty), else the scene's first guess. A failing
// prolonged start is retried from the first guess (steady_method auto: from the scene's
// estimate). On the coarsest level, with steady_method auto, a first guess that is not the
// estimate (a uniform g) and fails is retried from the estimate, and the path says so.
KinsolResult finish_level(const DaeSystem& sys, const std::vector<double>& start, const SceneGrid& sg,
                          const KinsolOptions& kopt, double t0, const std::string& coarse_path,
                          const SolverStats& coarse_stats, std::string& path) {
  const bool automatic = kopt.method == KinsolOptions::Method::automatic;
  std::string here;
  KinsolResult r;
  try {
    r = steady_solve(sys, start, kopt, t0, &here);
  } catch (const SolverError& first) {
    if (!coarse_path.empty()) {
      // the prolonged coarse solution was a worse start than the scene's own: start again from it
      r = steady_solve(sys, automatic ? sg.y_estimate : sg.y0, kopt, t0, &here);
      here = "sequenced start failed; " + here;
    } else {
      // A given first guess far from the steady state (a uniform g decades off) can fail where
      // the scene's estimate, built from the local rheology, does not: retry from it, and say so.
      if (!automatic || sg.y0_is_estimate) throw;
      try {
        r = steady_solve(sys, sg.y_estimate, kopt, t0, &here);
      } catch (const SolverError& again) {
        throw SolverError(fmt::format("{} from the scene's estimate; from the first guess ({}): {}", again.what(),
                                      sg.initial_desc, first.what()),
                          again.flag(), again.time(), again.advice());
      }
      here = fmt::format("first guess ({}) failed: {}; from the scene's estimate: {}", sg.initial_desc, first.what(), here);
    }
  }
  r.stats += coarse_stats;
  const std::string level = fmt::format("{} on {}", here, sg.size.name());
  path = coarse_path.empty() ? level : coarse_path + "; " + level;
  return r;
}

}  // namespace

std::string to_string(EndState s) {
  switch (s) {
    case EndState::steady: return "steady";
    case EndState::transient: return "transient";
    case EndState::arrested: return "arrested";
  }
  return "?";
}

struct Simulation::Sequenced {
  KinsolResult r;
  std::string path;
  std::vector<SolvedLevel> levels;  // the coarser levels, coarsest first
};

Simulation::Simulation(CaseConfig c) : c_(std::move(c)), scene_(Scene::create(c_)) {}
Simulation::~Simulation() = default;

const AntiPlaneModel& Simulation::model() const {
  if (!model_) throw std::logic_error("Simulation::model() before setup()");
  return *model_;
}
const SceneGrid& Simulation::scene_grid() const {
  if (!grid_) throw std::logic_error("Simulation::scene_grid() before setup()");
  return *grid_;
}

void Simulation::set_initial_state(std::vector<double> y0) {
  y0_ = std::move(y0);
  y0_given_ = true;
}

void Simulation::add_observer(std::shared_ptr<Observer> obs) { observers_.push_back(std::move(obs)); }

std::string Simulation::resolved_case() const {
  ResolvedValues v;
  if (!c_.initial.g) v["initial.g"] = grid_ ? grid_->initial_g : scene_->discretize().initial_g;
  return resolved_toml(c_, v);
}

void Simulation::setup() {
  if (set_up_) return;
  t_start_ = std::chrono::steady_clock::now();
  grid_ = std::make_unique<SceneGrid>(scene_->discretize());
  model_ = std::make_unique<AntiPlaneModel>(grid_->spec);
  if (c_.initial.kind == InitialKind::file && !y0_given_) start_from_file();
  if (!y0_given_) y0_ = grid_->y0;
  if (checkpoint_path_.empty() && (c_.output.checkpoint_s > 0.0 || c_.output.checkpoint_steps > 0))
    checkpoint_path_ = (c_.output.dir.empty() ? "out/" + c_.name : c_.output.dir) + ".checkpoint.h5";
  if (static_cast<long>(y0_.size()) != model_->size())
    throw std::logic_error("Simulation: the initial state does not fit the grid");
  kopt_.ftol = c_.solver.ftol;
  kopt_.max_iters = c_.solver.max_iters;
  kopt_.method = method_of(c_.solver.steady_method);
  // The collapse test for ln g below the arrest level: log of arrest_ratio g_nominal, but at
  // least three decades below the largest ln g of the initial state, so that a tiny seed
  // fluidity is not taken for an arrest before it can grow.
  arrest_log_g_ = std::log(c_.solver.arrest_ratio * grid_->g_nominal);
  arrest_log_g_ = std::min(arrest_log_g_, max_log_g(y0_.data(), model_->size()) - std::log(1e3));
  const double a = arrest_log_g_;
  kopt_.collapsed = [a](const std::vector<double>& yy) { return max_log_g(yy.data(), static_cast<long>(yy.size())) < a; };
  if (progress_ && c_.mode == Mode::steady) {
    // a steady solve on a large grid: the level and residual evaluations of its Newton iterations
    auto sp = steady_progress_ = std::make_shared<SteadyProgress>();
    kopt_.on_residual = [sp](const double* F, long n) {
      ++sp->evals;
      if (!sp->line.due()) return;
      double m = 0.0;
      for (long k = 0; k < n; ++k) m = std::max(m, std::abs(F[k]));
      sp->line.show(fmt::format("ngf: steady solve, level {} ({}), {} residual evaluations, max |F| {:.2e}, {:.1f} s",
                                sp->level, sp->levels, sp->evals, m, sp->line.elapsed()));
    };
  }
  set_up_ = true;
}

// initial.kind = "file": the state of an earlier result or checkpoint, on this grid exactly or
// carried to it conservatively (w and ln g, linear reconstruction; io/state_reader.hpp); with
// initial.resume the run continues at that state's time, stage and wall travel.
void Simulation::start_from_file() {
  const auto& in = c_.initial;
  const StateSelector sel = !std::isnan(in.time) ? StateSelector::nearest(in.time)
                            : in.snapshot < 0    ? StateSelector::final_fields()
                                                 : StateSelector::snapshot(in.snapshot);
  const StoredState st = read_state(in.file, sel);
  if (!st.scene.empty() && st.scene != to_string(c_.scene))
    throw InputError(fmt::format("initial.file {}: a result of scene '{}'; this case is scene '{}'", st.description,
                                 st.scene, to_string(c_.scene)));
  const AntiPlaneModel& m = *model_;
  CellFaces target{m.x_axis().faces(), m.one_dimensional() ? std::vector<double>{} : m.y_axis().faces()};
  auto same = [](const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t k = 0; k < a.size(); ++k)
      if (std::abs(a[k] - b[k]) > 1e-12 * std::max(std::abs(a[k]), std::abs(b[k])) + 1e-300) return false;
    return true;
  };
  const bool same_grid = same(st.x_faces, target.x) && same(st.y_faces, target.y);
  std::vector<double> w = st.w, ln_g = st.ln_g;
  if (!same_grid) {
    const RemappedState r = remap_state(st, target, m.spec().geometry, RemapEnds::linear);
    w = r.w;
    ln_g = r.ln_g;
  }
  y0_.assign(m.size(), 0.0);
  for (int c = 0; c < m.cells(); ++c) {
    y0_[AntiPlaneModel::iw(c)] = w[c];
    y0_[AntiPlaneModel::iu(c)] = ln_g[c];
  }
  y0_given_ = true;
  initial_note_ = same_grid ? "from " + st.description
                            : fmt::format("from {}, carried conservatively from {} to {} cells", st.description,
                                          st.cells(), m.cells());
  if (in.resume) {
    if (st.snapshot >= 0)
      throw InputError(fmt::format("initial.resume = true continues from the final fields or a checkpoint (its stage and "
                                   "wall travel are recorded there), not from a snapshot ({})", st.description));
    const Protocol p(c_);
    if (!(st.time < p.end()))
      throw InputError(fmt::format("initial.resume = true: the state of {} is at t = {:.6g} s, at or after the end of this "
                                   "run ({:.6g} s): nothing is left to run", st.description, st.time, p.end()));
    const long stage = st.stage.value_or(-1);
    if (stage >= static_cast<long>(p.stages().size()))
      throw InputError(fmt::format("initial.resume = true: {} was written in stage {}; this case has {} stages",
                                   st.description, stage + 1, p.stages().size()));
    set_start_time(st.time, st.wall_travel.value_or(0.0), stage, st.stage_start.value_or(0.0));
    initial_note_ += fmt::format(", resumed at t = {:.6g} s", st.time);
  }
}

// Steady solve with grid sequencing: the solution on the scene's next coarser grid (itself found
// the same way) is prolonged as the first guess, so Newton needs a few iterations on the fine
// grid instead of many from the estimate.
Simulation::Sequenced Simulation::steady_sequenced(const GridSize& g, Form form, const SceneGrid& sg,
                                                   const AntiPlaneModel& model) const {
  Sequenced out;
  std::vector<double> start = sg.y0;
  std::string coarse_path;
  SolverStats coarse_stats;
  if (const auto gc = scene_->coarser(g)) {
    const SceneGrid sc = scene_->discretize(*gc, form);
    auto mc = std::make_unique<AntiPlaneModel>(sc.spec);
    Sequenced rc = steady_sequenced(*gc, form, sc, *mc);
    coarse_path = rc.path;
    coarse_stats = rc.r.stats;
    start = prolong(*mc, rc.r.y, model);
    out.levels = std::move(rc.levels);
    out.levels.push_back({std::move(mc), std::move(rc.r.y)});
  }
  // From a prolonged coarse solution Newton starts O(h^2) close: on a 2D grid, where the sparse
  // factorisation is most of the cost, one factorisation serves several iterations (modified
  // Newton; exact Newton again if it stalls). Split-bottom 240 x 120: 3 factorisations on the
  // finest level -> 1, solve 1.87 s -> 1.22 s. A banded 1D factorisation costs what a residual
  // does, so 1D stays exact.
  KinsolOptions kopt = kopt_;
  if (!coarse_path.empty() && g.two_d()) kopt.max_setup_calls = kSequencedSetupCalls;
  if (steady_progress_) {
    steady_progress_->level = g.name();
    steady_progress_->levels = coarse_path.empty() ? "coarsest" : "from the coarser level";
  }
  out.r = finish_level(model, start, sg, kopt, c_.material.t0, coarse_path, coarse_stats, out.path);
  return out;
}

void Simulation::solve_steady() {
  // Where the case fixes the stress ratio, the linear stability of g = 0 decides before any solve
  // (docs/model.md section 6): at or below the onset the dynamic form has no flowing steady state.
  const bool dynamic_solve = c_.form == Form::dynamic || c_.solver.reduced_start == ReducedStart::dynamic;
  if (dynamic_solve && grid_->onset_lambda <= 0.0)
    throw SolverError(fmt::format("no flowing steady state: g = 0 is linearly stable on this grid (leading growth rate "
                                  "{:.3g}/t0 <= 0 of the linearised fluidity equation), so it is the only steady state "
                                  "of the dynamic form; nothing was solved",
                                  grid_->onset_lambda),
                      0, 0.0, scene_->no_flow_advice(""));
  KinsolResult r;
  try {
    if (c_.form == Form::reduced && c_.solver.reduced_start == ReducedStart::dynamic) {
      // The reduced form's kink at mu = mu_s makes Newton harder than on the dynamic form; the
      // dynamic steady state differs from the reduced one at second order: start from it.
      const SceneGrid sd = scene_->discretize(grid_->size, Form::dynamic);
      const AntiPlaneModel md(sd.spec);
      const Sequenced rd = steady_sequenced(grid_->size, Form::dynamic, sd, md);
      std::string red_path;
      r = steady_solve(*model_, rd.r.y, kopt_, c_.material.t0, &red_path);
      r.stats += rd.r.stats;
      path_ = fmt::format("dynamic form: {}; reduced form from it: {}", rd.path, red_path);
    } else {
      if (y0_given_) {
        // a given state (a restart) is its own first guess: no coarser levels before it
        SceneGrid sg = *grid_;
        sg.y0 = y0_;
        sg.initial_desc = initial_note_.empty() ? "the given state" : initial_note_;
        sg.y0_is_estimate = false;
        r = finish_level(*model_, y0_, sg, kopt_, c_.material.t0, "", SolverStats{}, path_);
      } else {
        Sequenced s = steady_sequenced(grid_->size, c_.form, *grid_, *model_);
        r = std::move(s.r);
        path_ = s.path;
        levels_ = std::move(s.levels);
      }
    }
  } catch (const SolverError& e) {
    if (std::string_view(e.what()).starts_with("no flowing steady state"))
      throw SolverError(e.what(), e.flag(), e.time(), scene_->no_flow_advice(e.advice()));
    throw;
  }
  y_ = r.y;
  kin_stats_ = r.stats;
  if (steady_progress_)
    steady_progress_->line.show(fmt::format("ngf: steady solve done on {}, {} residual evaluations, {:.1f} s",
                                            grid_->size.name(), steady_progress_->evals, steady_progress_->line.elapsed()),
                                true);
  // (above the onset of a stress-fixed scene a converged state is the flow, however weak)
  if (!(grid_->onset_lambda > 0.0) && max_log_g(y_.data(), model_->size()) < arrest_log_g_)
    throw SolverError("the steady solve landed on g = 0 (no flow): max g is below solver.arrest_ratio times "
                      "the nominal fluidity",
                      0, 0.0, scene_->no_flow_advice("the scene is below its flow onset; run mode = "
                                                     "\"transient-to-steady\" to confirm the arrest"));
  state_ = EndState::steady;
}

namespace {

// Output times of stage [t, end) of a run: the listed solver.output_times inside it, or (a
// scheduled run without them) n_out log-spaced times after the stage's start, up to its end; the
// start and the end are recorded in any case (as the stage's first and last entries).
std::vector<double> stage_outputs(const CaseConfig& c, const IdaOptions& iopt, bool scheduled, double stage_start,
                                  double t, double end) {
  std::vector<double> out;
  if (!scheduled || !c.solver.output_times.empty()) {
    for (double to : iopt.output_times)
      if (to > t && to < end) out.push_back(to);
    return out;
  }
  const double d = end - stage_start;
  const long n = c.solver.n_out;
  const double first = std::min(1e-3 * c.material.t0, d / n);
  for (long k = 0; k + 1 < n; ++k) {
    const double to = stage_start + first * std::pow(d / first, static_cast<double>(k) / (n - 1));
    if (to > t && to < end) out.push_back(to);
  }
  return out;
}

}  // namespace

void Simulation::solve_transient() {
  IdaOptions iopt = ida_options(c_);
  // Transient-to-steady with the polish: the end state is KINSOL's, verified to ftol, and the IDA
  // path has only to lead there; ln g is then held against the scene's nominal fluidity as w is
  // against the wall speed (IdaOptions::g_scale): a cell far below it gets no relative accuracy
  // rtol on its g, which hardly moves w (w keeps its own tolerance). Every other transient keeps
  // the absolute tolerance on ln g: a growth phase is its subject (the chute onset test measures
  // the growth rate of g from 1e-20 1/s to 6e-5; with g_scale IDA fails there, g being 1e19 times
  // below its scale, its ln g held to 0.1 only), and so are a protocol's stages.
  const bool polished = c_.mode == Mode::transient_to_steady && c_.solver.polish;
  if (polished && !schedule_stages(c_).size()) iopt.g_scale = grid_->g_nominal;
  protocol_ = std::make_unique<Protocol>(c_);
  loads_ = std::make_unique<ProtocolLoads>(c_, *protocol_, *model_);
  const ScheduledSystem sys(*model_, *loads_);
  const auto& stages = protocol_->stages();
  // the observers keep a pointer to the loop until the result is collected
  loop_ = std::make_unique<TimeLoop>(TimeLoop{*model_, &loads_->scene(), c_.material.t0, protocol_->end(), false, 0, 1,
                                              "", Entry::requested, 0.0, {}});
  loop_->scheduled = protocol_->scheduled();
  loop_->stages = stages.size();
  std::vector<std::shared_ptr<Observer>> obs{std::make_shared<SeriesRecorder>()};
  if (c_.output.snapshots) obs.push_back(std::make_shared<SnapshotRecorder>());
  if (progress_) obs.push_back(std::make_shared<ProgressReporter>());
  obs.insert(obs.end(), observers_.begin(), observers_.end());
  observers_ = obs;
  for (auto& o : observers_) o->begin(*loop_);
  // At output times between IDA's steps y is IDA's interpolant, w and ln g taken separately, and
  // even at a step w meets momentum balance only to IDA's Newton tolerance; where a wall flux rests
  // on a tiny velocity difference (a thin wall cell, a layer starting from rest) either error is a
  // large one in the wall stress. Every state the observers record is therefore made consistent:
  // w solved from momentum balance for the g of that state (linear in w, one tridiagonal solve in 1D),
  // with the loads of its moment.
  std::vector<double> yc;
  auto consistent = [&](double t, const double* y) {
    loads_->at(t);
    yc.assign(y, y + model_->size());
    model_->solve_momentum(yc.data());
    return yc.data();
  };
  // The travel of the driving wall, its velocity integrated by the trapezoidal rule over IDA's
  // steps (exact for a prescribed speed: it is linear within a stage, and no step crosses one).
  double travel = travel_start_, t_prev = t_begin_, v_prev = 0.0;
  auto drive_velocity = [&](double t, const double* y) {
    loads_->at(t);
    return loads_->scene().drive_velocity(*model_, y);
  };
  auto record = [&](Entry kind, double t, const double* y, const double* yp) {
    const double* ys = consistent(t, y);
    loop_->entry = kind;
    loop_->travel = travel + 0.5 * (v_prev + drive_velocity(t, ys)) * (t - t_prev);
    loop_->drive = loads_->values();
    loop_->scene = &loads_->scene();
    for (auto& o : observers_) o->at_output(t, ys, yp);
  };

  IdaSession session(sys, iopt);
  // Hand-over (the last stage of a transient-to-steady run with the polish): Newton converges from
  // far before the detector's ss_tol, so KINSOL is tried from IDA's state once the steady measure
  // falls below solver.handover, and after a failed try (the run goes on) each time it has fallen
  // by another factor sqrt(10), down to ss_tol, where the detector and the polish take over as
  // before. A try counts only if it converges (the verified residual <= ftol) to a flowing state
  // (not the g = 0 collapse): it lands on the polished steady state of the detector path
  // (split-bottom 120 x 60: at t = 1.2 s instead of 346 s, IDA steps 760 -> 183, the end state the
  // same to 1e-9 in ln g and 7e-11 in w / w_wall). The series end at the hand-over time;
  // polish_change is the change from the hand-over state. solver.handover = 0: the detector only.
  std::optional<KinsolResult> handed;
  SolverStats tries;
  std::vector<double> y = y0_;
  double t = t_begin_;
  bool arrested = false, steady = false, user_stop = false;
  stage_report_ = nlohmann::json::array();
  std::vector<double> st_start, st_end, st_steady, st_reason;
  const auto wall_start = std::chrono::steady_clock::now();
  auto last_checkpoint = wall_start;
  long steps = 0;
  // A resumed run starts in the stage and at the stage start its checkpoint recorded; a stage that
  // ends early (until steady) moves the later ones by as much (each lasts its duration).
  std::size_t k_first = resume_stage_ >= 0 ? static_cast<std::size_t>(resume_stage_) : protocol_->stage_at(t);
  double stage_start = resume_stage_ >= 0 ? resume_stage_start_ : stages[k_first].start;
  for (std::size_t k = k_first; k < stages.size(); ++k) {
    const StagePlan& st = stages[k];
    if (k > k_first) stage_start = t;
    const double stage_end = stage_start + (st.end - st.start);
    loads_->enter(k, stage_start, t);
    loop_->stage = k;
    loop_->stage_name = st.name;
    // the listed output times belong to the plan; the log-spaced ones to the stage as it runs
    const std::vector<double> outs = stage_outputs(c_, iopt, protocol_->scheduled(), stage_start, t, stage_end);
    // consistent initial values with the stage's loads: a step of a wall speed moves w at once
    // (g is continuous), solved exactly: w from momentum balance, then y' of ln g
    session.start(t, y, outs.empty() ? stage_end : outs.front(), [&](double* yy) {
      loads_->at(t);
      model_->solve_momentum(yy);
    });
    v_prev = drive_velocity(t, session.y());
    t_prev = t;
    loop_->travel = travel;
    // Every stage of a schedule records its start; a run without one records t = 0 only where the
    // output times ask for it (listed solver.output_times need not start at 0).
    const bool start_asked = !iopt.output_times.empty() && iopt.output_times.front() <= t;
    if (protocol_->scheduled() || start_asked) record(Entry::stage_start, t, session.y(), session.yp());
    const long steps_before = session.stats().steps;
    // The arrest level of the stage: as for the initial state, at least three decades below the
    // fluidity it starts with, so that a drive restarting after a pause (g decayed by decades) is
    // not taken for an arrest before the fluidity regrows.
    const double stage_arrest = std::min(arrest_log_g_, max_log_g(session.y(), model_->size()) - std::log(1e3));
    double t_steady = NAN;
    bool stage_steady = false;
    const bool last = k + 1 == stages.size();
    double handover = polished && last && c_.solver.handover > c_.solver.ss_tol ? c_.solver.handover : 0.0;
    auto on_output = [&](double to, const double* yo, const double* ypo) { record(Entry::requested, to, yo, ypo); };
    auto monitor = [&](double ts, const double* ys, const double* yps) {
      const double v = drive_velocity(ts, ys);
      travel += 0.5 * (v_prev + v) * (ts - t_prev);
      v_prev = v;
      t_prev = ts;
      loop_->travel = travel;
      ++steps;
      bool stop = false;
      for (auto& o : observers_) stop = o->after_step(ts, ys, yps) || stop;
      if (stop) user_stop = true;
      if (std::isnan(t_steady) && steady_measure(yps, model_->size(), c_.material.t0) < c_.solver.ss_tol) {
        t_steady = ts;
        if (st.until_steady) stage_steady = stop = true;
      }
      // with the drive off the fluidity decays by design (docs/model.md section 9): no arrest then
      if (!st.drive_off && max_log_g(ys, model_->size()) < stage_arrest) arrested = stop = true;
      maybe_checkpoint(ts, ys, travel, k, stage_start, steps, last_checkpoint);
      if (stop || handover <= c_.solver.ss_tol || steady_measure(yps, model_->size(), c_.material.t0) >= handover)
        return stop;
      KinsolOptions ko = kopt_;
      ko.ftol = kHandoverAim * kopt_.ftol;
      ko.chunks = kHandoverChunks;
      ko.chunk_drop = kHandoverDrop;
      loads_->at(ts);
      KinsolResult kr = kinsol_solve(*model_, std::vector<double>(ys, ys + model_->size()), ko);
      tries += kr.stats;
      kr.converged = kr.residual_norm <= kopt_.ftol;
      if (kr.converged && max_log_g(kr.y.data(), model_->size()) >= stage_arrest) {
        handed = std::move(kr);
        stage_steady = true;
        if (std::isnan(t_steady)) t_steady = ts;  // the steady state, reached by KINSOL from here
        return true;
      }
      handover /= kHandoverStep;
      return false;
    };
    const bool stopped = session.advance(stage_end, outs, on_output, monitor);
    t = session.t();
    y.assign(session.y(), session.y() + session.size());
    record(stopped ? Entry::stop : Entry::stage_end, t, session.y(), session.yp());
    const std::string reason = arrested ? "arrest" : stage_steady ? "steady" : user_stop ? "stopped" : "duration";
    nlohmann::json js = {{"name", st.name},           {"start_s", stage_start},   {"end_s", t},
                         {"planned_end_s", stage_end}, {"end_reason", reason},    {"until_steady", st.until_steady},
                         {"wall_travel", loop_->travel}, {"ida_steps", session.stats().steps - steps_before}};
    if (!std::isnan(t_steady)) js["time_to_steady_s"] = t_steady - stage_start;
    js["drive_from"] = st.from;
    js["drive_to"] = loads_->values();
    stage_report_.push_back(js);
    st_start.push_back(stage_start);
    st_end.push_back(t);
    st_steady.push_back(std::isnan(t_steady) ? -1.0 : t_steady - stage_start);
    st_reason.push_back(reason == "duration" ? 0.0 : reason == "steady" ? 1.0 : reason == "arrest" ? 2.0 : 3.0);
    if (arrested || user_stop) break;
    if (stage_steady && k + 1 == stages.size()) steady = true;
  }
  stage_data_ = {{"start_s", "s", st_start}, {"end_s", "s", st_end}, {"time_to_steady_s", "s", st_steady},
                 {"end_reason", "1", st_reason}};
  const double* ye = consistent(t, y.data());
  for (auto& o : observers_) o->end(t, ye, session.yp());
  ida_stats_ = session.stats();
  // (the tries ran inside IDA's loop: their time is KINSOL's)
  ida_stats_.wall_seconds -= tries.wall_seconds;
  kin_stats_ = tries;
  // A state that the KINSOL polish takes over starts from IDA's own (its Newton iteration is
  // what the polish continues); every other end state is the consistent one.
  y_ = polished ? y : yc;
  y_ida_ = y;
  t_final_ = t;
  travel_final_ = loop_->travel;
  // a user observer that stops the run (ngf check's steady detector) ends it as steady would
  if (user_stop && !arrested && c_.mode == Mode::transient_to_steady) steady = true;
  if (handed) handed->stats = tries;
  finish_transient(t, arrested, steady, handed ? &*handed : nullptr);
}

// A checkpoint: the state, time, stage and travel of a transient, in the layout of a result
// (so initial.kind = "file" reads it), every output.checkpoint_steps steps or checkpoint_s seconds.
void Simulation::maybe_checkpoint(double t, const double* y, double travel, std::size_t stage, double stage_start,
                                  long steps, std::chrono::steady_clock::time_point& last) const {
  if (checkpoint_path_.empty()) return;
  const long every = c_.output.checkpoint_steps;
  const double every_s = c_.output.checkpoint_s;
  const auto now = std::chrono::steady_clock::now();
  const bool by_steps = every > 0 && steps % every == 0;
  const bool by_time = every_s > 0.0 && std::chrono::duration<double>(now - last).count() >= every_s;
  if (!by_steps && !by_time) return;
  last = now;
  std::vector<double> ys(y, y + model_->size());
  loads_->at(t);
  model_->solve_momentum(ys.data());
  write_checkpoint(checkpoint_path_, ys, t, travel, stage, stage_start);
}

void Simulation::write_checkpoint(const std::string& path, const std::vector<double>& y, double t, double travel,
                                  std::size_t stage, double stage_start) const {
  ResultData d;
  const int n = model_->cells();
  std::vector<double> w(n), g(n);
  for (int c = 0; c < n; ++c) {
    w[c] = y[AntiPlaneModel::iw(c)];
    g[c] = std::exp(y[AntiPlaneModel::iu(c)]);
  }
  d.string_attrs["ngf_version"] = ngf::version;
  d.string_attrs["scene"] = to_string(c_.scene);
  d.string_attrs["kind"] = "checkpoint";
  d.string_attrs["w_name"] = scene_->w_name();
  d.string_attrs["w_unit"] = scene_->w_unit();
  d.double_attrs["t_final"] = t;
  d.double_attrs["wall_travel"] = travel;
  d.int_attrs["stage"] = static_cast<long>(stage);
  d.double_attrs["stage_start"] = stage_start;
  if (model_->one_dimensional()) {
    d.centres = model_->x_axis().centres();
    d.faces = model_->x_axis().faces();
  } else {
    d.grid = {{"r_centres", "m", model_->x_axis().centres()}, {"z_centres", "m", model_->y_axis().centres()},
              {"r_faces", "m", model_->x_axis().faces()}, {"z_faces", "m", model_->y_axis().faces()}};
    d.field_shape = {static_cast<std::size_t>(model_->ny()), static_cast<std::size_t>(model_->nx())};
  }
  d.fields = {{"w", scene_->w_unit(), w}, {"g", "1/s", g}};
  d.case_text = resolved_case();
  try {
    write_hdf5(path, d);
  } catch (const std::exception& e) {
    throw InputError(fmt::format("cannot write the checkpoint {}: {}", path, e.what()));
  }
}

// The end of a transient run: the state reached; for transient-to-steady, a run that did not
// reach the detector is refused, and the state polished with KINSOL when solver.polish is set
// (the largest changes of w, in units of the velocity scale, and of ln g are reported).
void Simulation::finish_transient(double t, bool arrested, bool steady, const KinsolResult* handed) {
  const std::string stages =
      protocol_ && protocol_->scheduled()
          ? fmt::format(" through {} stage{}", stage_report_.size(), stage_report_.size() == 1 ? "" : "s")
          : "";
  if (arrested) {
    state_ = EndState::arrested;
    path_ = fmt::format("IDA{} to t = {:.6g} s; g collapsed towards 0 (arrest)", stages, t);
    return;
  }
  if (c_.mode != Mode::transient_to_steady) {
    state_ = EndState::transient;
    path_ = fmt::format("IDA{} to t = {:.6g} s", stages, t);
    if (!initial_note_.empty()) path_ += " (" + initial_note_ + ")";
    return;
  }
  if (!steady)
    throw SolverError(fmt::format("no steady state by t = {:.6g} s: the steady measure max|t0 dg/dt|/g stayed above "
                                  "solver.ss_tol = {:.3g}",
                                  t, c_.solver.ss_tol),
                      0, t,
                      protocol_ && protocol_->scheduled()
                          ? "lengthen the last stage of the schedule (its duration is the cap), or loosen solver.ss_tol"
                          : "raise solver.t_end, or loosen solver.ss_tol");
  path_ = handed ? fmt::format("IDA{} to t = {:.6g} s (steady measure below solver.handover), KINSOL from there", stages, t)
                 : fmt::format("IDA{} to steady state at t = {:.6g} s", stages, t);
  if (!initial_note_.empty()) path_ += " (" + initial_note_ + ")";
  if (c_.solver.polish) {
    const KinsolResult k = handed ? *handed : kinsol_solve(*model_, y_, kopt_);
    if (!handed) kin_stats_ += k.stats;
    if (!k.converged)
      throw SolverError(fmt::format("KINSOL polish of the detected steady state did not converge (flag {}, residual {:.3g})",
                                    k.flag, k.residual_norm),
                        k.flag, t, "tighten solver.ss_tol so that the transient gets closer to steady state");
    std::vector<double> scale(model_->size());
    model_->unknown_scales(scale.data());
    polish_dw_ = 0.0;
    polish_dlng_ = 0.0;
    for (std::size_t i = 0; i + 1 < y_.size(); i += 2) {
      polish_dw_ = std::max(polish_dw_, std::abs(k.y[i] - y_[i]) / scale[i]);
      polish_dlng_ = std::max(polish_dlng_, std::abs(k.y[i + 1] - y_[i + 1]));
    }
    y_ = k.y;
    if (!handed) path_ += " + KINSOL polish";
  }
  state_ = EndState::steady;
}

void Simulation::solve() {
  setup();
  if (solved_) return;
  if (c_.mode == Mode::steady) solve_steady();
  else solve_transient();
  seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start_).count();
  solved_ = true;
}

// Residual tolerance of a final state: solver.ftol, or for an unpolished steady state found by
// IDA 2 ss_tol + rtol + atol (the detector's level plus IDA's tolerance; IDA meets the latter in
// a weighted RMS norm, so keep rtol at ss_tol / 10 or below).
double Simulation::residual_tolerance() const {
  double tol = c_.solver.ftol;
  if (c_.mode == Mode::transient_to_steady && !c_.solver.polish)
    tol = std::max(tol, 2.0 * c_.solver.ss_tol + c_.solver.rtol + c_.solver.atol);
  return tol;
}

void Simulation::verify() {
  solve();
  if (verified_) return;
  if (!all_finite(y_)) throw SolverError("the final state has non-finite values", 0, t_final_, "report this case");
  res_norm_ = steady_residual_norm(*model_, y_);
  res_tol_ = residual_tolerance();
  if (state_ == EndState::steady && !converged()) {
    const bool unpolished = c_.mode == Mode::transient_to_steady && !c_.solver.polish;
    throw SolverError(fmt::format("the final state fails the residual check: {:.3g} > {:.3g}", res_norm_, res_tol_), 0,
                      t_final_,
                      unpolished ? "without the polish the detected state is accepted within 2 ss_tol + rtol + atol, and "
                                   "IDA meets its tolerances in a weighted RMS norm only: set solver.rtol to ss_tol / 10 "
                                   "or below, or solver.polish = true"
                                 : "report this case");
  }
  verified_ = true;
}

void Simulation::fill_summary(nlohmann::json& s, double seconds) const {
  s["ngf_version"] = ngf::version;
  s["case"] = c_.name;
  s["scene"] = to_string(c_.scene);
  s["form"] = to_string(c_.form);
  s["mode"] = to_string(c_.mode);
  s["state"] = to_string(state_);
  s["converged"] = converged();
  if (c_.mode != Mode::steady) {
    s["end_time_reached"] = state_ == EndState::transient;
    s["t_final_s"] = t_final_;
  }
  s["flowing"] = state_ != EndState::arrested;
  s["residual_max_norm"] = res_norm_;
  s["residual_tolerance"] = res_tol_;
  s["solve_path"] = path_;
  s["solve_wall_time_s"] = seconds;
  s["w_name"] = scene_->w_name();
  s["w_unit"] = scene_->w_unit();
  // (polish_dw is in units of the velocity scale, the nominal wall speed)
  if (!std::isnan(polish_dw_)) s["polish_change"] = {{"max_dw_over_w_scale", polish_dw_}, {"max_dln_g", polish_dlng_}};
  s["stats"] = {{"ida", stats_json(ida_stats_)}, {"kinsol", stats_json(kin_stats_)}};
}

void Simulation::fill_data(ResultData& d, const Fields& f, double seconds) const {
  const int n = model_->cells();
  const double ww = report_scene().w_wall(*model_, y_);
  std::vector<double> w_norm(n);
  for (int k = 0; k < n; ++k) w_norm[k] = f.w[k] / ww;
  d.string_attrs["ngf_version"] = ngf::version;
  d.string_attrs["scene"] = to_string(c_.scene);
  d.string_attrs["form"] = to_string(c_.form);
  d.string_attrs["mode"] = to_string(c_.mode);
  d.string_attrs["w_name"] = scene_->w_name();
  d.string_attrs["w_unit"] = scene_->w_unit();
  d.string_attrs["state"] = to_string(state_);
  d.string_attrs["solve_path"] = path_;
  d.double_attrs["w_wall"] = ww;
  d.double_attrs["mu_s"] = c_.material.mu_s;
  d.double_attrs["residual_max_norm"] = res_norm_;
  d.int_attrs["converged"] = converged() ? 1 : 0;
  // /fields is the KINSOL-polished state, not the last /series entry (docs/output.md)
  if (c_.mode != Mode::steady) d.int_attrs["polished"] = std::isnan(polish_dw_) ? 0 : 1;
  d.fields = {{"w", scene_->w_unit(), f.w}, {"w_norm", "1", w_norm},  {"g", "1/s", f.g},  {"mu", "1", f.mu},
              {"P", "Pa", model_->spec().P},  {"gdot", "1/s", f.gdot}, {"I", "1", f.I},    {"xi", "m", f.xi},
              {"g_loc", "1/s", f.g_loc}};
  for (const auto& o : observers_) o->write(d);
  d.stats = {{"ida_steps", double(ida_stats_.steps)},
             {"ida_residual_evals", double(ida_stats_.residual_evals)},
             {"ida_jacobian_evals", double(ida_stats_.jacobian_evals)},
             {"ida_newton_iters", double(ida_stats_.newton_iters)},
             {"kinsol_newton_iters", double(kin_stats_.newton_iters)},
             {"kinsol_residual_evals", double(kin_stats_.residual_evals)},
             {"kinsol_jacobian_evals", double(kin_stats_.jacobian_evals)},
             {"solve_wall_time_s", seconds}};
}

namespace {
bool finite_json(const nlohmann::json& v) {
  if (v.is_number_float()) return std::isfinite(v.get<double>());
  if (v.is_structured())
    for (const auto& e : v)
      if (!finite_json(e)) return false;
  return true;
}

// No output passed off as a result may hold a non-finite value.
void check_outputs_finite(const ResultData& data, const nlohmann::json& summary, double t_final) {
  for (const auto* group : {&data.fields, &data.local, &data.series_scalars, &data.series_fields})
    for (const auto& fld : *group)
      if (!all_finite(fld.values))
        throw SolverError("output '" + fld.name + "' has non-finite values; no output written", 0, t_final);
  for (const auto& [k, v] : summary.items())
    if (!finite_json(v)) throw SolverError("summary value '" + k + "' is not finite; no output written", 0, t_final);
}
}  // namespace

// The scene the final state is reported with: the case's, or under a schedule the scene at the
// values of the end, its drive at the case's value where the end has the drive off (the
// velocities are then normalised by the case's drive, not by 0).
const Scene& Simulation::report_scene() const {
  if (!protocol_ || !protocol_->scheduled()) return *scene_;
  if (!report_scene_) {
    DriveValues v = loads_->values();
    const std::string& drive = protocol_->keys().front();
    if (v.at(drive) == 0.0) v[drive] = schedule_value(c_, drive);
    CaseConfig plain = c_;
    plain.schedule = {};
    report_scene_ = Scene::create(with_schedule_values(plain, v));
  }
  return *report_scene_;
}

RunResult Simulation::collect() {
  verify();
  RunResult out;
  out.y = y_;
  out.state = state_;
  out.converged = converged();
  fill_summary(out.summary, seconds_);
  const Fields f = model_->fields(y_.data());
  fill_data(out.data, f, seconds_);
  ReportContext ctx;
  ctx.fields = &f;
  ctx.levels = &levels_;
  report_scene().report(*model_, y_, ctx, out.summary, out.data);
  if (protocol_ && protocol_->scheduled()) {
    out.summary["stages"] = stage_report_;
    out.data.stages = stage_data_;
  }
  if (c_.mode != Mode::steady) {
    out.summary["wall_travel"] = travel_final_;
    out.data.double_attrs["t_final"] = t_final_;
    out.data.double_attrs["wall_travel"] = travel_final_;
  }
  out.resolved_case = resolved_case();
  out.data.case_text = out.resolved_case;
  check_outputs_finite(out.data, out.summary, t_final_);
  return out;
}

RunResult Simulation::run() {
  setup();
  solve();
  verify();
  return collect();
}

}  // namespace ngf
