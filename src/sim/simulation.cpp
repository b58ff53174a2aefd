// The Simulation (see include/ngf/sim/simulation.hpp): one life cycle for every scene.
#include "ngf/sim/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/core.h>
#include <string_view>

#include "ngf/errors.hpp"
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
  if (!y0_given_) y0_ = grid_->y0;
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
  set_up_ = true;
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
        sg.initial_desc = "the given state";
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
  // (above the onset of a stress-fixed scene a converged state is the flow, however weak)
  if (!(grid_->onset_lambda > 0.0) && max_log_g(y_.data(), model_->size()) < arrest_log_g_)
    throw SolverError("the steady solve landed on g = 0 (no flow): max g is below solver.arrest_ratio times "
                      "the nominal fluidity",
                      0, 0.0, scene_->no_flow_advice("the scene is below its flow onset; run mode = "
                                                     "\"transient-to-steady\" to confirm the arrest"));
  state_ = EndState::steady;
}

void Simulation::solve_transient() {
  const IdaOptions iopt = ida_options(c_);
  // the observers keep a pointer to the loop until the result is collected
  loop_ = std::make_unique<TimeLoop>(TimeLoop{*model_, *scene_, c_.material.t0, iopt.t_end});
  auto arrest = std::make_shared<ArrestGuard>(arrest_log_g_);
  auto detector = std::make_shared<SteadyDetector>(c_.solver.ss_tol);
  std::vector<std::shared_ptr<Observer>> obs{arrest};
  if (c_.mode == Mode::transient_to_steady) obs.push_back(detector);
  obs.push_back(std::make_shared<SeriesRecorder>());
  if (c_.output.snapshots) obs.push_back(std::make_shared<SnapshotRecorder>());
  if (progress_) obs.push_back(std::make_shared<ProgressReporter>());
  obs.insert(obs.end(), observers_.begin(), observers_.end());
  observers_ = obs;
  for (auto& o : observers_) o->begin(*loop_);
  // At output times between IDA's steps y is IDA's interpolant, w and ln g taken separately, and
  // even at a step w meets momentum balance only to IDA's Newton tolerance; where a wall flux rests
  // on a tiny velocity difference (a thin wall cell, a layer starting from rest) either error is a
  // large one in the wall stress. Every state the observers record is therefore made consistent:
  // w solved from momentum balance for the g of that state (linear in w, one tridiagonal solve in 1D).
  std::vector<double> yc;
  auto consistent = [&](const double* y) {
    yc.assign(y, y + model_->size());
    model_->solve_momentum(yc.data());
    return yc.data();
  };
  auto on_output = [&](double t, const double* y, const double* yp) {
    const double* ys = consistent(y);
    for (auto& o : observers_) o->at_output(t, ys, yp);
  };
  auto monitor = [&](double t, const double* y, const double* yp) {
    bool stop = false;
    for (auto& o : observers_) stop = o->after_step(t, y, yp) || stop;
    return stop;
  };
  const IdaResult r = integrate(*model_, y0_, iopt, on_output, monitor);
  consistent(r.y.data());
  for (auto& o : observers_) o->end(r.t, yc.data(), r.yp.data());
  ida_stats_ = r.stats;
  // A state that the KINSOL polish takes over starts from IDA's own (its Newton iteration is
  // what the polish continues); every other end state is the consistent one.
  const bool polished = c_.mode == Mode::transient_to_steady && c_.solver.polish;
  y_ = polished ? r.y : yc;
  y_ida_ = r.y;
  t_final_ = r.t;
  finish_transient(r, arrest->fired(), detector->fired());
}

// The end of a transient run: the state reached; for transient-to-steady, a run that did not
// reach the detector is refused, and the state polished with KINSOL when solver.polish is set
// (the largest changes of w, in units of the velocity scale, and of ln g are reported).
void Simulation::finish_transient(const IdaResult& r, bool arrested, bool steady) {
  if (arrested) {
    state_ = EndState::arrested;
    path_ = fmt::format("IDA to t = {:.6g} s; g collapsed towards 0 (arrest)", r.t);
    return;
  }
  if (c_.mode != Mode::transient_to_steady) {
    state_ = EndState::transient;
    path_ = fmt::format("IDA to t = {:.6g} s", r.t);
    return;
  }
  if (!steady)
    throw SolverError(fmt::format("no steady state by t = {:.6g} s: the steady measure max|t0 dg/dt|/g stayed above "
                                  "solver.ss_tol = {:.3g}",
                                  r.t, c_.solver.ss_tol),
                      0, r.t, "raise solver.t_end, or loosen solver.ss_tol");
  path_ = fmt::format("IDA to steady state at t = {:.6g} s", r.t);
  if (c_.solver.polish) {
    const KinsolResult k = kinsol_solve(*model_, y_, kopt_);
    kin_stats_ = k.stats;
    if (!k.converged)
      throw SolverError(fmt::format("KINSOL polish of the detected steady state did not converge (flag {}, residual {:.3g})",
                                    k.flag, k.residual_norm),
                        k.flag, r.t, "tighten solver.ss_tol so that the transient gets closer to steady state");
    std::vector<double> scale(model_->size());
    model_->unknown_scales(scale.data());
    polish_dw_ = 0.0;
    polish_dlng_ = 0.0;
    for (std::size_t i = 0; i + 1 < y_.size(); i += 2) {
      polish_dw_ = std::max(polish_dw_, std::abs(k.y[i] - y_[i]) / scale[i]);
      polish_dlng_ = std::max(polish_dlng_, std::abs(k.y[i + 1] - y_[i + 1]));
    }
    y_ = k.y;
    path_ += " + KINSOL polish";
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
  const double ww = scene_->w_wall(*model_, y_);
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
  scene_->report(*model_, y_, ctx, out.summary, out.data);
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
