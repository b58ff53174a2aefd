// Protocols (docs/model.md section 9): a schedule of stages run one after another on one IDA
// session. What is checked here against closed forms and independent solves:
//   - homogeneous planar shear, where the fluidity equation reduces to one ODE per stage with an
//     exact solution (linear at a fixed wall speed, Bernoulli at a fixed wall stress), so the
//     whole recorded transient across stepped drives is checked against it, and its error falls
//     with solver.rtol;
//   - the drive switched off: the fluidity relaxes as exp(-mu_s t / t0), and the wall travel is
//     the exact integral of the prescribed speed;
//   - stage boundaries are breakpoints: no IDA step crosses one, a step lands on each;
//   - after a step of the drive the velocity jumps at once to the momentum balance of the new
//     loads while g is continuous;
//   - the schedule's configuration: round trip through the resolved case, and the errors;
//   - an until-steady stage that ends early moves the later stages;
//   - the split-bottom "shear, compress, shear again" protocol ends on the direct steady state.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"
#include "ngf/errors.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/sim/simulation.hpp"

using namespace ngf;

namespace {

// ---------------------------------------------------------------------------------------------
// Building cases

// One stage of a schedule that sets the scene's drive key (stepped, or ramped over the stage).
struct Leg {
  std::string name;
  double duration = 1.0;
  double drive = 0.0;     // the drive value (stepped to, or the ramp's end)
  bool ramp = false;
  bool until_steady = false;
};

std::string number(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  std::string t = s.str();
  if (t.find_first_of(".eE") == std::string::npos && t.find("inf") == std::string::npos &&
      t.find("nan") == std::string::npos)
    t += ".0";
  return t;
}

std::string schedule_text(const std::string& key, const std::vector<Leg>& legs) {
  std::string out;
  for (const Leg& l : legs) {
    out += "\n[[schedule.stage]]\nname = \"" + l.name + "\"\nduration = " + number(l.duration) + "\n";
    if (l.until_steady) out += "until = \"steady\"\n";
    out += key + " = " + (l.ramp ? "{ ramp_to = " + number(l.drive) + " }" : number(l.drive)) + "\n";
  }
  return out;
}

// Homogeneous planar shear: no gravity (P = P_top everywhere), zero-flux fluidity walls (the
// default), a uniform initial g. Then g stays uniform and w linear in every stage.
constexpr double kP = 100.0;   // Pa
constexpr double kG0 = 0.05;   // initial g (1/s)

std::string homogeneous_planar_text(const std::string& drive_kind) {
  return "[case]\nscene = \"planar_shear\"\nmode = \"transient\"\n"
         "[drive]\nkind = \"" + drive_kind + "\"\n" +
         (drive_kind == "stress" ? std::string("wall_stress = 15.0\n") : std::string()) +
         "[pressure]\ngravity = false\nP_top = " + number(kP) + "\n"
         "[initial]\nkind = \"uniform\"\ng = " + number(kG0) + "\n"
         "[grid]\nn = 20\n";
}

CaseConfig homogeneous_planar(const std::string& drive_kind, const std::vector<Leg>& legs,
                              const std::vector<std::string>& sets = {}, const std::string& extra = "") {
  const std::string key = drive_kind == "stress" ? "drive.wall_stress" : "drive.wall_speed";
  return load_case_text(homogeneous_planar_text(drive_kind) + schedule_text(key, legs) + extra, "protocol_test", sets);
}

// solver.rtol with atol far below it: the tolerance IDA works to is rtol itself (ln g is
// controlled absolutely by rtol + atol, i.e. relatively on g).
std::vector<std::string> tolerance(double rtol) {
  return {"solver.rtol=" + number(rtol), "solver.atol=" + number(1e-3 * rtol)};
}

// ---------------------------------------------------------------------------------------------
// Reading results

const ResultData::Field& series(const RunResult& r, const std::string& name) {
  for (const auto& f : r.data.series_scalars)
    if (f.name == name) return f;
  throw std::runtime_error("no series " + name);
}

const ResultData::Field& snapshots(const RunResult& r, const std::string& name) {
  for (const auto& f : r.data.series_fields)
    if (f.name == name) return f;
  throw std::runtime_error("no snapshots " + name);
}

// The snapshot of field `name` at entry i (n cells).
std::vector<double> snapshot(const RunResult& r, const std::string& name, std::size_t i, int n) {
  const auto& v = snapshots(r, name).values;
  return {v.begin() + static_cast<long>(i) * n, v.begin() + static_cast<long>(i + 1) * n};
}

int entry_kind(const RunResult& r, std::size_t i) { return static_cast<int>(series(r, "entry").values[i]); }
std::size_t entry_stage(const RunResult& r, std::size_t i) { return static_cast<std::size_t>(series(r, "stage").values[i]); }

double stage_start(const RunResult& r, std::size_t k) { return r.summary["stages"][k]["start_s"].get<double>(); }
double stage_end(const RunResult& r, std::size_t k) { return r.summary["stages"][k]["end_s"].get<double>(); }

// ---------------------------------------------------------------------------------------------
// The exact transient of homogeneous planar shear (docs/model.md section 2 with lap(g) = 0):
//   t0 dg/dt = -(mu_s - mu) g - b (s mu g)^alpha g,   s = sqrt(rho d^2 / P),
// with the model's stress ratio mu = sqrt((tau/P)^2 + mu_eps^2).
struct HomogeneousLayer {
  double mu_s, b, alpha, s, t0, L, eps;
  explicit HomogeneousLayer(const CaseConfig& c)
      : mu_s(c.material.mu_s), b(c.material.b), alpha(c.material.alpha),
        s(std::sqrt(c.material.rho * c.material.d * c.material.d / c.pressure.P_top)), t0(c.material.t0),
        L(c.geometry.L), eps(c.solver.mu_eps) {}

  // A fixed stress ratio mu (a stress drive, mu = tau/P; the drive off, mu = mu_eps): the
  // Bernoulli equation t0 dg/dt = a g - c g^(1+alpha), a = mu - mu_s, c = b (s mu)^alpha, linear
  // in v = g^-alpha: t0 dv/dt = -alpha (a v - c).
  double at_stress_ratio(double mu, double g_start, double tau) const {
    const double a = mu - mu_s, c = b * std::pow(s * mu, alpha);
    const double v0 = std::pow(g_start, -alpha);
    const double v = a != 0.0 ? c / a + (v0 - c / a) * std::exp(-alpha * a * tau / t0) : v0 + alpha * c * tau / t0;
    return std::pow(v, -1.0 / alpha);
  }
  // A fixed wall speed V: gdot = |V|/L, mu g = gdot, and the equation is linear in g,
  //   t0 dg/dt = gdot - k g,  k = mu_s + b (s gdot)^alpha,
  // relaxing to g_inf = gdot / k at the rate k / t0. (mu_eps changes mu g by eps^2 g^2 / gdot:
  // nothing.) V = 0 is the drive off: mu = mu_eps exactly (w = 0).
  double at_speed(double V, double g_start, double tau) const {
    if (V == 0.0) return at_stress_ratio(eps, g_start, tau);
    const double gdot = std::abs(V) / L;
    const double k = mu_s + b * std::pow(s * gdot, alpha);
    const double g_inf = gdot / k;
    return g_inf + (g_start - g_inf) * std::exp(-k * tau / t0);
  }
};

// The largest relative deviation of the recorded transient of a homogeneous layer from the exact
// one, over every entry (requested, stage starts and ends); g of each stage start chained from the
// exact solution itself (a global error), at the stage start times the run reports (an early end
// moves them). `exact(k, g_start, tau)` is stage k's solution. Also asserts homogeneity: every
// snapshot of g uniform to `spread` (IDA's Newton leaves w linear only to its tolerance, so the
// cells' stress ratios differ at that level: the uniform state is exact, its computation is not).
template <class Exact>
double max_relative_error(const RunResult& r, int cells, double g0, double spread, const Exact& exact) {
  const std::size_t n_stages = r.summary["stages"].size();
  std::vector<double> g_start(n_stages + 1, g0);
  for (std::size_t k = 0; k < n_stages; ++k) g_start[k + 1] = exact(k, g_start[k], stage_end(r, k) - stage_start(r, k));
  const auto& max_g = series(r, "max_g").values;
  double err = 0.0;
  for (std::size_t i = 0; i < r.data.times.size(); ++i) {
    const std::size_t k = entry_stage(r, i);
    const double g_exact = exact(k, g_start[k], r.data.times[i] - stage_start(r, k));
    err = std::max(err, std::abs(max_g[i] / g_exact - 1.0));
    const std::vector<double> g = snapshot(r, "g", i, cells);
    const auto [lo, hi] = std::minmax_element(g.begin(), g.end());
    EXPECT_LT(*hi / *lo - 1.0, spread) << "g not uniform at t = " << r.data.times[i];
    err = std::max(err, std::abs(*lo / g_exact - 1.0));
  }
  return err;
}

// Records every internal IDA step: time and the stage it belongs to.
class StepRecorder final : public Observer {
 public:
  void begin(const TimeLoop& loop) override { loop_ = &loop; }
  bool after_step(double t, const double*, const double*) override {
    times.push_back(t);
    stages.push_back(loop_->stage);
    return false;
  }
  std::vector<double> times;
  std::vector<std::size_t> stages;

 private:
  const TimeLoop* loop_ = nullptr;
};

void expect_contains(const std::string& msg, const std::string& part) {
  EXPECT_NE(msg.find(part), std::string::npos) << "'" << part << "' not in: " << msg;
}

std::string stage_table(const std::string& name, const std::string& body) {
  return "\n[[schedule.stage]]\nname = \"" + name + "\"\n" + body;
}

// The message of the InputError that loading `text` (with `sets`) raises; "" (and a failure) if none.
std::string input_error(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    load_case_text(text, "bad_schedule", sets);
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return "";
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// 1. Stepped wall speeds of homogeneous planar shear follow the exact transient.
//
// Without gravity and with zero-flux fluidity walls a uniform g stays uniform and w linear, so
// gdot = V/L and the fluidity equation is linear in g at each wall speed: g relaxes from its value
// at the step (g is continuous) to gdot/k at the rate k/t0, k = mu_s + b (sqrt(rho d^2/P) gdot)^alpha.
// The recorded transient (every output, both entries at each step) is compared with the exact
// solution chained over three stepped speeds; the error is IDA's global error, and it falls with
// solver.rtol.
TEST(ProtocolExact, SteppedWallSpeedFollowsTheExactTransient) {
  const std::vector<Leg> legs = {{"slow", 3.0, 1e-3}, {"fast", 3.0, 4e-3}, {"slower", 3.0, 5e-4}};
  double err[2] = {0.0, 0.0};
  const double rtols[2] = {1e-5, 1e-8};
  for (int j = 0; j < 2; ++j) {
    const CaseConfig c = homogeneous_planar("speed", legs, tolerance(rtols[j]));
    const HomogeneousLayer layer(c);
    const RunResult r = Simulation(c).run();
    ASSERT_EQ(r.summary["stages"].size(), legs.size());
    // the steps are recorded twice, the end of one stage and the start of the next at one time
    int boundary_entries = 0;
    for (std::size_t i = 0; i + 1 < r.data.times.size(); ++i)
      if (entry_kind(r, i) == 2 && entry_kind(r, i + 1) == 1) {
        EXPECT_EQ(r.data.times[i], r.data.times[i + 1]);
        ++boundary_entries;
      }
    EXPECT_EQ(boundary_entries, 2);
    err[j] = max_relative_error(r, c.grid.n, kG0, 10 * rtols[j], [&](std::size_t k, double g, double tau) {
      return layer.at_speed(legs[k].drive, g, tau);
    });
    std::printf("[ stepped speed ] rtol %.0e: max relative error of g %.3e (%.1f rtol), %zu entries, %ld IDA steps\n",
                rtols[j], err[j], err[j] / rtols[j], r.data.times.size(), r.summary["stats"]["ida"]["steps"].get<long>());
  }
  EXPECT_LT(err[0], 50 * rtols[0]);
  EXPECT_LT(err[1], 50 * rtols[1]);
  EXPECT_LT(err[1], err[0] / 10.0);
}

// The same with a stepped wall stress: the stress ratio mu = tau/P is fixed in each stage (the
// bottom wall at rest, the top a traction: still homogeneous), and the fluidity equation is a
// Bernoulli equation, t0 dg/dt = (mu - mu_s) g - b (sqrt(rho d^2/P) mu)^alpha g^(1+alpha), linear
// in g^-alpha. Above mu_s g grows towards g_loc(mu); below it (8 Pa: mu = 0.08) g decays.
TEST(ProtocolExact, SteppedWallStressFollowsTheExactBernoulliTransient) {
  const std::vector<Leg> legs = {{"moderate", 3.0, 15.0}, {"strong", 3.0, 25.0}, {"sub-yield", 3.0, 8.0}};
  double err[2] = {0.0, 0.0};
  const double rtols[2] = {1e-5, 1e-8};
  for (int j = 0; j < 2; ++j) {
    const CaseConfig c = homogeneous_planar("stress", legs, tolerance(rtols[j]));
    const HomogeneousLayer layer(c);
    const RunResult r = Simulation(c).run();
    ASSERT_EQ(r.summary["stages"].size(), legs.size());
    err[j] = max_relative_error(r, c.grid.n, kG0, 10 * rtols[j], [&](std::size_t k, double g, double tau) {
      const double q = legs[k].drive / kP;
      return layer.at_stress_ratio(std::sqrt(q * q + layer.eps * layer.eps), g, tau);
    });
    // the wall stress is the prescribed one at every entry
    const auto& tau = series(r, "wall_shear_stress").values;
    for (std::size_t i = 0; i < tau.size(); ++i)
      EXPECT_NEAR(tau[i], legs[entry_stage(r, i)].drive, 1e-12 * 25.0) << "t = " << r.data.times[i];
    std::printf("[ stepped stress ] rtol %.0e: max relative error of g %.3e (%.1f rtol)\n", rtols[j], err[j],
                err[j] / rtols[j]);
  }
  EXPECT_LT(err[0], 50 * rtols[0]);
  EXPECT_LT(err[1], 50 * rtols[1]);
  EXPECT_LT(err[1], err[0] / 10.0);
}

// ---------------------------------------------------------------------------------------------
// 2. The drive off: exponential decay, and the wall travel.
//
// With the wall at rest there is no shear (w = 0), and with zero-flux walls the homogeneous
// fluidity only relaxes: t0 dg/dt = -(mu_s - mu) g - b (sqrt(rho d^2/P) mu g)^alpha g at
// mu = mu_eps, i.e. g = g(t_pause) exp(-mu_s (t - t_pause)/t0) up to the regularisation. Note
// that the latter is not negligible at the default mu_eps = 1e-9: alpha < 1 makes the b term
// b (sqrt(rho d^2/P) mu_eps g)^alpha ~ 2e-5 (against mu_s = 0.1), so the pause is compared with
// the exact Bernoulli solution at mu = mu_eps, and, at mu_eps = 1e-30 where that term is 4e-13,
// with the plain exponential. The wall travel is the integral of the prescribed speed: exact
// (to round-off) for steps and ramps alike, constant through a pause.
namespace {

// A piece of a prescribed wall speed: linear from v0 to v1 over [start, start + duration].
struct SpeedPiece {
  double start, duration, v0, v1;
  double travel(double tau) const { return v0 * tau + 0.5 * (v1 - v0) * tau * tau / duration; }
};

// The pieces of `legs` followed by the step-wise shorthand (count x (speed for travel/|speed|,
// then 0 for pause)), from a wall speed v_initial.
std::vector<SpeedPiece> speed_pieces(const std::vector<Leg>& legs, double v_initial, double sw_speed, double sw_travel,
                                     double sw_pause, int sw_count) {
  std::vector<SpeedPiece> p;
  double t = 0.0, v = v_initial;
  for (const Leg& l : legs) {
    p.push_back({t, l.duration, l.ramp ? v : l.drive, l.drive});
    t += l.duration;
    v = l.drive;
  }
  for (int k = 0; k < sw_count; ++k) {
    const double d = sw_travel / std::abs(sw_speed);
    p.push_back({t, d, sw_speed, sw_speed});
    t += d;
    p.push_back({t, sw_pause, 0.0, 0.0});
    t += sw_pause;
  }
  return p;
}

}  // namespace

TEST(ProtocolDriveOff, PausedFluidityDecaysExponentiallyAndTravelIsExact) {
  const std::vector<Leg> legs = {{"shear", 2.0, 1e-3},          {"ramp up", 3.0, 4e-3, true}, {"rest", 4.0, 0.0},
                                 {"shear again", 1.0, 2e-3},    {"ramp down", 1.0, 0.0, true}, {"rest again", 2.0, 0.0}};
  const std::string stepwise = "\n[schedule.stepwise]\nspeed = 0.01\ntravel = 0.002\npause = 1.5\ncount = 2\n";
  const std::vector<SpeedPiece> pieces = speed_pieces(legs, 1e-3, 0.01, 0.002, 1.5, 2);
  const double rtol = 1e-8;
  for (const double mu_eps : {1e-9, 1e-30}) {
    SCOPED_TRACE("solver.mu_eps = " + number(mu_eps));
    std::vector<std::string> sets = tolerance(rtol);
    sets.push_back("solver.mu_eps=" + number(mu_eps));
    const CaseConfig c = homogeneous_planar("speed", legs, sets, stepwise);
    const HomogeneousLayer layer(c);
    const RunResult r = Simulation(c).run();
    ASSERT_EQ(r.summary["stages"].size(), pieces.size());
    const auto& max_g = series(r, "max_g").values;
    const auto& travel = series(r, "wall_travel").values;
    const double total = pieces.back().start + pieces.back().duration;
    std::vector<double> travel_before(pieces.size() + 1, 0.0);
    for (std::size_t k = 0; k < pieces.size(); ++k)
      travel_before[k + 1] = travel_before[k] + pieces[k].travel(pieces[k].duration);
    double err_bernoulli = 0.0, err_exp = 0.0, err_travel = 0.0;
    double g_pause = NAN, travel_pause = NAN;
    for (std::size_t i = 0; i < r.data.times.size(); ++i) {
      const std::size_t k = entry_stage(r, i);
      const SpeedPiece& p = pieces[k];
      const double t = r.data.times[i], tau = t - p.start;
      EXPECT_NEAR(stage_start(r, k), p.start, 1e-15 * total);
      // the travel: the exact integral of the prescribed speed
      err_travel = std::max(err_travel, std::abs(travel[i] - (travel_before[k] + p.travel(tau))));
      if (p.v0 != 0.0 || p.v1 != 0.0) continue;
      // a pause: from its first entry on
      if (entry_kind(r, i) == 1) {
        g_pause = max_g[i];
        travel_pause = travel[i];
      }
      EXPECT_EQ(travel[i], travel_pause) << "the wall travels while at rest, t = " << t;
      err_bernoulli = std::max(err_bernoulli, std::abs(max_g[i] / layer.at_speed(0.0, g_pause, tau) - 1.0));
      err_exp = std::max(err_exp, std::abs(max_g[i] / (g_pause * std::exp(-layer.mu_s * tau / layer.t0)) - 1.0));
    }
    std::printf("[ drive off ] mu_eps %.0e: pause vs Bernoulli(mu_eps) %.3e, vs exp(-mu_s t/t0) %.3e; travel error %.3e m "
                "of %.6g m\n",
                mu_eps, err_bernoulli, err_exp, err_travel, travel_before.back());
    EXPECT_LT(err_bernoulli, 50 * rtol);
    if (mu_eps < 1e-20) {
      EXPECT_LT(err_exp, 50 * rtol);
    }
    EXPECT_LT(err_travel, 1e-14 * travel_before.back());
    EXPECT_NEAR(r.summary["wall_travel"].get<double>(), travel_before.back(), 1e-14 * travel_before.back());
    for (std::size_t k = 0; k < pieces.size(); ++k)
      EXPECT_NEAR(r.summary["stages"][k]["wall_travel"].get<double>(), travel_before[k + 1], 1e-14 * travel_before.back())
          << r.summary["stages"][k]["name"];
  }
}

// ---------------------------------------------------------------------------------------------
// 3. Stage boundaries are breakpoints of the integration: a step of a drive (or the kink of a
// ramp) is a discontinuity of the equations, and a BDF step across it would smear it. No IDA step
// of a stage goes beyond the stage's end, one lands exactly on it, and the next stage's steps all
// come after it. Annular shear (a non-uniform flow), with steps, ramps, a pause, a load ramp and
// the step-wise shorthand, and durations that are not binary fractions.
TEST(ProtocolBreakpoints, NoStepCrossesAStageBoundary) {
  const std::string text = R"(
[case]
scene = "annular"
mode = "transient"
[grid]
n = 40
[solver]
n_out = 8
[[schedule.stage]]
name = "start"
duration = 0.7
drive.inner_speed = 0.01
[[schedule.stage]]
name = "ramp"
duration = 1.3
drive.inner_speed = { ramp_to = 0.03 }
pressure.P_top = { ramp_to = 150.0 }
[[schedule.stage]]
name = "short"
duration = 0.1
drive.inner_speed = 0.02
[[schedule.stage]]
name = "stop"
duration = 0.3
drive.inner_speed = 0.0
[[schedule.stage]]
name = "long"
duration = 2.9
drive.inner_speed = 0.015
[schedule.stepwise]
speed = 0.05
travel = 0.01
pause = 0.3
count = 2
)";
  for (const std::string outputs : {"", "solver.output_times=[0, 0.35, 0.7, 1.1, 2.0, 2.1, 4.0, 5.3, 5.9]"}) {
    SCOPED_TRACE(outputs.empty() ? "log-spaced outputs per stage" : outputs);
    std::vector<std::string> sets;
    if (!outputs.empty()) sets.push_back(outputs);
    Simulation sim(load_case_text(text, "breakpoints", sets));
    auto steps = std::make_shared<StepRecorder>();
    sim.add_observer(steps);
    const RunResult r = sim.run();
    const auto& stages = r.summary["stages"];
    ASSERT_EQ(stages.size(), 9u);  // five listed, two steps and two pauses
    ASSERT_FALSE(steps->times.empty());
    EXPECT_TRUE(std::is_sorted(steps->times.begin(), steps->times.end()));
    double planned = 0.0;
    for (std::size_t k = 0; k < stages.size(); ++k) {
      const double start = stages[k]["start_s"].get<double>(), end = stages[k]["end_s"].get<double>();
      SCOPED_TRACE("stage " + stages[k]["name"].get<std::string>());
      EXPECT_EQ(stages[k]["end_reason"], "duration");
      // the stage ends exactly where it was planned to, and the next one starts there
      EXPECT_EQ(end, stages[k]["planned_end_s"].get<double>());
      planned += schedule_stages(sim.config())[k].duration;
      EXPECT_NEAR(end, planned, 1e-14 * planned);
      if (k > 0) {
        EXPECT_EQ(start, stages[k - 1]["end_s"].get<double>());
      }
      // the steps of stage k lie in (start, end], the last one on the end
      double last = -INFINITY;
      long n = 0;
      for (std::size_t i = 0; i < steps->times.size(); ++i) {
        if (steps->stages[i] != k) continue;
        EXPECT_GT(steps->times[i], start);
        EXPECT_LE(steps->times[i], end);
        last = std::max(last, steps->times[i]);
        ++n;
      }
      EXPECT_EQ(n, stages[k]["ida_steps"].get<long>());
      EXPECT_EQ(last, end) << "no step lands on the boundary";
      // no two consecutive steps straddle the boundary
      for (std::size_t i = 1; i < steps->times.size(); ++i)
        EXPECT_FALSE(steps->times[i - 1] < end && end < steps->times[i])
            << "a step from " << steps->times[i - 1] << " to " << steps->times[i] << " crosses " << end;
      // one stage-start and one stage-end entry, at the boundaries
      int starts = 0, ends = 0;
      for (std::size_t i = 0; i < r.data.times.size(); ++i) {
        if (entry_stage(r, i) != k) continue;
        EXPECT_GE(r.data.times[i], start);
        EXPECT_LE(r.data.times[i], end);
        if (entry_kind(r, i) == 1) {
          ++starts;
          EXPECT_EQ(r.data.times[i], start);
        }
        if (entry_kind(r, i) == 2) {
          ++ends;
          EXPECT_EQ(r.data.times[i], end);
        }
      }
      EXPECT_EQ(starts, 1);
      EXPECT_EQ(ends, 1);
    }
    EXPECT_EQ(r.summary["t_final_s"].get<double>(), stages.back()["end_s"].get<double>());
  }
}

// ---------------------------------------------------------------------------------------------
// 4. Consistent values after a jump. The velocity is algebraic: when a stage steps the wall
// speed, w must jump at once to the momentum balance of the new loads, while g (differential)
// is continuous. In annular shear (a non-uniform profile) the state recorded at a stage start
// must satisfy the momentum rows of a model built independently from the case at that stage's
// values, to round-off; the state at the end of the stage before, at the same time, must not
// (the jump is real), and g must be the same in both.
namespace {

// The model of the case `c` without its schedule, at the drive and load values `v`.
std::unique_ptr<AntiPlaneModel> model_at(const CaseConfig& c, const DriveValues& v) {
  CaseConfig plain = c;
  plain.schedule = {};
  const auto scene = Scene::create(with_schedule_values(plain, v));
  return std::make_unique<AntiPlaneModel>(scene->specify(scene->grid(), plain.form).spec);
}

// The state vector of entry i from the w and g snapshots.
std::vector<double> state_of(const RunResult& r, std::size_t i, int cells) {
  const std::vector<double> w = snapshot(r, "w", i, cells), g = snapshot(r, "g", i, cells);
  std::vector<double> y(2 * cells);
  for (int c = 0; c < cells; ++c) {
    y[AntiPlaneModel::iw(c)] = w[c];
    y[AntiPlaneModel::iu(c)] = std::log(g[c]);
  }
  return y;
}

// max over cells of |F_w| / residual scale: the momentum balance of the state in model m.
double momentum_residual(const AntiPlaneModel& m, const std::vector<double>& y, double t) {
  std::vector<double> F(m.size()), scale(m.size()), yp(m.size(), 0.0);
  EXPECT_EQ(m.residual(t, y.data(), yp.data(), F.data()), 0);
  m.residual_scales(scale.data());
  double r = 0.0;
  for (int c = 0; c < m.cells(); ++c) r = std::max(r, std::abs(F[AntiPlaneModel::iw(c)]) / scale[AntiPlaneModel::iw(c)]);
  return r;
}

}  // namespace

TEST(ProtocolJump, VelocityJumpsToTheNewMomentumBalanceAndGIsContinuous) {
  const std::string text = R"(
[case]
scene = "annular"
mode = "transient"
[grid]
n = 40
[solver]
n_out = 6
[[schedule.stage]]
name = "slow"
duration = 2.0
drive.inner_speed = 0.01
[[schedule.stage]]
name = "fast"
duration = 2.0
drive.inner_speed = 0.03
[[schedule.stage]]
name = "slow under load"
duration = 2.0
drive.inner_speed = 0.005
pressure.P_top = 200.0
)";
  const CaseConfig c = load_case_text(text, "jump", {});
  const std::vector<DriveValues> values = {{{"drive.inner_speed", 0.01}, {"pressure.P_top", 100.0}},
                                           {{"drive.inner_speed", 0.03}, {"pressure.P_top", 100.0}},
                                           {{"drive.inner_speed", 0.005}, {"pressure.P_top", 200.0}}};
  const RunResult r = Simulation(c).run();
  const int n = c.grid.n;
  const auto& torque = series(r, "torque_per_height").values;
  int jumps = 0;
  for (std::size_t i = 0; i + 1 < r.data.times.size(); ++i) {
    if (!(entry_kind(r, i) == 2 && entry_kind(r, i + 1) == 1)) continue;
    const std::size_t k = entry_stage(r, i + 1);
    SCOPED_TRACE("start of stage " + std::to_string(k));
    ASSERT_EQ(entry_stage(r, i), k - 1);
    ASSERT_EQ(r.data.times[i], r.data.times[i + 1]);
    const double t = r.data.times[i];
    const auto before = model_at(c, values[k - 1]), after = model_at(c, values[k]);
    const std::vector<double> y_end = state_of(r, i, n), y_start = state_of(r, i + 1, n);
    // each state is in momentum balance with the loads of its own stage, to round-off
    const double res_start = momentum_residual(*after, y_start, t), res_end = momentum_residual(*before, y_end, t);
    EXPECT_LT(res_start, 1e-12);
    EXPECT_LT(res_end, 1e-12);
    // the state of the stage before is not in balance with the new loads: the jump is needed
    const double res_stale = momentum_residual(*after, y_end, t);
    EXPECT_GT(res_stale, 1e-3);
    std::printf("[ jump ] stage %zu at t = %g: momentum residual %.2e at its start (%.2e at the end of the stage "
                "before; the stale state in the new loads: %.2e)\n",
                k, t, res_start, res_end, res_stale);
    // g is continuous, bit for bit; w and the torque jump
    EXPECT_EQ(snapshot(r, "g", i, n), snapshot(r, "g", i + 1, n));
    const std::vector<double> w0 = snapshot(r, "w", i, n), w1 = snapshot(r, "w", i + 1, n);
    const double ratio = values[k].at("drive.inner_speed") / values[k - 1].at("drive.inner_speed");
    // at fixed g momentum balance is linear in w: the profile scales with the wall speed (P_top
    // scales P/g uniformly, which leaves w unchanged)
    for (int cc = 0; cc < n; ++cc) EXPECT_NEAR(w1[cc], ratio * w0[cc], 1e-12 * std::abs(ratio * w0[0])) << "cell " << cc;
    const double P_ratio = values[k].at("pressure.P_top") / values[k - 1].at("pressure.P_top");
    EXPECT_NEAR(torque[i + 1], ratio * P_ratio * torque[i], 1e-10 * torque[i + 1]);
    ++jumps;
  }
  EXPECT_EQ(jumps, 2);
}

// ---------------------------------------------------------------------------------------------
// 5. The schedule's configuration: the resolved case (written beside every result) holds the
// schedule and loads back to the same stages; what a scene or mode cannot run is refused at
// load, naming the stage or key.
TEST(ProtocolConfig, ScheduleRoundTripsThroughTheResolvedCase) {
  const std::string text = homogeneous_planar_text("speed") + R"(
[[schedule.stage]]
name = "spin-up"
duration = 300.0
until = "steady"
drive.wall_speed = 1e-3
[[schedule.stage]]
name = "ramp and load"
duration = 2.5
drive.wall_speed = { ramp_to = 4.000000000000001e-3 }
pressure.P_top = { ramp_to = 123.456 }
[[schedule.stage]]
duration = 0.1
drive.wall_speed = 0.0
[schedule.stepwise]
speed = -0.01
travel = 0.002
pause = 0.7
count = 3
)";
  const CaseConfig c = load_case_text(text, "round_trip", {});
  const std::string resolved = resolved_toml(c);
  const CaseConfig back = load_case_text(resolved, "round_trip", {});
  const auto& a = c.schedule, &b = back.schedule;
  ASSERT_EQ(b.stages.size(), a.stages.size());
  EXPECT_EQ(a.stages[2].name, "stage 3");  // an unnamed stage is named by its place
  for (std::size_t k = 0; k < a.stages.size(); ++k) {
    SCOPED_TRACE(a.stages[k].name);
    EXPECT_EQ(b.stages[k].name, a.stages[k].name);
    EXPECT_EQ(b.stages[k].duration, a.stages[k].duration);
    EXPECT_EQ(b.stages[k].until_steady, a.stages[k].until_steady);
    ASSERT_EQ(b.stages[k].settings.size(), a.stages[k].settings.size());
    for (std::size_t j = 0; j < a.stages[k].settings.size(); ++j) {
      EXPECT_EQ(b.stages[k].settings[j].key, a.stages[k].settings[j].key);
      EXPECT_EQ(b.stages[k].settings[j].value, a.stages[k].settings[j].value);  // bit for bit
      EXPECT_EQ(b.stages[k].settings[j].ramp, a.stages[k].settings[j].ramp);
    }
  }
  EXPECT_EQ(b.stepwise.speed, a.stepwise.speed);
  EXPECT_EQ(b.stepwise.travel, a.stepwise.travel);
  EXPECT_EQ(b.stepwise.pause, a.stepwise.pause);
  EXPECT_EQ(b.stepwise.count, a.stepwise.count);
  // the same plan: stages (the shorthand expanded), times and values
  const Protocol pa(c), pb(back);
  ASSERT_EQ(pb.stages().size(), pa.stages().size());
  EXPECT_EQ(pa.stages().size(), 3u + 2u * 3u);
  for (std::size_t k = 0; k < pa.stages().size(); ++k) {
    SCOPED_TRACE(pa.stages()[k].name);
    EXPECT_EQ(pb.stages()[k].name, pa.stages()[k].name);
    EXPECT_EQ(pb.stages()[k].start, pa.stages()[k].start);
    EXPECT_EQ(pb.stages()[k].end, pa.stages()[k].end);
    EXPECT_EQ(pb.stages()[k].until_steady, pa.stages()[k].until_steady);
    EXPECT_EQ(pb.stages()[k].from, pa.stages()[k].from);
    EXPECT_EQ(pb.stages()[k].to, pa.stages()[k].to);
    EXPECT_EQ(pb.stages()[k].ramps, pa.stages()[k].ramps);
    EXPECT_EQ(pb.stages()[k].drive_off, pa.stages()[k].drive_off);
  }
  EXPECT_EQ(back.solver.t_end, c.solver.t_end);
  // and writing it again gives the same text (the resolved case is a fixed point), but for the
  // "# set" / "# default" notes: every key of a resolved case is set
  auto values_only = [](const std::string& t) {
    std::istringstream in(t);
    std::string out, line;
    for (const std::string set = "  # set", def = "  # default"; std::getline(in, line);) {
      if (line.ends_with(set)) line.resize(line.size() - set.size());
      if (line.ends_with(def)) line.resize(line.size() - def.size());
      out += line + "\n";
    }
    return out;
  };
  EXPECT_EQ(values_only(resolved_toml(back)), values_only(resolved));
}

TEST(ProtocolConfig, WhatASceneOrModeCannotRunIsRefusedNamingTheStageOrKey) {
  const std::string planar = homogeneous_planar_text("speed");
  const auto stage = stage_table;
  const auto contains = expect_contains;
  std::string m;
  // a key the scene (or its drive kind) does not take
  m = input_error(planar + stage("kick", "duration = 1.0\ndrive.wall_stress = 20.0\n"));
  contains(m, "'kick'");
  contains(m, "drive.wall_speed");  // what the scene takes
  m = input_error(planar + stage("spin", "duration = 1.0\ndrive.omega0 = 0.02\n"));
  contains(m, "'spin'");
  m = input_error(planar + stage("bad key", "duration = 1.0\ndrive.speed = 0.02\n"));
  contains(m, "'bad key'");
  // a negative (or zero) duration (after a stage of positive duration: a schedule of no positive
  // total length is refused as solver.t_end <= 0 first, see the DISABLED test below)
  const std::string first = stage("first", "duration = 5.0\n");
  m = input_error(planar + first + stage("back in time", "duration = -1.0\ndrive.wall_speed = 1e-3\n"));
  contains(m, "'back in time'");
  contains(m, "duration");
  m = input_error(planar + first + stage("instant", "duration = 0.0\n"));
  contains(m, "'instant'");
  // a schedule runs in time: not in a steady solve
  m = input_error(planar + stage("shear", "duration = 1.0\n"), {"case.mode=\"steady\""});
  contains(m, "schedule");
  contains(m, "case.mode");
  // a negative top pressure in a stage
  m = input_error(planar + stage("suction", "duration = 1.0\npressure.P_top = -5.0\n"));
  contains(m, "'suction'");
  contains(m, "pressure.P_top");
  // the step-wise shorthand needs a speed drive
  m = input_error(homogeneous_planar_text("stress") + first + "\n[schedule.stepwise]\nspeed = 0.01\ntravel = 0.002\npause = 1.0\ncount = 3\n");
  contains(m, "schedule.stepwise");
  // an unknown key in a stage, and a ramp written wrongly
  m = input_error(planar + stage("typo", "duration = 1.0\nuntill = \"steady\"\n"));
  contains(m, "untill");
  m = input_error(planar + stage("ramp", "duration = 1.0\ndrive.wall_speed = { ramp = 2e-3 }\n"));
  contains(m, "drive.wall_speed");
  m = input_error(planar + stage("no duration", "drive.wall_speed = 2e-3\n"));
  contains(m, "duration");
  // a schedule is not set from the command line
  m = input_error(planar + stage("shear", "duration = 1.0\n"), {"schedule.x=1"});
  contains(m, "schedule.x");
  m = input_error(planar, {"schedule.stepwise.count=2"});
  contains(m, "schedule.stepwise.count");
  // a pause that would decay g by more than 100 decades (mu_s t / t0 / ln 10 > 100: t > 2303 s
  // for the hydrogel), listed or in the shorthand; 2200 s (96 decades) loads
  m = input_error(planar + stage("long rest", "duration = 2400.0\ndrive.wall_speed = 0.0\n"));
  contains(m, "'long rest'");
  contains(m, "decades");
  m = input_error(planar + "\n[schedule.stepwise]\nspeed = 0.01\ntravel = 0.002\npause = 2400.0\ncount = 1\n");
  contains(m, "pause 1");
  EXPECT_NO_THROW(load_case_text(planar + stage("rest", "duration = 2200.0\ndrive.wall_speed = 0.0\n"), "ok", {}));
}

// ---------------------------------------------------------------------------------------------
// 6. An until-steady stage that becomes steady before its cap ends there, and moves the later
// stages: the next one starts at that time and lasts its full duration. The homogeneous layer
// relaxes at the rate k/t0 (about 0.12 / s), so its steady measure max |t0 dg/dt| / g falls below
// solver.ss_tol = 1e-6 after some 100 s, long before the 1000-s cap; the transient stays the
// exact one across the early end.
TEST(ProtocolEarlyEnd, SteadyStageEndsEarlyAndTheNextStartsThen) {
  const std::vector<Leg> legs = {{"spin-up", 1000.0, 1e-3, false, true}, {"faster", 2.0, 2e-3}, {"slow", 3.0, 5e-4}};
  const double rtol = 1e-8;
  const CaseConfig c = homogeneous_planar("speed", legs, tolerance(rtol));
  EXPECT_EQ(c.solver.t_end, 1005.0);  // the plan
  const HomogeneousLayer layer(c);
  const RunResult r = Simulation(c).run();
  const auto& st = r.summary["stages"];
  ASSERT_EQ(st.size(), 3u);
  EXPECT_EQ(st[0]["end_reason"], "steady");
  const double t_steady = st[0]["time_to_steady_s"].get<double>();
  EXPECT_GT(t_steady, 10.0);
  EXPECT_LT(t_steady, 1000.0);
  EXPECT_EQ(st[0]["end_s"].get<double>(), t_steady);  // it ends at the step the detector fired on
  EXPECT_EQ(st[0]["planned_end_s"].get<double>(), 1000.0);
  for (std::size_t k = 1; k < 3; ++k) {
    SCOPED_TRACE(st[k]["name"].get<std::string>());
    EXPECT_EQ(st[k]["end_reason"], "duration");
    EXPECT_EQ(st[k]["start_s"].get<double>(), st[k - 1]["end_s"].get<double>());
    EXPECT_NEAR(st[k]["end_s"].get<double>() - st[k]["start_s"].get<double>(), legs[k].duration, 1e-12 * t_steady);
    EXPECT_EQ(st[k]["end_s"].get<double>(), st[k]["planned_end_s"].get<double>());
  }
  EXPECT_EQ(r.summary["t_final_s"].get<double>(), st[2]["end_s"].get<double>());
  // the /stages data say the same
  for (const auto& f : r.data.stages) {
    ASSERT_EQ(f.values.size(), 3u) << f.name;
    if (f.name == "start_s") {
      EXPECT_EQ(f.values[1], t_steady);
    } else if (f.name == "end_s") {
      EXPECT_EQ(f.values[0], t_steady);
    } else if (f.name == "time_to_steady_s") {
      EXPECT_EQ(f.values[0], t_steady);
    } else if (f.name == "end_reason") {
      EXPECT_EQ(f.values, (std::vector<double>{1, 0, 0}));
    }
  }
  // at the early end g is g_inf = gdot/k of the first speed (steady to ss_tol)
  const double gdot = 1e-3 / c.geometry.L, g_inf = gdot / (layer.mu_s + layer.b * std::pow(layer.s * gdot, layer.alpha));
  // (an early end is recorded as entry 3, an early stop, at the end of the stage)
  std::size_t i_end = 0;
  while (i_end < r.data.times.size() && entry_stage(r, i_end) == 0) ++i_end;
  ASSERT_GT(i_end, 0u);
  --i_end;
  EXPECT_EQ(entry_kind(r, i_end), 3);
  EXPECT_EQ(r.data.times[i_end], t_steady);
  EXPECT_EQ(entry_kind(r, i_end + 1), 1);
  EXPECT_EQ(r.data.times[i_end + 1], t_steady);
  EXPECT_NEAR(series(r, "max_g").values[i_end], g_inf, 1e-5 * g_inf);
  // the entries of the moved stages lie within them, and the whole transient is the exact one
  for (std::size_t i = 0; i < r.data.times.size(); ++i) {
    const std::size_t k = entry_stage(r, i);
    EXPECT_GE(r.data.times[i], stage_start(r, k));
    EXPECT_LE(r.data.times[i], stage_end(r, k));
  }
  const double err = max_relative_error(r, c.grid.n, kG0, 10 * rtol, [&](std::size_t k, double g, double tau) {
    return layer.at_speed(legs[k].drive, g, tau);
  });
  std::printf("[ early end ] steady after %.4g s of the 1000-s cap; max relative error of g %.3e (%.1f rtol)\n", t_steady,
              err, err / rtol);
  EXPECT_LT(err, 50 * rtol);
}

// ---------------------------------------------------------------------------------------------
// 7. The compress protocol of the split-bottom cell (cases/sbsc_compress_H50.toml, small):
// shear the unconfined packing until steady, stop the disk while the plate load ramps to
// 100 Pa, shear again until steady. A steady state does not remember its history, so the end
// must be the steady state solved directly at the end values (omega0, P_top = 100 Pa), to the
// polish tolerance: both are KINSOL-polished steady states of the same equations on the same grid.
//
// The case's own P_top is the plate's 100 Pa and the first stage sets 0: the grid of a case is
// built once from its constant values, and the split-bottom z grid pins a face at the depth where
// P reaches P_min, which exists only without a plate. With P_top = 0 as the case value the
// protocol would run on that pinned grid, a different (equally valid) grid from the direct
// solve's: their steady states differ by the discretisation error, up to 10 % at a probe on
// this 20 x 10 grid.
TEST(ProtocolCompress, EndOfTheCompressProtocolIsTheDirectSteadyState) {
  const std::string common = R"(
[case]
scene = "split_bottom"
mode = "MODE"
[drive]
omega0 = 0.02
[pressure]
P_top = 100.0
[grid]
nr = 20
nz = 10
[solver]
n_out = 5
)";
  auto with_mode = [&](const std::string& mode) {
    std::string t = common;
    t.replace(t.find("MODE"), 4, mode);
    return t;
  };
  const std::string schedule = R"(
[[schedule.stage]]
name = "shear unconfined"
duration = 2000.0
until = "steady"
pressure.P_top = 0.0
[[schedule.stage]]
name = "compress"
duration = 5.0
drive.omega0 = 0.0
pressure.P_top = { ramp_to = 100.0 }
[[schedule.stage]]
name = "shear under the plate"
duration = 2000.0
drive.omega0 = 0.02
)";
  const RunResult p = Simulation(load_case_text(with_mode("transient-to-steady") + schedule, "compress", {})).run();
  const RunResult d = Simulation(load_case_text(with_mode("steady"), "direct", {})).run();
  ASSERT_EQ(p.state, EndState::steady);
  ASSERT_TRUE(p.converged);
  ASSERT_TRUE(d.converged);
  const auto& st = p.summary["stages"];
  ASSERT_EQ(st.size(), 3u);
  EXPECT_EQ(st[0]["end_reason"], "steady");
  EXPECT_EQ(st[1]["end_reason"], "duration");
  EXPECT_EQ(st[2]["end_reason"], "steady");
  EXPECT_EQ(st[1]["drive_to"]["pressure.P_top"].get<double>(), 100.0);
  EXPECT_EQ(p.summary["P_top_Pa"].get<double>(), 100.0);  // the report is of the end values
  EXPECT_EQ(p.summary["grid"], d.summary["grid"]);
  const double T_p = p.summary["torque_drive_Nm"].get<double>(), T_d = d.summary["torque_drive_Nm"].get<double>();
  double worst = std::abs(T_p / T_d - 1.0);
  EXPECT_LT(std::abs(T_p / T_d - 1.0), 1e-8);
  const auto& pp = p.summary["probes"];
  const auto& pd = d.summary["probes"];
  ASSERT_EQ(pp.size(), pd.size());
  for (std::size_t k = 0; k < pp.size(); ++k) {
    const double a = pp[k]["w_norm"].get<double>(), b = pd[k]["w_norm"].get<double>();
    EXPECT_NEAR(a, b, 1e-8 * std::abs(b)) << "probe " << k;
    worst = std::max(worst, std::abs(a / b - 1.0));
  }
  // the polished states themselves
  ASSERT_EQ(p.y.size(), d.y.size());
  double dlng = 0.0;
  for (std::size_t k = 1; k < p.y.size(); k += 2) dlng = std::max(dlng, std::abs(p.y[k] - d.y[k]));
  EXPECT_LT(dlng, 1e-8);
  std::printf("[ compress ] protocol end vs direct steady state: torque and probes agree to %.2e (relative), "
              "ln g to %.2e; steady after %.4g s, then %.4g s\n",
              worst, dlng, st[0]["time_to_steady_s"].get<double>(), st[2]["time_to_steady_s"].get<double>());
}

// ---------------------------------------------------------------------------------------------
// Defects found while writing these tests, fixed; each test keeps the reproducer and states the
// behaviour expected. (The limit on a pause is now 100 decades of decay, over consecutive stages
// with the drive off together; each stage's arrest level lies three decades below the fluidity
// it starts with.)

// A speed-driven restart after a long pause. In the pause the arrest guard is off by design (g
// decays), but g falls below the arrest level ln(solver.arrest_ratio x nominal g) after about
// ln(1e12) t0 / mu_s = 276 s, and the restart stage then ends as "arrest" at its first step, the
// restart never simulated, although a wall speed regrows any g > 0 (t0 dg/dt = gdot - k g: g
// grows by gdot t0 within t0). Longer pauses that the validator accepted then (250 decades,
// 5757 s) failed outright: at 3000 s (130 decades) with "output 'g_loc' has non-finite values"
// (g_loc ~ mu^(1/alpha) overflows at mu = gdot/g > 1e114), at 5000 s (217 decades) with "the
// residual is not finite at the start of the segment" (mu = sqrt(q^2 + mu_eps^2) overflows at
// q = gdot/g > 1.3e154). Now pauses up to 100 decades (2200 s here) restart.
TEST(ProtocolFixed, RestartAfterALongPauseRegrowsTheFluidity) {
  for (const double pause : {500.0, 1500.0, 2200.0}) {
    SCOPED_TRACE("pause " + number(pause) + " s");
    const std::vector<Leg> legs = {{"shear", 5.0, 1e-3}, {"rest", pause, 0.0}, {"restart", 5.0, 1e-3}};
    const CaseConfig c = homogeneous_planar("speed", legs, tolerance(1e-8));
    const HomogeneousLayer layer(c);
    RunResult r;
    try {
      r = Simulation(c).run();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "the run failed: " << e.what();
      continue;
    }
    EXPECT_EQ(r.state, EndState::transient);
    ASSERT_EQ(r.summary["stages"].size(), 3u);
    EXPECT_EQ(r.summary["stages"][2]["end_reason"], "duration");
    double g = kG0;
    for (const Leg& l : legs) g = layer.at_speed(l.drive, g, l.duration);
    EXPECT_NEAR(series(r, "max_g").values.back(), g, 1e-6 * g);
  }
}

// The decay bound of a pause is checked per stage, but the drive stays off across consecutive
// stages (a stage that sets only P_top keeps the drive at 0): two stages of 4000 s (174 decades
// each, 348 together) load, and the run fails near g's underflow (IDA reaches solver.max_steps
// at t = 6953 s, ln g = -697). Expected: refused at load like one pause of 8000 s.
TEST(ProtocolFixed, ConsecutiveDriveOffStagesAreBoundedTogether) {
  const std::string text = homogeneous_planar_text("speed") + stage_table("shear", "duration = 5.0\n") +
                           stage_table("rest", "duration = 1500.0\ndrive.wall_speed = 0.0\n") +
                           stage_table("load at rest", "duration = 1500.0\npressure.P_top = 200.0\n") +
                           stage_table("restart", "duration = 5.0\ndrive.wall_speed = 1e-3\n");
  expect_contains(input_error(text), "decades");
}

// A ramp of the wall speed down to 0 is refused as if it were a pause of its whole duration
// ("with drive.wall_speed = 0 for 8000 s the fluidity decays by exp(-mu_s t / t0), 347 decades"):
// the check takes the stage's end value, and the drive is off only at the ramp's end.
TEST(ProtocolFixed, ARampDownToRestIsNotAPause) {
  const std::string text = homogeneous_planar_text("speed") +
                           stage_table("ramp down", "duration = 8000.0\ndrive.wall_speed = { ramp_to = 0.0 }\n");
  EXPECT_NO_THROW(load_case_text(text, "ramp_down", {}));
}

// Messages that do not name what is wrong. (1) A schedule of no positive total length (its only
// stage with duration <= 0, or the step-wise shorthand alone on a drive without a speed, which
// expands to no stage) is refused by the check of solver.t_end, which runs before the schedule's:
// "solver.t_end = -1 s (auto: 1e4 material.t0): must be positive", naming neither the stage nor
// the key, and with a wrong account of the auto value. (2) A key the scene does not take is
// refused listing the keys it takes, without the key that was given.
TEST(ProtocolFixed, ScheduleErrorsNameTheStageAndTheKey) {
  const std::string planar = homogeneous_planar_text("speed");
  std::string m = input_error(planar + stage_table("back in time", "duration = -1.0\n"));
  expect_contains(m, "'back in time'");
  expect_contains(m, "duration");
  m = input_error(homogeneous_planar_text("stress") + "\n[schedule.stepwise]\nspeed = 0.01\ntravel = 0.002\npause = 1.0\ncount = 3\n");
  expect_contains(m, "schedule.stepwise");
  m = input_error(planar + stage_table("kick", "duration = 1.0\ndrive.wall_stress = 20.0\n"));
  expect_contains(m, "drive.wall_stress");
  m = input_error(planar + stage_table("spin", "duration = 1.0\ndrive.omega0 = 0.02\n"));
  expect_contains(m, "drive.omega0");
}
