// The work-precision benchmark (see include/ngf/studies/bench.hpp): run time against error for every
// shipped scene and solver strategy.
//
// Four studies, each written as a CSV file (schemas in BENCHMARKS.md):
//   wp_steady.csv     grid-refinement sweep per strategy; error against a continuum reference
//                     (Richardson extrapolation of the two finest of three reference grids, cached
//                     with its provenance and the observed order as a check);
//   wp_solver.csv     the strategies on one grid with their control swept (ftol, switch threshold);
//                     error against the fully converged discrete steady state of that grid;
//   wp_transient.csv  IDA over rtol; error at fixed output times against an rtol = 1e-10 run;
//   wp_probes.csv     2D: probe values (grid and in-run Richardson) over the grid, against a probe reference.
// Every time is the minimum over repeats of the solve's wall time and is also given as a multiple
// of one Jacobian evaluation + factorisation + solve of the same scene and grid (the floor),
// measured in the same run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ngf/config/config.hpp"
#include "ngf/discretization/interpolation.hpp"
#include "ngf/errors.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/sim/simulation.hpp"
#include "ngf/studies/bench.hpp"
#include "ngf/solvers/kinsol_driver.hpp"
#include "ngf/version.hpp"

namespace ngf {

namespace {

namespace fs = std::filesystem;

struct Grid {
  int n = 0, nz = 0;  // nz = 0: 1D with n cells; else nr = n, nz
  bool two_d() const { return nz > 0; }
  std::string name() const { return two_d() ? fmt::format("{}x{}", n, nz) : std::to_string(n); }
  long unknowns() const { return 2L * n * (two_d() ? nz : 1); }
  std::vector<std::string> sets() const {
    if (two_d()) return {"grid.nr=" + std::to_string(n), "grid.nz=" + std::to_string(nz)};
    return {"grid.n=" + std::to_string(n)};
  }
};

struct Study {
  std::string name, path, scene, text, scalar;
  bool two_d = false;
};

// One strategy: a label and the case keys that select it.
struct Strategy {
  std::string name;
  std::vector<std::string> sets;
  long max_unknowns = 0;  // skipped on larger grids (0: no limit)
};

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("bench: cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string hash_key(const std::string& s) { return fmt::format("{:016x}", std::hash<std::string>{}(s)); }

std::string today() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", std::gmtime(&t));
  return buf;
}

// The scene's main summary scalar: what a researcher reads off first.
std::string main_scalar(const CaseConfig& c) {
  const bool speed = c.drive.kind == DriveKind::speed;
  switch (c.scene) {
    case SceneKind::split_bottom: return "torque_drive_Nm";
    case SceneKind::chute: return "flow_rate_m2_per_s";
    case SceneKind::annular: return speed ? "torque_per_height_N" : "flow_rate_m2_per_s";
    case SceneKind::planar_shear: break;
  }
  return speed ? "wall_shear_stress_Pa" : "flow_rate_m2_per_s";
}

// A solution reduced to what the studies compare.
struct Solution {
  bool ok = false;
  std::string status = "ok";
  double best = INFINITY;  // minimum solve wall time (s)
  long newton = 0, steps = 0;
  double scalar = NAN;
  RunResult out;
};

std::string status_text(const std::string& what) {
  std::string s = "failed: " + what;
  std::replace(s.begin(), s.end(), ',', ';');
  std::replace(s.begin(), s.end(), '\n', ' ');
  if (s.size() > 160) s = s.substr(0, 157) + "...";
  return s;
}

const std::vector<double>& field(const ResultData& d, const std::string& name) {
  for (const auto& f : d.fields)
    if (f.name == name) return f.values;
  throw std::logic_error("bench: no field " + name);
}
const std::vector<double>& grid_extra(const ResultData& d, const std::string& name) {
  for (const auto& f : d.grid)
    if (f.name == name) return f.values;
  throw std::logic_error("bench: no grid entry " + name);
}

// Sample points: the cell centres of the coarsest grid of the sweep (inside every finer grid's
// range of centres, so no sample relies on extrapolation).
struct Samples {
  std::vector<double> x, z;  // 1D: x only; 2D: tensor lattice x (r) by z
  std::size_t size() const { return z.empty() ? x.size() : x.size() * z.size(); }
};

Samples sample_points(const Study& st, const Grid& coarsest) {
  std::vector<std::string> sets = coarsest.sets();
  sets.push_back("series.key=\"\"");
  Simulation sim(load_case_file(st.path, sets));
  sim.setup();
  Samples s;
  s.x = sim.model().x_axis().centres();
  if (st.two_d) s.z = sim.model().y_axis().centres();
  return s;
}

// w/w_wall and g of a result at the sample points (g interpolated in log space).
void sample(const ResultData& d, const Samples& s, std::vector<double>& w, std::vector<double>& g) {
  const auto& wn = field(d, "w_norm");
  const auto& gg = field(d, "g");
  std::vector<double> lg(gg.size());
  for (std::size_t i = 0; i < gg.size(); ++i) lg[i] = std::log(gg[i]);
  w.clear();
  g.clear();
  if (s.z.empty()) {
    for (double x : s.x) {
      w.push_back(interpolate(d.centres, wn, x));
      g.push_back(std::exp(interpolate(d.centres, lg, x)));
    }
    return;
  }
  const auto& rc = grid_extra(d, "r_centres");
  const auto& zc = grid_extra(d, "z_centres");
  for (double z : s.z)
    for (double x : s.x) {
      w.push_back(bilinear(rc, zc, wn, x, z));
      g.push_back(std::exp(bilinear(rc, zc, lg, x, z)));
    }
}

// Runs one configuration up to `repeats` times (fewer once `budget_s` of solving is spent) and
// keeps the fastest; a SolverError is a result of the study (status "failed: ...").
Solution timed_run(const Study& st, const std::vector<std::string>& sets, int repeats, double budget_s = 3.0) {
  Solution sol;
  double spent = 0.0;
  for (int r = 0; r < repeats; ++r) {
    const CaseConfig c = load_case_file(st.path, sets);
    try {
      RunResult out = Simulation(c).run();
      const double t = out.summary["solve_wall_time_s"].get<double>();
      spent += t;
      if (t < sol.best) sol.best = t;
      sol.out = std::move(out);
    } catch (const SolverError& e) {
      sol.ok = false;
      sol.status = status_text(e.what());
      sol.best = NAN;
      return sol;
    }
    if (spent > budget_s) break;
  }
  sol.ok = true;
  const auto& s = sol.out.summary;
  sol.newton = s["stats"]["kinsol"]["newton_iters"].get<long>();
  sol.steps = s["stats"]["ida"]["steps"].get<long>();
  if (s.contains(st.scalar)) sol.scalar = s[st.scalar].get<double>();
  return sol;
}

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// Observed order p from three grids with cell counts n1 < n2 < n3 along each direction
// (differences e12 = q2 - q1, e23 = q3 - q2 with q = q* + C n^-p), by bisection; NaN if the
// differences do not shrink monotonically.
double observed_order(double n1, double n2, double n3, double q1, double q2, double q3) {
  const double e12 = q2 - q1, e23 = q3 - q2;
  if (!(e12 * e23 > 0.0) || std::abs(e23) >= std::abs(e12)) return NAN;
  const double ratio = e12 / e23;
  auto f = [&](double p) {
    return (std::pow(n1, -p) - std::pow(n2, -p)) / (std::pow(n2, -p) - std::pow(n3, -p)) - ratio;
  };
  double lo = 0.05, hi = 8.0;
  if (f(lo) * f(hi) > 0.0) return NAN;
  for (int k = 0; k < 100; ++k) {
    const double mid = 0.5 * (lo + hi);
    (f(lo) * f(mid) <= 0.0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

double richardson(double n2, double n3, double q2, double q3) {
  const double r = n3 / n2;
  return q3 + (q3 - q2) / (r * r - 1.0);
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}
double max_abs(const std::vector<double>& a) {
  double m = 0.0;
  for (double v : a) m = std::max(m, std::abs(v));
  return m;
}

nlohmann::json load_json(const fs::path& p) {
  if (!fs::exists(p)) return nlohmann::json::object();
  try {
    std::ifstream in(p);
    nlohmann::json j = nlohmann::json::parse(in);
    return j.is_object() ? j : nlohmann::json::object();
  } catch (const std::exception&) {
    return nlohmann::json::object();  // a damaged cache is recomputed
  }
}

void save_json(const fs::path& p, const nlohmann::json& j) {
  fs::create_directories(p.parent_path());
  write_text_atomic(p.string(), j.dump(1) + "\n");
}

// The grids of a study.
struct Plan {
  std::vector<Grid> sweep, reference;  // reference: three grids, finest last
  // 2D: probe sweep (multiples of 40 x 20, so that each grid's coarser sequencing level has the same
  // map and its in-run Richardson value is valid) and the two grids of the probe reference
  std::vector<Grid> probe_sweep, probe_reference;
  Grid solver_grid, transient_grid;
  std::vector<double> ftols, ida_kinsol_ss, ida_ss, rtols;
};

Plan make_plan(bool two_d, bool smoke) {
  Plan p;
  if (!two_d) {
    p.sweep = smoke ? std::vector<Grid>{{25}, {50}, {100}} : std::vector<Grid>{{25}, {50}, {100}, {200}, {400}, {800}, {1600}};
    p.reference = smoke ? std::vector<Grid>{{400}, {800}, {1600}} : std::vector<Grid>{{3200}, {6400}, {12800}};
    p.solver_grid = {smoke ? 100 : 400};
    p.transient_grid = {smoke ? 50 : 200};
  } else {
    // multiples of 20 x 10: the split-bottom grids with the same map (faces on the kinks of the data)
    p.sweep = smoke ? std::vector<Grid>{{20, 10}, {40, 20}}
                    : std::vector<Grid>{{20, 10}, {40, 20}, {80, 40}, {120, 60}, {160, 80}, {240, 120}};
    p.reference = smoke ? std::vector<Grid>{{60, 30}, {80, 40}, {120, 60}}
                        : std::vector<Grid>{{240, 120}, {320, 160}, {480, 240}};
    p.probe_sweep = smoke ? std::vector<Grid>{{40, 20}, {80, 40}}
                          : std::vector<Grid>{{40, 20}, {80, 40}, {120, 60}, {160, 80}, {240, 120}, {320, 160}};
    p.probe_reference = smoke ? std::vector<Grid>{{120, 60}, {160, 80}} : std::vector<Grid>{{320, 160}, {480, 240}};
    p.solver_grid = smoke ? Grid{32, 16} : Grid{80, 40};
    p.transient_grid = smoke ? Grid{16, 8} : Grid{40, 20};
  }
  p.ftols = smoke ? std::vector<double>{1e-4, 1e-10} : std::vector<double>{1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12};
  p.ida_kinsol_ss = smoke ? std::vector<double>{1e-2} : std::vector<double>{1e-1, 1e-2, 1e-3, 1e-4, 1e-6};
  p.ida_ss = smoke ? std::vector<double>{1e-4} : std::vector<double>{1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8};
  p.rtols = smoke ? std::vector<double>{1e-3, 1e-5} : std::vector<double>{1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8};
  return p;
}

const std::vector<std::string> k_steady = {"case.mode=\"steady\"", "series.key=\"\""};
std::vector<std::string> ida_sets(double ss_tol, double rtol, bool polish) {
  return {"case.mode=\"transient-to-steady\"", "series.key=\"\"", "initial.kind=\"estimate\"",
          fmt::format("solver.ss_tol={:g}", ss_tol), fmt::format("solver.rtol={:g}", rtol),
          fmt::format("solver.atol={:g}", 1e-2 * rtol), std::string("solver.polish=") + (polish ? "true" : "false"),
          "output.snapshots=false", "solver.n_out=2"};
}

// The strategies of the grid sweep (each run to its default accuracy).
std::vector<Strategy> sweep_strategies(bool two_d, bool smoke) {
  const long ida_limit = two_d ? (smoke ? 0 : 2L * 80 * 40) : 0;
  const long ida_alone_limit = two_d ? (smoke ? 0 : 2L * 40 * 20) : 0;
  return {
      {"sequencing", concat(k_steady, {"solver.sequencing=true", "solver.steady_method=\"auto\""}), 0},
      {"kinsol", concat(k_steady, {"solver.sequencing=false", "solver.steady_method=\"auto\""}), 0},
      {"ptc", concat(k_steady, {"solver.sequencing=false", "solver.steady_method=\"ptc\""}), 0},
      {"ida+kinsol", ida_sets(1e-3, 1e-4, true), ida_limit},
      {"ida", ida_sets(1e-8, 1e-9, false), ida_alone_limit},
  };
}

std::string fmt_num(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "nan"; }

class WorkPrecision {
 public:
  explicit WorkPrecision(const WorkPrecisionOptions& o) : opt_(o) {}

  int run();

 private:
  void steady_study(const Study& st, const Plan& plan);
  void solver_study(const Study& st, const Plan& plan);
  void transient_study(const Study& st, const Plan& plan);
  void probe_study(const Study& st, const Plan& plan);
  double floor_of(const Study& st, const Grid& g, const std::vector<double>& y);
  nlohmann::json continuum_reference(const Study& st, const Plan& plan, const Samples& s);

  const WorkPrecisionOptions& opt_;
  std::string csv_steady_ =
      "case,scene,strategy,grid,unknowns,min_wall_s,floor_s,ratio_to_floor,err_w,err_g,err_scalar,scalar,status\n";
  std::string csv_solver_ =
      "case,scene,grid,strategy,parameter,value,min_wall_s,floor_s,ratio_to_floor,err_w,err_g,status\n";
  std::string csv_transient_ = "case,scene,grid,rtol,min_wall_s,floor_s,ratio_to_floor,ida_steps,err_w,err_g,status\n";
  std::string csv_probes_ =
      "case,scene,grid,unknowns,min_wall_s,floor_s,ratio_to_floor,err_probe,err_richardson,estimate,err_torque,"
      "err_torque_extrapolated,status\n";
  std::string md_;
  std::map<std::string, double> floors_;
};

double WorkPrecision::floor_of(const Study& st, const Grid& g, const std::vector<double>& y) {
  const std::string key = st.name + "/" + g.name();
  if (auto it = floors_.find(key); it != floors_.end()) return it->second;
  const CaseConfig c = load_case_file(st.path, concat(g.sets(), {"series.key=\"\""}));
  return floors_[key] = cost_floor(c, y);
}

nlohmann::json WorkPrecision::continuum_reference(const Study& st, const Plan& plan, const Samples& s) {
  const fs::path path = fs::path(opt_.out_dir) / ("reference_" + st.name + ".json");
  std::string grids;
  for (const auto& g : plan.reference) grids += g.name() + " ";
  const std::string key = hash_key(st.text + ngf::version + std::to_string(ngf::results_revision) + grids +
                                   std::to_string(s.size()) + "steady-v2");
  nlohmann::json ref = load_json(path);
  if (ref.value("key", "") == key) {
    std::cout << fmt::format("  reference: cached {} ({})\n", path.string(), ref.value("created", ""));
    return ref;
  }
  std::cout << fmt::format("  reference: computing on {}(once; cached in {})\n", grids, path.string());
  std::vector<std::vector<double>> W, G;
  std::vector<double> Q, N;
  double q_extrapolated = NAN;  // the finest grid's own extrapolation of the scalar, where the scene gives one
  for (const auto& g : plan.reference) {
    const std::string ftol = st.two_d ? "solver.ftol=1e-11" : "solver.ftol=1e-12";
    const Solution sol = timed_run(st, concat(concat(k_steady, g.sets()), {ftol}), 1);
    if (!sol.ok) throw SolverError("bench: the reference solve on " + g.name() + " failed: " + sol.status);
    std::vector<double> w, gg;
    sample(sol.out.data, s, w, gg);
    W.push_back(w);
    G.push_back(gg);
    Q.push_back(sol.scalar);
    N.push_back(g.n);
    const auto& ex = sol.out.summary.value("torque_extrapolation", nlohmann::json::object());
    q_extrapolated = st.scalar == "torque_drive_Nm" && ex.contains("torque_drive_Nm") ? ex["torque_drive_Nm"].get<double>() : NAN;
  }
  std::vector<double> wr(s.size()), gr(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) {
    wr[k] = richardson(N[1], N[2], W[1][k], W[2][k]);
    gr[k] = richardson(N[1], N[2], G[1][k], G[2][k]);
  }
  // the split-bottom torque converges below order 2 (docs/model.md section 7): its reference is the
  // finest grid's torque_extrapolation (the expansion of its split profile), not the order-2 value
  const bool q_ex = std::isfinite(q_extrapolated);
  const double qr = q_ex ? q_extrapolated : richardson(N[1], N[2], Q[1], Q[2]);
  const double gmax = max_abs(gr);
  ref = {{"key", key},
         {"case", st.path},
         {"created", today()},
         {"ngf_version", ngf::version},
         {"results_revision", ngf::results_revision},
         {"method", "Richardson extrapolation (order 2) of the two finest grids; steady, solver.ftol 1e-12 (2D 1e-11)"},
         {"grids", grids},
         {"scalar", st.scalar},
         {"scalar_values", Q},
         {"scalar_reference", qr},
         {"scalar_reference_method", q_ex ? "the finest grid's torque_extrapolation" : "Richardson (order 2)"},
         {"scalar_observed_order", observed_order(N[0], N[1], N[2], Q[0], Q[1], Q[2])},
         // the change the extrapolation makes: a measure of the reference's own uncertainty
         {"uncertainty_w", max_abs_diff(wr, W[2])},
         {"uncertainty_g", max_abs_diff(gr, G[2]) / gmax},
         {"uncertainty_scalar", std::abs(qr - Q[2]) / std::abs(qr)},
         {"samples", s.size()},
         {"w_norm", wr},
         {"g", gr}};
  save_json(path, ref);
  return ref;
}

void WorkPrecision::steady_study(const Study& st, const Plan& plan) {
  const Samples s = sample_points(st, plan.sweep.front());
  const nlohmann::json ref = continuum_reference(st, plan, s);
  const std::vector<double> wr = ref["w_norm"].get<std::vector<double>>(), gr = ref["g"].get<std::vector<double>>();
  const double qr = ref["scalar_reference"].get<double>(), gmax = max_abs(gr);
  std::cout << fmt::format("  reference uncertainty (change by the extrapolation): w {:.2g}, g {:.2g}, {} {:.2g}; "
                           "observed order of {} {}\n",
                           ref["uncertainty_w"].get<double>(), ref["uncertainty_g"].get<double>(), st.scalar,
                           ref["uncertainty_scalar"].get<double>(), st.scalar,
                           ref["scalar_observed_order"].is_number() ? fmt_num(ref["scalar_observed_order"].get<double>())
                                                                    : "n/a");
  md_ += fmt::format("\n### {} (`{}`): steady grid sweep\n\nReference: {} (observed order of {}: {}; change made by the "
                     "extrapolation: w {:.1e}, g {:.1e}, {} {:.1e}). Errors: max over {} sample points of |w/w_wall - ref| "
                     "(err w) and |g - ref| / max ref (err g); relative error of {}.\n\n",
                     st.name, st.path, ref["grids"].get<std::string>(), st.scalar,
                     ref["scalar_observed_order"].is_number() ? fmt_num(ref["scalar_observed_order"].get<double>()) : "n/a",
                     ref["uncertainty_w"].get<double>(), ref["uncertainty_g"].get<double>(), st.scalar,
                     ref["uncertainty_scalar"].get<double>(), s.size(), st.scalar);
  const auto strategies = sweep_strategies(st.two_d, opt_.smoke);
  md_ += "| grid | unknowns | floor ms | err w | err g | err scalar |";
  for (const auto& sg : strategies) md_ += " " + sg.name + " ms (x floor) |";
  md_ += "\n|---|---|---|---|---|---|";
  for (std::size_t k = 0; k < strategies.size(); ++k) md_ += "---|";
  md_ += "\n";
  for (const auto& g : plan.sweep) {
    std::string row;
    double floor = NAN, e_w = NAN, e_g = NAN, e_q = NAN;
    for (const auto& sg : strategies) {
      if (sg.max_unknowns > 0 && g.unknowns() > sg.max_unknowns) {
        row += " - |";
        continue;
      }
      const Solution sol = timed_run(st, concat(sg.sets, g.sets()), opt_.repeats);
      double ew = NAN, eg = NAN, eq = NAN, fl = NAN;
      if (sol.ok) {
        std::vector<double> w, gg;
        sample(sol.out.data, s, w, gg);
        ew = max_abs_diff(w, wr);
        eg = max_abs_diff(gg, gr) / gmax;
        eq = std::abs(sol.scalar - qr) / std::abs(qr);
        fl = floor_of(st, g, sol.out.y);
        if (sg.name == "sequencing") floor = fl, e_w = ew, e_g = eg, e_q = eq;
      }
      std::cout << fmt::format("  {:<11} {:>8} {:>10} ms {:>8} x floor   err w {:>9} g {:>9} {} {:>9}  {}\n", sg.name,
                               g.name(), fmt_num(1e3 * sol.best), fmt_num(sol.best / fl), fmt_num(ew), fmt_num(eg),
                               st.scalar, fmt_num(eq), sol.ok ? "" : sol.status);
      csv_steady_ += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", st.name, st.scene, sg.name, g.name(),
                                 g.unknowns(), fmt_num(sol.best), fmt_num(fl), fmt_num(sol.best / fl), fmt_num(ew),
                                 fmt_num(eg), fmt_num(eq), st.scalar, sol.ok ? "ok" : sol.status);
      row += sol.ok ? fmt::format(" {:.3g} ({:.3g}) |", 1e3 * sol.best, sol.best / fl) : " failed |";
    }
    md_ += fmt::format("| {} | {} | {:.3g} | {:.2e} | {:.2e} | {:.2e} |{}\n", g.name(), g.unknowns(), 1e3 * floor, e_w, e_g,
                       e_q, row);
  }
}

// The probe values of a 2D scene (w/w_wall at the summary's probes, cubic interpolation) on the probe
// sweep, steady with grid sequencing: the grid value and the in-run Richardson value (from the
// coarser sequencing level, with its error estimate), both against a probe reference (Richardson,
// order 2, of the two reference grids, cached like the field reference).
void WorkPrecision::probe_study(const Study& st, const Plan& plan) {
  const auto probe_values = [](const RunResult& r, const char* key) {
    std::vector<double> v;
    for (const auto& p : r.summary["probes"]) v.push_back(p.contains(key) ? p[key].get<double>() : NAN);
    return v;
  };
  const fs::path path = fs::path(opt_.out_dir) / ("reference_probes_" + st.name + ".json");
  const Grid& gc = plan.probe_reference[0];
  const Grid& gf = plan.probe_reference[1];
  const std::string key = hash_key(st.text + ngf::version + std::to_string(ngf::results_revision) + gc.name() +
                                   gf.name() + "probes-v3");
  nlohmann::json ref = load_json(path);
  if (ref.value("key", "") != key) {
    std::cout << fmt::format("  probe reference: computing on {} and {} (once; cached in {})\n", gc.name(), gf.name(),
                             path.string());
    std::vector<std::vector<double>> q;
    double torque_ref = NAN;
    for (const Grid* g : {&gc, &gf}) {
      const Solution sol = timed_run(st, concat(concat(k_steady, g->sets()), {"solver.ftol=1e-11"}), 1);
      if (!sol.ok) throw SolverError("bench: the probe reference solve on " + g->name() + " failed: " + sol.status);
      q.push_back(probe_values(sol.out, "w_norm"));
      const auto& ex = sol.out.summary.value("torque_extrapolation", nlohmann::json::object());
      if (g == &gf && ex.contains("torque_drive_Nm")) torque_ref = ex["torque_drive_Nm"].get<double>();
    }
    std::vector<double> qr(q[1].size()), change(q[1].size());
    for (std::size_t k = 0; k < qr.size(); ++k) {
      qr[k] = richardson(gc.n, gf.n, q[0][k], q[1][k]);
      change[k] = std::abs(qr[k] - q[1][k]);
    }
    ref = {{"key", key},
           {"case", st.path},
           {"created", today()},
           {"ngf_version", ngf::version},
           {"results_revision", ngf::results_revision},
           {"method", "Richardson extrapolation (order 2) of the probe values (w/w_wall, cubic interpolation) of " +
                          gc.name() + " and " + gf.name() + "; steady, solver.ftol 1e-11"},
           {"values", q},
           {"w_norm", qr},
           // the finest grid's torque extrapolated with its observed order (the torque converges
           // below order 2, so the order-2 value of the field reference would be biased)
           {"torque_drive_Nm", std::isfinite(torque_ref) ? nlohmann::json(torque_ref) : nlohmann::json(nullptr)},
           {"change_by_extrapolation", *std::max_element(change.begin(), change.end())}};
    save_json(path, ref);
  } else {
    std::cout << fmt::format("  probe reference: cached {} ({})\n", path.string(), ref.value("created", ""));
  }
  const std::vector<double> qr = ref["w_norm"].get<std::vector<double>>();
  const double tr = ref.contains("torque_drive_Nm") && ref["torque_drive_Nm"].is_number() ? ref["torque_drive_Nm"].get<double>() : NAN;
  md_ += fmt::format("\n### {}: probe values\n\nReference: {} (the extrapolation changes them by {:.1e}). Errors: max over "
                     "the {} probes of |w/w_wall - ref|, for the grid value and for the in-run Richardson value "
                     "(`probes[k].w_norm_richardson`, from the coarser sequencing level); estimate: the largest "
                     "`w_norm_error_estimate`, the estimate of the grid value's error. Torque: relative error of "
                     "`torque_drive_Nm` and of `torque_extrapolation` against the finest reference grid's "
                     "`torque_extrapolation` ({:.7g} N m).\n\n| grid | unknowns | solve ms | x floor | err grid value | "
                     "err Richardson | estimate | err torque | err torque extrapolated |\n|---|---|---|---|---|---|---|---|---|\n",
                     st.name, ref["method"].get<std::string>(), ref["change_by_extrapolation"].get<double>(), qr.size(), tr);
  for (const auto& g : plan.probe_sweep) {
    const Solution sol = timed_run(st, concat(k_steady, g.sets()), opt_.repeats);
    double e = NAN, er = NAN, est = NAN, fl = NAN, et = NAN, etx = NAN;
    if (sol.ok) {
      et = std::abs(sol.out.summary["torque_drive_Nm"].get<double>() - tr) / std::abs(tr);
      const auto& ex = sol.out.summary.value("torque_extrapolation", nlohmann::json::object());
      if (ex.contains("torque_drive_Nm")) etx = std::abs(ex["torque_drive_Nm"].get<double>() - tr) / std::abs(tr);
      const auto q = probe_values(sol.out, "w_norm"), qrich = probe_values(sol.out, "w_norm_richardson"),
                 qe = probe_values(sol.out, "w_norm_error_estimate");
      e = er = est = 0.0;
      for (std::size_t k = 0; k < qr.size() && k < q.size(); ++k) {
        e = std::max(e, std::abs(q[k] - qr[k]));
        er = std::max(er, std::abs(qrich[k] - qr[k]));
        est = std::max(est, qe[k]);
        if (!std::isfinite(qrich[k])) er = NAN;
        if (!std::isfinite(qe[k])) est = NAN;
      }
      fl = floor_of(st, g, sol.out.y);
    }
    std::cout << fmt::format("  {:>8} {:>10} ms {:>8} x floor   err probe {:>9} Richardson {:>9} estimate {:>9}   "
                             "torque {:>9} extrapolated {:>9}  {}\n",
                             g.name(), fmt_num(1e3 * sol.best), fmt_num(sol.best / fl), fmt_num(e), fmt_num(er),
                             fmt_num(est), fmt_num(et), fmt_num(etx), sol.ok ? "" : sol.status);
    csv_probes_ += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", st.name, st.scene, g.name(), g.unknowns(),
                               fmt_num(sol.best), fmt_num(fl), fmt_num(sol.best / fl), fmt_num(e), fmt_num(er),
                               fmt_num(est), fmt_num(et), fmt_num(etx), sol.ok ? "ok" : sol.status);
    md_ += fmt::format("| {} | {} | {:.3g} | {:.3g} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} |\n", g.name(), g.unknowns(),
                       1e3 * sol.best, sol.best / fl, e, er, est, et, etx);
  }
}

void WorkPrecision::solver_study(const Study& st, const Plan& plan) {
  const Grid& g = plan.solver_grid;
  const Solution exact = timed_run(
      st, concat(concat(k_steady, g.sets()), {st.two_d ? "solver.ftol=1e-11" : "solver.ftol=1e-12"}), 1);
  if (!exact.ok) throw SolverError("bench: the converged steady state on " + g.name() + " failed: " + exact.status);
  const auto& w_star = field(exact.out.data, "w_norm");
  const auto& g_star = field(exact.out.data, "g");
  const double gmax = max_abs(g_star);
  const double fl = floor_of(st, g, exact.out.y);
  md_ += fmt::format("\n### {}: solver strategies on {} cells (floor {:.3g} ms)\n\nError against the converged discrete "
                     "steady state of this grid (max over cells).\n\n| strategy | control | time ms | x floor | Newton | "
                     "IDA steps | err w | err g |\n|---|---|---|---|---|---|---|---|\n",
                     st.name, g.name(), 1e3 * fl);
  struct Point {
    std::string strategy, parameter;
    double value;
    std::vector<std::string> sets;
  };
  std::vector<Point> points;
  for (double f : plan.ftols) {
    const std::string ft = fmt::format("solver.ftol={:g}", f);
    points.push_back({"sequencing", "ftol", f, concat(k_steady, {"solver.sequencing=true", "solver.steady_method=\"auto\"", ft})});
    points.push_back({"kinsol", "ftol", f, concat(k_steady, {"solver.sequencing=false", "solver.steady_method=\"auto\"", ft})});
    points.push_back({"ptc", "ftol", f, concat(k_steady, {"solver.sequencing=false", "solver.steady_method=\"ptc\"", ft})});
  }
  for (double ss : plan.ida_kinsol_ss) points.push_back({"ida+kinsol", "ss_tol", ss, ida_sets(ss, 1e-4, true)});
  // IDA alone: its own accuracy a decade below the steadiness threshold (the acceptance rule of an
  // unpolished end state, 2 ss_tol + rtol + atol in the max-norm, needs the margin)
  for (double ss : plan.ida_ss) points.push_back({"ida", "ss_tol", ss, ida_sets(ss, 0.1 * ss, false)});
  std::stable_sort(points.begin(), points.end(), [](const Point& a, const Point& b) { return a.strategy < b.strategy; });
  for (const auto& p : points) {
    const Solution sol = timed_run(st, concat(p.sets, g.sets()), opt_.repeats);
    double ew = NAN, eg = NAN;
    if (sol.ok) {
      ew = max_abs_diff(field(sol.out.data, "w_norm"), w_star);
      eg = max_abs_diff(field(sol.out.data, "g"), g_star) / gmax;
    }
    std::cout << fmt::format("  {:<11} {}={:<7g} {:>10} ms {:>8} x floor   err w {:>9} g {:>9}  {}\n", p.strategy,
                             p.parameter, p.value, fmt_num(1e3 * sol.best), fmt_num(sol.best / fl), fmt_num(ew),
                             fmt_num(eg), sol.ok ? "" : sol.status);
    csv_solver_ += fmt::format("{},{},{},{},{},{:g},{},{},{},{},{},{}\n", st.name, st.scene, g.name(), p.strategy,
                               p.parameter, p.value, fmt_num(sol.best), fmt_num(fl), fmt_num(sol.best / fl), fmt_num(ew),
                               fmt_num(eg), sol.ok ? "ok" : sol.status);
    if (sol.ok)
      md_ += fmt::format("| {} | {} = {:g} | {:.3g} | {:.3g} | {} | {} | {:.1e} | {:.1e} |\n", p.strategy, p.parameter, p.value,
                         1e3 * sol.best, sol.best / fl, sol.newton, sol.steps, ew, eg);
    else
      md_ += fmt::format("| {} | {} = {:g} | {} | | | | | |\n", p.strategy, p.parameter, p.value, sol.status);
  }
}

void WorkPrecision::transient_study(const Study& st, const Plan& plan) {
  const Grid& g = plan.transient_grid;
  const std::vector<std::string> base = concat({"series.key=\"\"", "output.snapshots=true"}, g.sets());
  const fs::path path = fs::path(opt_.out_dir) / ("reference_transient_" + st.name + ".json");
  const std::string key = hash_key(st.text + ngf::version + std::to_string(ngf::results_revision) + g.name() + "transient-v1");
  nlohmann::json ref = load_json(path);
  if (ref.value("key", "") != key) {
    std::cout << fmt::format("  transient reference: rtol 1e-10 on {} (once; cached in {})\n", g.name(), path.string());
    // the end time: the start-up reaches steady state (measure 1e-4) in the reference run
    const Solution to_steady = timed_run(
        st, concat(base, {"case.mode=\"transient-to-steady\"", "solver.rtol=1e-10", "solver.atol=1e-12", "solver.ss_tol=1e-4",
                          "solver.polish=false", "output.snapshots=false"}),
        1, 0.0);
    if (!to_steady.ok) throw SolverError("bench: the transient reference failed: " + to_steady.status);
    const double T = to_steady.out.summary["t_final_s"].get<double>();
    std::vector<double> times;
    for (double f : {0.01, 0.03, 0.1, 0.3, 1.0}) times.push_back(f * T);
    std::string tl = "solver.output_times=[";
    for (std::size_t k = 0; k < times.size(); ++k) tl += (k ? "," : "") + fmt::format("{:.17g}", times[k]);
    tl += "]";
    const Solution r = timed_run(st, concat(base, {"case.mode=\"transient\"", "solver.rtol=1e-10", "solver.atol=1e-12",
                                                   fmt::format("solver.t_end={:.17g}", times.back()), tl}),
                                 1, 0.0);
    if (!r.ok) throw SolverError("bench: the transient reference failed: " + r.status);
    ref = {{"key", key},           {"case", st.path},
           {"created", today()},   {"ngf_version", ngf::version},
           {"grid", g.name()},     {"method", "IDA, rtol 1e-10, atol 1e-12, from the case's initial state"},
           {"t_steady_s", T},      {"times", r.out.data.times},
           {"output_times_key", tl}};
    for (const auto& f : r.out.data.series_fields) ref[f.name] = f.values;
    ref["w_wall"] = r.out.summary["w_wall"].get<double>();
    save_json(path, ref);
  } else {
    std::cout << fmt::format("  transient reference: cached {} ({})\n", path.string(), ref.value("created", ""));
  }
  const std::vector<double> times = ref["times"].get<std::vector<double>>();
  const std::vector<double> w_ref = ref["w"].get<std::vector<double>>(), g_ref = ref["g"].get<std::vector<double>>();
  const double w_wall = ref["w_wall"].get<double>();
  const std::size_t cells = w_ref.size() / times.size();
  md_ += fmt::format("\n### {}: transient start-up on {} cells\n\nError at t = {} s (0.01 to 1 times the time the start-up "
                     "takes to reach steady state, {:.4g} s) against IDA at rtol 1e-10: max over times and cells of "
                     "|w - ref| / w_wall and |g - ref| / max ref(t). atol = rtol / 100.\n\n| rtol | time ms | x floor | IDA "
                     "steps | err w | err g |\n|---|---|---|---|---|---|\n",
                     st.name, g.name(), fmt_num(times.front()) + " to " + fmt_num(times.back()),
                     ref["t_steady_s"].get<double>());
  for (double rtol : plan.rtols) {
    const Solution sol = timed_run(st, concat(base, {"case.mode=\"transient\"", fmt::format("solver.rtol={:g}", rtol),
                                                     fmt::format("solver.atol={:g}", 1e-2 * rtol),
                                                     fmt::format("solver.t_end={:.17g}", times.back()),
                                                     ref["output_times_key"].get<std::string>()}),
                                   opt_.repeats);
    double ew = NAN, eg = NAN, fl = NAN;
    std::string status = sol.ok ? "ok" : sol.status;
    if (sol.ok) {
      std::vector<double> w, gg;
      for (const auto& f : sol.out.data.series_fields) (f.name == "w" ? w : gg) = f.values;
      if (sol.out.data.times.size() != times.size() || w.size() != w_ref.size()) {
        status = "failed: the run did not reach every output time (arrested or stopped)";
      } else {
        ew = eg = 0.0;
        for (std::size_t k = 0; k < times.size(); ++k) {
          double gm = 0.0, dw = 0.0, dg = 0.0;
          for (std::size_t i = k * cells; i < (k + 1) * cells; ++i) {
            gm = std::max(gm, std::abs(g_ref[i]));
            dw = std::max(dw, std::abs(w[i] - w_ref[i]));
            dg = std::max(dg, std::abs(gg[i] - g_ref[i]));
          }
          ew = std::max(ew, dw / w_wall);
          eg = std::max(eg, dg / gm);
        }
      }
      fl = floor_of(st, g, sol.out.y);
    }
    std::cout << fmt::format("  rtol={:<7g} {:>10} ms {:>8} x floor {:>7} steps  err w {:>9} g {:>9}  {}\n", rtol,
                             fmt_num(1e3 * sol.best), fmt_num(sol.best / fl), sol.steps, fmt_num(ew), fmt_num(eg),
                             status == "ok" ? "" : status);
    csv_transient_ += fmt::format("{},{},{},{:g},{},{},{},{},{},{},{}\n", st.name, st.scene, g.name(), rtol, fmt_num(sol.best),
                                  fmt_num(fl), fmt_num(sol.best / fl), sol.steps, fmt_num(ew), fmt_num(eg), status);
    if (status == "ok")
      md_ += fmt::format("| {:g} | {:.3g} | {:.3g} | {} | {:.1e} | {:.1e} |\n", rtol, 1e3 * sol.best, sol.best / fl, sol.steps, ew,
                         eg);
    else
      md_ += fmt::format("| {:g} | {} | | | | |\n", rtol, status);
  }
}

int WorkPrecision::run() {
  if (opt_.repeats < 1) throw InputError("bench: --repeats must be at least 1");
  std::vector<fs::path> files;
  if (!fs::is_directory(opt_.cases_dir)) throw InputError("bench: no case directory " + opt_.cases_dir);
  for (const auto& e : fs::directory_iterator(opt_.cases_dir))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<Study> studies;
  for (const auto& f : files) {
    const CaseConfig c = load_case_file(f.string());
    if (c.is_series()) continue;  // series: their single-run counterparts are benchmarked
    if (!c.schedule.empty()) continue;  // protocols: their cost is in BENCHMARKS.md (issue 13), not a strategy study
    const std::string name = f.stem().string();
    if (!opt_.only.empty() && std::find(opt_.only.begin(), opt_.only.end(), name) == opt_.only.end()) continue;
    studies.push_back({name, f.string(), to_string(c.scene), read_text(f.string()), main_scalar(c), is_2d(c.scene)});
  }
  for (const auto& o : opt_.only)
    if (std::none_of(studies.begin(), studies.end(), [&](const Study& s) { return s.name == o; }))
      throw InputError("bench: --only names no single-run case in " + opt_.cases_dir + ": " + o);
  if (studies.empty()) throw InputError("bench: no case files in " + opt_.cases_dir);
  fs::create_directories(opt_.out_dir);
  const auto t_start = std::chrono::steady_clock::now();
  for (const auto& st : studies) {
    const Plan plan = make_plan(st.two_d, opt_.smoke);
    std::cout << fmt::format("{} ({}): steady grid sweep\n", st.name, st.scene);
    steady_study(st, plan);
    std::cout << fmt::format("{}: solver strategies on {}\n", st.name, plan.solver_grid.name());
    solver_study(st, plan);
    std::cout << fmt::format("{}: transient rtol sweep on {}\n", st.name, plan.transient_grid.name());
    transient_study(st, plan);
    if (st.two_d) {
      std::cout << fmt::format("{}: probe sweep (grid values and their in-run Richardson values)\n", st.name);
      probe_study(st, plan);
    }
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  const fs::path dir(opt_.out_dir);
  write_text_atomic((dir / "wp_steady.csv").string(), csv_steady_);
  write_text_atomic((dir / "wp_solver.csv").string(), csv_solver_);
  write_text_atomic((dir / "wp_transient.csv").string(), csv_transient_);
  write_text_atomic((dir / "wp_probes.csv").string(), csv_probes_);
  write_text_atomic((dir / "wp.md").string(),
                    fmt::format("## Work-precision tables ({}, ngf {}, {} repeats{}; {:.0f} s)\n", today(), ngf::version,
                                opt_.repeats, opt_.smoke ? ", smoke size" : "", total) +
                        md_);
  std::cout << fmt::format("written: {}/wp_steady.csv, wp_solver.csv, wp_transient.csv, wp_probes.csv, wp.md ({:.0f} s)\n", opt_.out_dir,
                           total);
  return 0;
}

}  // namespace

int run_work_precision(const WorkPrecisionOptions& opt) { return WorkPrecision(opt).run(); }

}  // namespace ngf
