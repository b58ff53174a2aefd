// `ngf check` (see include/ngf/studies/check.hpp).
//
// Stages (each a Simulation of a copy of the case, so each uses exactly the solve path of `ngf run`):
//   1 "ida":     case.mode = transient-to-steady, solver.polish = true (IDA until the steady-state
//                detector fires, then a KINSOL polish), form dynamic;
//   2 "kinsol":  case.mode = steady, form dynamic (direct KINSOL, grid sequencing as configured);
//   3 "reduced": case.mode = steady, form reduced;
//   4 stability (check.stability): IDA restarted from the state of stage 2 with ln g perturbed by
//                check.perturbation times a smooth pattern, stopped when the steady measure falls
//                below solver.ss_tol, then polished by KINSOL.
// A stage that throws SolverError is reported as failed (the check fails); InputError propagates.
// A series case (series.key set) is checked on its first member (series.values[0]).
//
// Assertions:
//  * 1 vs 2 (numerics): max |w1 - w2| / |w_wall| and max |g1 - g2| / max g2 below tol_12, and every
//    asserted summary scalar within tol_scalar (relative; w_norm probe values absolute, probe g
//    relative to max g as the field). Both states are KINSOL-verified steady states of the same
//    discrete equations (scaled residual <= solver.ftol), so their fields differ by about ftol
//    times the condition number of the Jacobian: tol_12 = max(1e-6, 1e4 * solver.ftol) (1e-6 at
//    the default ftol 1e-10). The reported scalars must agree better, tol_scalar = max(1e-8,
//    100 * solver.ftol): the wall stress, torque and flow rate come from fluxes that the momentum
//    balance carries from the best-determined face (AntiPlaneModel::boundary_fluxes), not from a
//    thin wall cell. The erf band fit and the torque imbalance (a round-off-level number) are
//    reported but not asserted.
//  * 2 vs 3 (physics): max |w2 - w3| / |w_wall| <= check.max_dw_forms and max |g2 - g3| / max g2 <=
//    check.max_dg_forms, only where the case sets a bound (default nan: reported, not part of the
//    verdict, since the forms differ by physics and near the split of the split-bottom cell the
//    difference grows with refinement); where each is largest, with the validity there, and the
//    largest differences inside and outside the region where the linearisation holds.
//  * stability: the restart reaches the steady detector (no collapse to g = 0, no run-away), its end
//    state is closer to the steady state than the initial perturbation was, and its KINSOL polish
//    lands on the steady state of stage 2 within tol_12.
// Validity of the linearisation, on the dynamic solution of stage 2, per cell:
//  * validity (the relative residual of the reduced equation): |R_red - R_dyn| / (|mu_s - mu| +
//    b I^alpha), where R_* are the local terms of the fluidity rows (rheology::fluidity_local_term)
//    evaluated with the mu and I of the dynamic solution; since the dynamic row vanishes there,
//    |R_red - R_dyn| is the reduced row's residual, measured against the size of the local terms;
//  * validity_gloc: |g - g_loc| / g_loc where mu > mu_s; -1 (not applicable) elsewhere, so that the
//    written field holds no NaN.
//  Summarised as the fraction of cells with validity < 0.1.
#include "ngf/studies/check.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <fmt/format.h>
#include <memory>
#include <numbers>

#include "ngf/errors.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/physics/rheology.hpp"
#include "ngf/sim/simulation.hpp"
#include "ngf/sim/protocol.hpp"
#include "ngf/solvers/kinsol_driver.hpp"

namespace ngf {

namespace {

using ojson = nlohmann::ordered_json;

struct Stage {
  std::string name;
  bool ok = false;
  std::string error;
  RunResult out;
  double seconds = 0;
};

Stage run_stage(const std::string& name, const CaseConfig& c) {
  Stage s;
  s.name = name;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    s.out = Simulation(c).run();
    s.ok = s.out.state == EndState::steady && s.out.converged;
    if (!s.ok) s.error = fmt::format("ended in state '{}' (converged = {})", to_string(s.out.state), s.out.converged);
  } catch (const SolverError& e) {
    s.ok = false;
    s.error = e.what();
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

const std::vector<double>* field(const RunResult& r, const std::string& name) {
  for (const auto& f : r.data.fields)
    if (f.name == name) return &f.values;
  return nullptr;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

struct FieldDiff {
  double max_dw = NAN, rms_dw = NAN, max_dg = NAN, rms_dg = NAN;
  std::size_t at_dw = 0, at_dg = 0;  // the cells of the largest differences
  std::vector<double> dw, dg;  // signed, normalised
};

// The position of cell c of a result: 1D {x}, 2D {r, z} (m).
ojson position(const RunResult& r, std::size_t c) {
  const ResultData& d = r.data;
  if (d.field_shape.size() == 2) {
    const std::size_t nx = d.field_shape[1];
    const std::vector<double>* rc = nullptr;
    const std::vector<double>* zc = nullptr;
    for (const auto& g : d.grid) {
      if (g.name == "r_centres") rc = &g.values;
      if (g.name == "z_centres") zc = &g.values;
    }
    if (rc && zc) return {{"r_m", (*rc)[c % nx]}, {"z_m", (*zc)[c / nx]}};
    return {{"cell", c}};
  }
  if (c < d.centres.size()) return {{d.string_attrs.count("coordinate") ? d.string_attrs.at("coordinate") + "_m" : "x_m",
                                     d.centres[c]}};
  return {{"cell", c}};
}

// (a - b) normalised by w_wall and by max g of b.
FieldDiff field_diff(const RunResult& a, const RunResult& b, double w_wall) {
  FieldDiff d;
  const auto &wa = *field(a, "w"), &wb = *field(b, "w"), &ga = *field(a, "g"), &gb = *field(b, "g");
  const double gmax = max_abs(gb);
  const std::size_t n = wa.size();
  d.dw.resize(n);
  d.dg.resize(n);
  double sw = 0, sg = 0;
  d.max_dw = d.max_dg = 0;
  for (std::size_t i = 0; i < n; ++i) {
    d.dw[i] = (wa[i] - wb[i]) / std::abs(w_wall);
    d.dg[i] = (ga[i] - gb[i]) / gmax;
    if (std::abs(d.dw[i]) > d.max_dw) d.max_dw = std::abs(d.dw[i]), d.at_dw = i;
    if (std::abs(d.dg[i]) > d.max_dg) d.max_dg = std::abs(d.dg[i]), d.at_dg = i;
    sw += d.dw[i] * d.dw[i];
    sg += d.dg[i] * d.dg[i];
  }
  d.rms_dw = std::sqrt(sw / n);
  d.rms_dg = std::sqrt(sg / n);
  return d;
}

// Numeric leaves of a summary that describe the solution (not the solve), by dotted path.
void flatten(const nlohmann::json& j, const std::string& prefix, std::vector<std::pair<std::string, double>>& out) {
  static const std::vector<std::string> skip_top = {
      "ngf_version", "residual_max_norm", "residual_tolerance", "solve_wall_time_s", "t_final_s",
      "polish_change", "grid", "stats", "w_wall", "H_m", "R_S_m", "P_top_Pa"};
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) {
      if (prefix.empty() && std::find(skip_top.begin(), skip_top.end(), k) != skip_top.end()) continue;
      if (k.find("richardson") != std::string::npos || k.find("error_estimate") != std::string::npos) continue;
      if (k == "r_over_R_S" || k == "z_over_H" || k == "y_m" || k == "r_m") continue;  // probe positions
      flatten(v, prefix.empty() ? k : prefix + "." + k, out);
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) flatten(j[i], fmt::format("{}[{}]", prefix, i), out);
  } else if (j.is_number()) {
    out.emplace_back(prefix, j.get<double>());
  }
}

// Differences of the common scalars of two summaries (a - b); `tol` > 0: asserted ones are
// checked against it.
ojson scalar_diffs(const nlohmann::json& a, const nlohmann::json& b, double tol, bool& all_ok, double& worst) {
  const double g_ref = b.contains("max_g_per_s") && b["max_g_per_s"].is_number() ? b["max_g_per_s"].get<double>() : 0.0;
  std::vector<std::pair<std::string, double>> fa, fb;
  flatten(a, "", fa);
  flatten(b, "", fb);
  ojson out = ojson::array();
  all_ok = true;
  worst = 0;
  for (const auto& [k, va] : fa) {
    const auto it = std::find_if(fb.begin(), fb.end(), [&](const auto& p) { return p.first == k; });
    if (it == fb.end()) continue;
    const double vb = it->second;
    const bool absolute = k.find("w_norm") != std::string::npos;
    const bool probe_g = k.rfind("probes", 0) == 0 && k.find("g_per_s") != std::string::npos;
    const double den = std::max({std::abs(va), std::abs(vb), probe_g ? g_ref : 0.0, 1e-300});
    const double diff = absolute ? std::abs(va - vb) : (va == vb ? 0.0 : std::abs(va - vb) / den);
    const bool asserted = tol > 0 && k.rfind("band_fit", 0) != 0 && k != "torque_imbalance";
    ojson e = {{"key", k}, {"a", va}, {"b", vb}, {"diff", va - vb}, {absolute ? "abs_diff" : "rel_diff", diff}};
    if (tol > 0) {
      e["asserted"] = asserted;
      if (asserted) {
        const bool ok = diff <= tol;
        e["pass"] = ok;
        all_ok = all_ok && ok;
        worst = std::max(worst, diff);
      }
    }
    out.push_back(e);
  }
  return out;
}


ojson jnum(double v) { return std::isfinite(v) ? ojson(v) : ojson(nullptr); }

constexpr double kStageFtol = 1e-12;  // the dynamic stages' residual target (at most the case's)

// The stability restart (stage 4).
struct Stability {
  bool ran = false, returned = false, collapsed = false, reached_steady = false, polished = false;
  double initial_dist = NAN, end_dist = NAN, end_dw = NAN, polished_dist = NAN, polished_dw = NAN, t_end = NAN;
  long steps = 0;
  std::string message;
};

// IDA restarted from the steady state with ln g perturbed by a smooth pattern, run until the
// steady measure falls below solver.ss_tol (or g collapses), then polished by KINSOL.
Stability stability_check(const CaseConfig& base, const std::vector<double>& y_ss, double w_wall, double eps,
                          double tol) {
  Stability st;
  st.ran = true;
  CaseConfig c = base;
  c.mode = Mode::transient;  // stopped by the detector below; the polish is part of the check
  c.form = Form::dynamic;
  c.output.snapshots = false;
  c.solver.output_times = {c.solver.t_end};
  Simulation sim(c);
  sim.setup();
  const AntiPlaneModel& m = sim.model();
  auto unit = [](const std::vector<double>& faces, double x) { return (x - faces.front()) / (faces.back() - faces.front()); };
  std::vector<double> pattern;  // per cell, in [-1, 1]
  for (int j = 0; j < m.ny(); ++j)
    for (int i = 0; i < m.nx(); ++i) {
      double p = std::cos(std::numbers::pi * unit(m.x_axis().faces(), m.x_axis().centres()[i]));
      if (!m.one_dimensional()) p *= std::cos(std::numbers::pi * unit(m.y_axis().faces(), m.y_axis().centres()[j]));
      pattern.push_back(p);
    }
  const long nc = static_cast<long>(pattern.size());
  std::vector<double> y0 = y_ss;
  for (long k = 0; k < nc; ++k) y0[AntiPlaneModel::iu(k)] += eps * pattern[k];
  auto dist = [&](const std::vector<double>& y, double& dw) {
    double du = 0;
    dw = 0;
    for (long k = 0; k < nc; ++k) {
      du = std::max(du, std::abs(y[AntiPlaneModel::iu(k)] - y_ss[AntiPlaneModel::iu(k)]));
      dw = std::max(dw, std::abs(y[AntiPlaneModel::iw(k)] - y_ss[AntiPlaneModel::iw(k)]) / std::abs(w_wall));
    }
    return du;
  };
  double dw0 = 0;
  st.initial_dist = dist(y0, dw0);
  auto detector = std::make_shared<SteadyDetector>(c.solver.ss_tol);
  sim.add_observer(detector);
  sim.set_initial_state(y0);
  try {
    sim.solve();
    st.t_end = sim.t_final();
    st.steps = sim.ida_stats().steps;
    st.collapsed = sim.end_state() == EndState::arrested;
    st.reached_steady = detector->fired() && !st.collapsed;
    st.end_dist = dist(sim.state(), st.end_dw);
    if (st.reached_steady) {
      const KinsolResult k = kinsol_solve(m, sim.state(), sim.kinsol_options());
      st.polished = k.converged;
      if (k.converged) st.polished_dist = dist(k.y, st.polished_dw);
    }
  } catch (const SolverError& e) {
    st.message = std::string("IDA restart failed: ") + e.what();
    return st;
  }
  st.returned = st.reached_steady && !st.collapsed && st.end_dist < st.initial_dist && st.polished &&
                st.polished_dist <= tol && st.polished_dw <= tol;
  if (st.collapsed)
    st.message = "the perturbed state collapsed towards g = 0 (the no-flow branch): the steady state is unstable";
  else if (!st.reached_steady)
    st.message = fmt::format("no steady state by t = {:.6g} s after the perturbation (a saddle or a slow drift)", st.t_end);
  else if (!st.returned)
    st.message = fmt::format("the perturbed run settled elsewhere (max |d ln g| = {:.3g} after polish): the steady state of "
                             "stage 2 is a saddle or another branch exists",
                             st.polished_dist);
  else
    st.message = "returned to the steady state";
  return st;
}

std::string pf(bool ok) { return ok ? "PASS" : "FAIL"; }

struct Validity {
  std::vector<double> residual, gloc;
  double frac_below_0p1 = NAN, max_residual = NAN, median_residual = NAN;
};

Validity validity(const Material& m, const RunResult& r) {
  Validity v;
  const auto &mu = *field(r, "mu"), &I = *field(r, "I"), &g = *field(r, "g"), &gl = *field(r, "g_loc");
  const std::size_t n = mu.size();
  v.residual.resize(n);
  v.gloc.resize(n);
  int below = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double rd = rheology::fluidity_local_term(m, false, mu[i], I[i]).value;
    const double rr = rheology::fluidity_local_term(m, true, mu[i], I[i]).value;
    const double den = std::abs(m.mu_s - mu[i]) + m.b * std::pow(I[i], m.alpha);
    v.residual[i] = den > 0 ? std::abs(rr - rd) / den : 0.0;
    v.gloc[i] = (mu[i] > m.mu_s && gl[i] > 0) ? std::abs(g[i] - gl[i]) / gl[i] : -1.0;
    if (v.residual[i] < 0.1) ++below;
  }
  v.frac_below_0p1 = n ? double(below) / n : NAN;
  std::vector<double> s = v.residual;
  std::sort(s.begin(), s.end());
  v.max_residual = s.empty() ? NAN : s.back();
  v.median_residual = s.empty() ? NAN : s[s.size() / 2];
  return v;
}

struct Internal {
  CheckReport rep;
  CaseConfig c, base;         // the case checked (a series: its first member), and the stages' base
  std::string name, series_note;
  double tol12 = 1e-6, tol_scalar = 1e-8;
  Stage s1, s2, s3;
  const Stage* ref = nullptr;  // the dynamic steady state compared with the reduced form
  Validity val;
  FieldDiff d12, d23, d13;
  double w_wall = 1, worst12 = 0;
  bool have12 = false, have23 = false, have13 = false, pass12 = false, passf = false;
  bool forms_asserted = false;                  // the case sets check.max_dw_forms or check.max_dg_forms
  double dg_valid = NAN, dg_invalid = NAN;      // max |dg| where the linearisation holds / does not
  Stability st;
};

// Stages 1 to 3: the case with mode, form and polish changed, each a Simulation of its own.
void run_stages(Internal& in) {
  auto stage_case = [&](Mode mode, Form form) {
    CaseConfig s = in.base;
    s.mode = mode;
    s.form = form;
    if (mode == Mode::transient_to_steady) s.solver.polish = true;
    // The two dynamic routes are solved to min(solver.ftol, 1e-12): two verified states differ by
    // ftol times a condition factor that grows with the grid (chute, 3200 cells: scalars 1.5e-7
    // apart at ftol 1e-10, 2e-10 at 1e-12), while the tolerances stay those of the case's ftol.
    if (form == Form::dynamic) s.solver.ftol = std::min(s.solver.ftol, kStageFtol);
    return s;
  };
  in.s1 = run_stage("ida", stage_case(Mode::transient_to_steady, Form::dynamic));
  in.s2 = run_stage("kinsol", stage_case(Mode::steady, Form::dynamic));
  in.s3 = run_stage("reduced", stage_case(Mode::steady, Form::reduced));
  in.ref = in.s2.ok ? &in.s2 : in.s1.ok ? &in.s1 : nullptr;
  if (in.ref) in.w_wall = in.ref->out.summary.value("w_wall", 1.0);
  ojson stages = ojson::array();
  for (const Stage* s : {&in.s1, &in.s2, &in.s3}) {
    ojson e = {{"stage", s->name}, {"ok", s->ok}, {"wall_s", s->seconds}};
    if (!s->error.empty()) e["error"] = s->error;
    if (!s->out.summary.is_null()) {
      e["state"] = to_string(s->out.state);
      e["solve_path"] = s->out.summary.value("solve_path", "");
      e["residual_max_norm"] = s->out.summary.value("residual_max_norm", NAN);
    }
    stages.push_back(e);
  }
  in.rep.json["stages"] = stages;
}

// 1 vs 2: numerics, the same discrete equations solved two ways.
void compare_solvers(Internal& in) {
  ojson j12 = {{"available", in.s1.ok && in.s2.ok}};
  if (in.s1.ok && in.s2.ok) {
    in.have12 = true;
    in.d12 = field_diff(in.s1.out, in.s2.out, in.w_wall);
    bool sc_ok = true;
    j12["max_dw_over_w_wall"] = in.d12.max_dw;
    j12["max_dg_over_max_g"] = in.d12.max_dg;
    j12["rms_dw_over_w_wall"] = in.d12.rms_dw;
    j12["rms_dg_over_max_g"] = in.d12.rms_dg;
    j12["scalars"] = scalar_diffs(in.s1.out.summary, in.s2.out.summary, in.tol_scalar, sc_ok, in.worst12);
    j12["worst_asserted_scalar_diff"] = in.worst12;
    in.pass12 = in.d12.max_dw <= in.tol12 && in.d12.max_dg <= in.tol12 && sc_ok;
    if (!in.pass12 && (in.d12.max_dg > 0.1 || in.d12.max_dw > 0.1))
      j12["message"] = "the IDA steady limit and the direct KINSOL solve landed on different steady states (branches)";
  } else if (in.s2.ok && !in.s1.ok && in.s1.out.state == EndState::arrested) {
    j12["message"] = "IDA from the initial state collapsed to g = 0 (no flow) while KINSOL found a flowing state: "
                     "different branches";
  }
  j12["pass"] = in.pass12;
  in.rep.json["ida_vs_kinsol"] = j12;
}

// 2 (or 1) vs 3: physics, the dynamic form against its linearisation; and where the
// linearisation holds on the dynamic solution.
void compare_forms(Internal& in) {
  const Stage* ref = in.ref;
  ojson jf = {{"available", ref != nullptr && in.s3.ok}};
  if (ref && in.s3.ok) {
    in.have23 = true;
    in.d23 = field_diff(ref->out, in.s3.out, in.w_wall);
    jf["dynamic_stage"] = ref->name;
    jf["max_dw_over_w_wall"] = in.d23.max_dw;
    jf["rms_dw_over_w_wall"] = in.d23.rms_dw;
    jf["max_dg_over_max_g"] = in.d23.max_dg;
    jf["rms_dg_over_max_g"] = in.d23.rms_dg;
    bool dummy = true;
    double w = 0;
    jf["scalars"] = scalar_diffs(ref->out.summary, in.s3.out.summary, 0.0, dummy, w);
    if (in.s1.ok && ref != &in.s1) {
      in.have13 = true;
      in.d13 = field_diff(in.s1.out, in.s3.out, in.w_wall);
      jf["ida_vs_reduced"] = {{"max_dw_over_w_wall", in.d13.max_dw}, {"rms_dw_over_w_wall", in.d13.rms_dw},
                              {"max_dg_over_max_g", in.d13.max_dg}, {"rms_dg_over_max_g", in.d13.rms_dg}};
    }
    // a bound is asserted only where the case sets one: the forms differ by physics, and near a
    // singular point (the split of the split-bottom cell) the difference grows with refinement
    const double bw = in.c.check.max_dw_forms, bg = in.c.check.max_dg_forms;
    in.passf = (std::isnan(bw) || in.d23.max_dw <= bw) && (std::isnan(bg) || in.d23.max_dg <= bg);
  }
  jf["asserted"] = in.forms_asserted;
  if (in.forms_asserted) jf["pass"] = in.passf;
  if (ref) {
    in.val = validity(in.c.material, ref->out);
    if (in.have23) {
      // where the differences are largest, and what the validity of the linearisation is there
      const auto where = [&](std::size_t c) {
        ojson p = position(ref->out, c);
        p["validity"] = in.val.residual[c];
        return p;
      };
      jf["max_dw_at"] = where(in.d23.at_dw);
      jf["max_dg_at"] = where(in.d23.at_dg);
      // the differences where the linearisation holds (validity < 0.1) and where it does not
      double dw_in = 0, dg_in = 0, dw_out = 0, dg_out = 0;
      long n_in = 0, n_out = 0;
      for (std::size_t c = 0; c < in.val.residual.size(); ++c) {
        const bool holds = in.val.residual[c] < 0.1;
        ++(holds ? n_in : n_out);
        (holds ? dw_in : dw_out) = std::max(holds ? dw_in : dw_out, std::abs(in.d23.dw[c]));
        (holds ? dg_in : dg_out) = std::max(holds ? dg_in : dg_out, std::abs(in.d23.dg[c]));
      }
      // a region without cells has no maximum: only its count
      const auto region = [](long n, double dw, double dg) {
        ojson r = {{"cells", n}};
        if (n > 0) r["max_dw_over_w_wall"] = dw, r["max_dg_over_max_g"] = dg;
        return r;
      };
      jf["where_validity_below_0.1"] = region(n_in, dw_in, dg_in);
      jf["where_validity_above_0.1"] = region(n_out, dw_out, dg_out);
      in.dg_valid = n_in > 0 ? dg_in : NAN;
      in.dg_invalid = n_out > 0 ? dg_out : NAN;
    }
  }
  in.rep.json["dynamic_vs_reduced"] = jf;
  if (ref) {
    in.rep.json["validity"] = {
        {"definition", "|R_reduced - R_dynamic| / (|mu_s - mu| + b I^alpha) on the dynamic steady state "
                       "(the reduced equation's residual relative to its local terms)"},
        {"fraction_below_0.1", in.val.frac_below_0p1},
        {"median", in.val.median_residual},
        {"max", in.val.max_residual}};
  }
}

// Stage 4: the stability restart from the direct steady state.
void check_stability(Internal& in) {
  const double eps = in.c.check.perturbation;
  if (!in.c.check.stability || !in.s2.ok) {
    in.rep.json["stability"] = {{"ran", false},
                                {"reason", in.c.check.stability ? "stage kinsol failed" : "check.stability = false"}};
    return;
  }
  const Stability& st = in.st = stability_check(in.base, in.s2.out.y, in.w_wall, eps, in.tol12);
  in.rep.json["stability"] = {{"ran", true},
                              {"perturbation", eps},
                              {"pattern", "ln g += perturbation * cos(pi s_x) [cos(pi s_z)], s in [0, 1] across the domain"},
                              {"returned", st.returned},
                              {"collapsed_to_g0", st.collapsed},
                              {"reached_steady", st.reached_steady},
                              {"initial_max_dln_g", jnum(st.initial_dist)},
                              {"end_max_dln_g", jnum(st.end_dist)},
                              {"end_max_dw_over_w_wall", jnum(st.end_dw)},
                              {"polished_max_dln_g", jnum(st.polished_dist)},
                              {"polished_max_dw_over_w_wall", jnum(st.polished_dw)},
                              {"t_end_s", jnum(st.t_end)},
                              {"ida_steps", st.steps},
                              {"message", st.message},
                              {"pass", st.returned}};
}

// The short table printed on the terminal.
std::string report_text(const Internal& in) {
  const double max_dw = in.c.check.max_dw_forms, max_dg = in.c.check.max_dg_forms;
  std::string t = fmt::format("ngf check {} ({})\n", in.name, to_string(in.c.scene));
  if (!in.series_note.empty()) t += "  " + in.series_note + "\n";
  for (const Stage* s : {&in.s1, &in.s2, &in.s3})
    t += fmt::format("  stage {:<8} {:<4} {:7.3f} s  {}\n", s->name, s->ok ? "ok" : "FAIL", s->seconds,
                     s->ok ? s->out.summary.value("solve_path", "") : s->error);
  if (in.have12)
    t += fmt::format("  1 vs 2  max|dw|/w_wall {:.2e}  max|dg|/max g {:.2e} (tol {:.1e})  worst scalar {:.2e} (tol {:.1e})  {}\n",
                     in.d12.max_dw, in.d12.max_dg, in.tol12, in.worst12, in.tol_scalar, pf(in.pass12));
  else
    t += "  1 vs 2  not available  FAIL\n";
  const auto bound = [](double b) { return std::isnan(b) ? std::string("") : fmt::format(" (<= {:.3g})", b); };
  if (in.have23) {
    t += fmt::format("  2 vs 3  max|dw|/w_wall {:.2e}{}  max|dg|/max g {:.2e}{}  rms {:.2e} / {:.2e}  {}\n", in.d23.max_dw,
                     bound(max_dw), in.d23.max_dg, bound(max_dg), in.d23.rms_dw, in.d23.rms_dg,
                     in.forms_asserted ? pf(in.passf) : std::string("(physics: reported, not asserted)"));
    const auto or_none = [](double v) { return std::isnan(v) ? std::string("(no cells)") : fmt::format("{:.2e}", v); };
    t += fmt::format("          max|dg| where the linearisation holds (validity < 0.1) {}, elsewhere {}\n",
                     or_none(in.dg_valid), or_none(in.dg_invalid));
  } else {
    t += fmt::format("  2 vs 3  not available{}\n", in.forms_asserted ? "  FAIL" : " (not part of the verdict)");
  }
  if (in.ref)
    t += fmt::format("  validity (reduced residual on the dynamic state): {:.1f} % of cells below 0.1, max {:.2e}\n",
                     100 * in.val.frac_below_0p1, in.val.max_residual);
  if (in.st.ran)
    t += fmt::format("  stability (ln g + {:.1e}): {}; end |d ln g| {:.2e}, polished {:.2e}  {}\n", in.c.check.perturbation,
                     in.st.message, in.st.end_dist, in.st.polished_dist, pf(in.st.returned));
  else
    t += fmt::format("  stability: not run ({})\n", in.rep.json["stability"]["reason"].get<std::string>());
  t += fmt::format("  check: {}\n", in.rep.passed ? "PASSED" : "FAILED");
  return t;
}

// A bound of the form difference as written in the report: its value, or that there is none.
ojson bound_json(double b) { return std::isnan(b) ? ojson("not set: reported, not asserted") : ojson(b); }

Internal check_internal(const CaseConfig& c_in) {
  Internal in;
  in.name = c_in.name;
  in.c = c_in;
  if (in.c.is_series()) {
    const std::string key = in.c.series.key;
    const std::string v0 = fmt::format("{}", in.c.series.values.at(0));
    in.c = with_overrides(in.c, {key + "=" + v0, "series.key=\"\""});
    in.series_note = fmt::format("series case: checked on its first member, {} = {}", key, v0);
  }
  if (!in.c.schedule.empty()) {
    // A protocol's steady limit is the one of its last stage with the drive on (a step-wise shear
    // ends in a pause): the case at those values, without the schedule, run to steady.
    const Protocol p(in.c);
    std::size_t k = p.stages().size() - 1;
    while (k > 0 && p.stages()[k].drive_off) --k;
    const DriveValues v = p.stages()[k].to;
    CaseConfig plain = in.c;
    plain.schedule = {};
    plain = with_schedule_values(plain, v);
    plain.mode = Mode::transient_to_steady;
    plain.auto_keys.insert("solver.t_end");
    std::vector<std::string> set;
    for (const auto& [key, value] : v) set.push_back(fmt::format("{} = {}", key, value));
    in.c = with_overrides(plain, {"solver.t_end=\"auto\""});
    in.series_note = fmt::format("scheduled case: checked at the values of its stage '{}' ({}), without the schedule",
                                 p.stages()[k].name, fmt::join(set, ", "));
  }
  in.base = in.c;
  in.base.output.snapshots = false;
  in.tol12 = std::max(1e-6, 1e4 * in.c.solver.ftol);
  in.tol_scalar = std::max(1e-8, 100.0 * in.c.solver.ftol);
  ojson& J = in.rep.json;
  J["case"] = in.name;
  J["scene"] = to_string(in.c.scene);
  if (!in.series_note.empty()) J["note"] = in.series_note;
  J["tolerances"] = {{"solver_ftol", in.c.solver.ftol},
                     {"tol_12", in.tol12},
                     {"tol_12_rule", "max(1e-6, 1e4 * solver.ftol): two verified steady states of the same discrete "
                                     "equations differ by ftol times a condition factor"},
                     {"tol_scalar", in.tol_scalar},
                     {"tol_scalar_rule", "max(1e-8, 100 * solver.ftol): the reported scalars (wall stress, torque, flow "
                                         "rate, probes; probe g relative to max g)"},
                     {"stage_ftol", std::min(in.c.solver.ftol, kStageFtol)},
                     {"stage_ftol_rule", "the dynamic stages (IDA + polish, KINSOL) solve to min(solver.ftol, 1e-12), so "
                                         "that their agreement does not depend on the grid's condition"},
                     {"max_dw_forms", bound_json(in.c.check.max_dw_forms)},
                     {"max_dg_forms", bound_json(in.c.check.max_dg_forms)}};
  in.forms_asserted = !std::isnan(in.c.check.max_dw_forms) || !std::isnan(in.c.check.max_dg_forms);
  run_stages(in);
  compare_solvers(in);
  compare_forms(in);
  check_stability(in);
  // The verdict: the numerics (IDA limit = KINSOL) and the stability; the forms only where the case
  // bounds their difference (then the reduced stage must solve too).
  in.rep.passed = in.s1.ok && in.s2.ok && in.pass12 && (!in.st.ran || in.st.returned) &&
                  (!in.forms_asserted || (in.s3.ok && in.passf));
  J["passed"] = in.rep.passed;
  in.rep.text = report_text(in);
  return in;
}

}  // namespace

CheckReport run_check(const CaseConfig& c) { return check_internal(c).rep; }

CheckReport run_check_and_write(const CaseConfig& c, const std::string& dir) {
  Internal in = check_internal(c);
  const Stage* ref = in.s2.ok ? &in.s2 : in.s1.ok ? &in.s1 : in.s3.ok ? &in.s3 : nullptr;
  try {
    std::filesystem::create_directories(dir);
    const auto path = [&](const std::string& f) { return (std::filesystem::path(dir) / f).string(); };
    write_text_atomic(path("check.json"), in.rep.json.dump(2) + "\n");
    write_text_atomic(path("check.txt"), in.rep.text);
    if (ref) {
      ResultData d;
      const ResultData& r = ref->out.data;
      d.string_attrs = r.string_attrs;
      d.string_attrs["check_dynamic_stage"] = ref->name;
      d.double_attrs = r.double_attrs;
      d.double_attrs["w_wall"] = in.w_wall;
      d.int_attrs = r.int_attrs;
      d.int_attrs["check_passed"] = in.rep.passed ? 1 : 0;
      d.centres = r.centres;
      d.faces = r.faces;
      d.grid = r.grid;
      d.field_shape = r.field_shape;
      d.case_text = r.case_text;
      const std::string wu = r.string_attrs.count("w_unit") ? r.string_attrs.at("w_unit") : "";
      for (const Stage* s : {&in.s1, &in.s2, &in.s3}) {
        if (!s->ok) continue;
        d.fields.push_back({"w_" + s->name, wu, *field(s->out, "w")});
        d.fields.push_back({"g_" + s->name, "1/s", *field(s->out, "g")});
      }
      for (const char* f : {"mu", "g_loc", "P"})
        if (const auto* v = field(ref->out, f)) d.fields.push_back({f, f == std::string("mu") ? "1" : f == std::string("P") ? "Pa" : "1/s", *v});
      if (in.have12) {
        d.fields.push_back({"dw_solvers", "1", in.d12.dw});
        d.fields.push_back({"dg_solvers", "1", in.d12.dg});
      }
      if (in.have23) {
        d.fields.push_back({"dw_forms", "1", in.d23.dw});
        d.fields.push_back({"dg_forms", "1", in.d23.dg});
      }
      if (!in.val.residual.empty()) {
        d.fields.push_back({"validity", "1", in.val.residual});
        d.fields.push_back({"validity_gloc", "1", in.val.gloc});
      }
      write_hdf5(path("check_fields.h5"), d);
    }
  } catch (const std::exception& e) {
    throw InputError(fmt::format("cannot write the check report to '{}': {}", dir, e.what()));
  }
  return in.rep;
}

}  // namespace ngf
