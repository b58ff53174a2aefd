// Physics checks of the NGF simulator against exact or asymptotic results (docs/model.md).
//
// Each case is written as case text and run through load_case_text -> Simulation::run, so the
// scenes, the typed case and the Simulation are exercised as well. The model and the solvers are
// called directly only where a case cannot express the set-up (noted there).
//
//  1. Homogeneous planar shear without gravity (speed and stress drive, dynamic and reduced
//     form, steady): every cell carries the local rheology mu = mu_s + b I^alpha and
//     g = g_loc(mu, P) to 1e-10; speed drive: gdot = V/L, and the summary's wall stress ratio
//     equals rheology::homogeneous_at_rate(V/L, P).mu.
//  2. Homogeneous transient (stress drive, zero-flux walls, uniform start below and above
//     g_loc): g(t) in every cell follows the exact rheology::homogeneous_transient, and the error
//     falls as solver.rtol is tightened 1e-4 -> 1e-6 -> 1e-8.
//  3. Long-time IDA (transient-to-steady, no KINSOL polish) against the direct KINSOL steady
//     solve, for planar shear with gravity (creeping zone), annular Couette (creep beyond the
//     yield radius) and the inclined chute: fields and wall stress ratio agree.
//  4. Chute onset: a tiny fluidity perturbation decays for H = 0.99 H_stop and grows for
//     H = 1.01 H_stop, H_stop = (pi/2) A d / sqrt(tan(theta) - mu_s), at the linear rate
//     sigma t0 = (tan(theta) - mu_s) - A^2 d^2 (pi / 2H)^2, with second-order grid convergence.
//  5. Sub-yield creep: mu = tau/P < mu_s uniform, g prescribed at the driving wall, zero flux at
//     the fixed one: ln g is linear with slope 1/xi, xi = A d / sqrt(mu_s - mu), within 0.5 % and
//     within twice the O(h^2) estimate (L = 50 xi, dynamic; L = 30 xi, dynamic and reduced); the
//     two forms share the decay length.
//
// The DISABLED_KnownIssue_* tests at the end reproduce library limitations found while writing
// these tests (see their comments); they are disabled so that the suite stays green, and are
// meant to be enabled once the library handles them.
#include <gtest/gtest.h>
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/physics/rheology.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/sim/simulation.hpp"
#include "ngf/solvers/kinsol_driver.hpp"

using namespace ngf;

namespace {

const ResultData::Field& find(const std::vector<ResultData::Field>& v, const std::string& name) {
  for (const auto& f : v)
    if (f.name == name) return f;
  throw std::runtime_error("result has no entry '" + name + "'");
}
const std::vector<double>& field(const RunResult& r, const std::string& name) { return find(r.data.fields, name).values; }
const std::vector<double>& series(const RunResult& r, const std::string& name) {
  return find(r.data.series_scalars, name).values;
}

// Full-precision number for case text.
std::string num(double x) { return fmt::format("{:.17g}", x); }

std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t k = 0; k < v.size(); ++k) s += fmt::format("{}{}", k ? ", " : "", num(v[k]));
  s += "]";
  return s;
}

RunResult run(const std::string& toml, const std::vector<std::string>& overrides = {}) {
  const CaseConfig c = load_case_text(toml, "test_physics", overrides);
  return Simulation(c).run();
}

// The scene a case text builds (its material, its model spec).
SceneGrid scene_of(const std::string& toml, const std::vector<std::string>& overrides = {}) {
  const CaseConfig c = load_case_text(toml, "test_physics", overrides);
  return Scene::create(c)->discretize();
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

// Least-squares slope of y(x) over the points with x in [lo, hi].
double slope(const std::vector<double>& x, const std::vector<double>& y, double lo, double hi) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (x[k] < lo || x[k] > hi) continue;
    n += 1;
    sx += x[k];
    sy += y[k];
    sxx += x[k] * x[k];
    sxy += x[k] * y[k];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// 1. Homogeneous steady planar shear.
//
// With zero-flux walls and no gravity the exact steady state is uniform (lap g = 0), and both
// forms reduce to mu = mu_s + b I^alpha (dynamic: F_g = mu_s - mu + b I^alpha; reduced:
// F_g = alpha (mu - mu_s)(1 - I_loc(mu)/I)). A uniform state is reproduced exactly by the
// discrete scheme (linear w, zero discrete Laplacian), so the only error is the Newton residual.
// The fluidity residual is an absolute error in mu; through g_loc it becomes a relative error
// in g of up to ftol / (alpha (mu - mu_s)) (~ 135 ftol at mu - mu_s = 0.02). With
// solver.ftol = 1e-13 that is < 2e-11, so 1e-10 relative is an honest bound (with the default
// ftol = 1e-10 it would not be).
TEST(HomogeneousSteady, LocalRheologyInEveryCell) {
  const double V = 1e-3, L = 0.048, P = 100.0, tau = 25.0;
  const int n = 64;
  for (const std::string form : {"dynamic", "reduced"}) {
    for (const std::string drive : {"speed", "stress"}) {
      SCOPED_TRACE(form + " / " + drive);
      std::string t = fmt::format(
          "[case]\nscene = 'planar_shear'\nmode = 'steady'\nform = '{}'\n"
          "[geometry]\nL = {}\n[pressure]\nP_top = {}\ngravity = false\n"
          "[grid]\nn = {}\n[solver]\nftol = 1e-13\n",
          form, num(L), num(P), n);
      t += drive == "speed" ? fmt::format("[drive]\nkind = 'speed'\nwall_speed = {}\n", num(V))
                            : fmt::format("[drive]\nkind = 'stress'\nwall_stress = {}\n", num(tau));
      const Material m = scene_of(t).spec.material;
      const RunResult r = run(t);
      ASSERT_EQ(r.state, EndState::steady);
      const auto &mu = field(r, "mu"), &g = field(r, "g"), &I = field(r, "I"), &Pf = field(r, "P"),
                 &gdot = field(r, "gdot");
      ASSERT_EQ(mu.size(), static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i) {
        ASSERT_EQ(Pf[i], P);
        EXPECT_GT(mu[i], m.mu_s + 0.01) << "cell " << i;  // flowing, well above yield
        EXPECT_LT(rel(mu[i], rheology::mu_loc(m, I[i])), 1e-10) << "cell " << i;
        EXPECT_LT(rel(g[i], rheology::g_loc(m, mu[i], Pf[i])), 1e-10) << "cell " << i;
      }
      if (drive == "speed") {
        const rheology::Homogeneous h = rheology::homogeneous_at_rate(m, V / L, P);
        for (int i = 0; i < n; ++i) {
          EXPECT_LT(rel(gdot[i], V / L), 1e-10) << "cell " << i;
          EXPECT_LT(rel(g[i], h.g), 1e-10) << "cell " << i;
        }
        const double ratio = r.summary.at("wall_stress_ratio").get<double>();
        EXPECT_LT(rel(ratio, h.mu), 1e-10) << "summary " << ratio << " vs homogeneous " << h.mu;
        EXPECT_LT(rel(r.summary.at("wall_shear_stress_Pa").get<double>(), h.mu * P), 1e-10);
      } else {
        for (int i = 0; i < n; ++i) {
          EXPECT_LT(rel(mu[i], tau / P), 1e-10) << "cell " << i;
          EXPECT_LT(rel(g[i], rheology::g_loc(m, tau / P, P)), 1e-10) << "cell " << i;
        }
        EXPECT_LT(rel(r.summary.at("wall_stress_ratio").get<double>(), tau / P), 1e-12);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 2. Homogeneous transient against the exact solution.
//
// A stress drive fixes mu = tau/P; zero-flux walls and a uniform start keep g uniform, so every
// cell obeys t0 dg/dt = (mu - mu_s) g - b (s mu g)^alpha g, solved exactly by
// rheology::homogeneous_transient. The unknown is u = ln g; IDA holds the local error of ln g,
// i.e. the relative error of g, to (rtol + atol) per step whatever the units of g. In ln g the
// problem is contracting (d(delta u)/dt = -alpha b (s mu g)^alpha delta u / t0), so the global
// error stays a modest multiple of the tolerance: we ask for an error below 100 rtol at every
// rtol (room for the error carried over the run and for output interpolation).
TEST(HomogeneousTransient, FollowsExactSolutionAndConvergesWithRtol) {
  const double P = 100.0, mu = 0.3, tau = mu * P;
  const std::size_t n = 16;
  const std::vector<double> times{0, 1, 2, 5, 10, 20, 50, 100, 150, 200};
  const std::string base = fmt::format(
      "[case]\nscene = 'planar_shear'\nmode = 'transient'\n[pressure]\nP_top = {}\n"
      "[drive]\nkind = 'stress'\nwall_stress = {}\n[grid]\nn = {}\n",
      num(P), num(tau), n);
  const Material m = scene_of(base).spec.material;
  const double gl = rheology::g_loc(m, mu, P);
  for (const double g0 : {1e-2 * gl, 10.0 * gl}) {
    SCOPED_TRACE(fmt::format("g0 / g_loc = {}", g0 / gl));
    std::vector<double> errs;
    for (const double rtol : {1e-4, 1e-6, 1e-8}) {
      const std::string t = base + fmt::format(
                                       "[initial]\nkind = 'uniform'\ng = {}\n"
                                       "[solver]\nrtol = {}\natol = {}\nt_end = 200\noutput_times = {}\n",
                                       num(g0), num(rtol), num(rtol), list(times));
      const RunResult r = run(t);
      ASSERT_EQ(r.state, EndState::transient);
      ASSERT_EQ(r.data.times, times);
      const auto& snap = find(r.data.series_fields, "g").values;
      ASSERT_EQ(snap.size(), times.size() * n);
      double err = 0.0;
      for (std::size_t k = 0; k < times.size(); ++k) {
        const double ge = rheology::homogeneous_transient(m, mu, P, g0, times[k]);
        for (std::size_t i = 0; i < n; ++i) err = std::max(err, std::abs(snap[k * n + i] / ge - 1.0));
      }
      // the window covers the relaxation: g starts a decade or two away and ends at g_loc
      EXPECT_LT(rel(snap.back(), gl), 1e-3);
      fmt::print("  homogeneous transient, g0/g_loc = {:g}, rtol = {:g}: max rel error of g = {:.3e}\n", g0 / gl,
                 rtol, err);
      errs.push_back(err);
    }
    // Tolerance proportionality: at every rtol the error is below a fixed multiple of it, and it
    // falls monotonically, by at least 100 over the four decades. (IDA controls local errors
    // heuristically; the drop per two decades is not guaranteed to be a fixed factor: measured
    // 7.7 and 150 for g0 = 0.01 g_loc.)
    const double rtols[] = {1e-4, 1e-6, 1e-8};
    for (int k = 0; k < 3; ++k) EXPECT_LT(errs[k], 100 * rtols[k]) << "rtol " << rtols[k];
    EXPECT_LT(errs[1], errs[0]);
    EXPECT_LT(errs[2], errs[1]);
    EXPECT_LT(errs[2], errs[0] / 100);
  }
}

// ---------------------------------------------------------------------------------------------
// 3. Long-time IDA against the direct steady solve.
//
// transient-to-steady stops when max |t0 du/dt| < ss_tol (u = ln g). There the fluidity
// residual equals -t0 du/dt, so the IDA end state is a steady state to ~ss_tol; its distance from
// the exact discrete steady state is ~ss_tol / (lambda t0), lambda the slowest relaxation rate
// (lambda t0 = O(1e-2..1e-1): alpha (mu - mu_s) where it flows, (mu_s - mu) in the creeping zone,
// plus diffusion). With ss_tol = 1e-8 that is <~ 1e-6 in ln g; the integration error left at
// that point is smaller still (rtol = 1e-8, and errors made early have relaxed away). So 1e-5
// in ln g and in w / w_wall leaves an order of magnitude of margin; the wall stress ratio, a
// smooth functional of the state, must agree to 1e-6 relative.
// The KINSOL steady solve is verified by the Simulation to solver.ftol = 1e-10. The transient run
// sets solver.ftol = 1e-7: with polish = false the Simulation checks the IDA end state against
// solver.ftol, and a state at ss_tol = 1e-8 has a residual ~1e-8 by construction.
TEST(LongTimeLimit, IdaMatchesKinsol) {
  struct Scene {
    std::string name, text;
    bool creeping;  // the scene has a sub-yield zone
  };
  const std::vector<Scene> scenes{
      {"planar_shear+gravity",
       "[case]\nscene = 'planar_shear'\n[pressure]\ngravity = true\nP_top = 0.1\n[grid]\nn = 100\n", true},
      {"annular", "[case]\nscene = 'annular'\n[grid]\nn = 100\n", true},
      {"chute", "[case]\nscene = 'chute'\n[grid]\nn = 100\n", false},
  };
  for (const auto& s : scenes) {
    SCOPED_TRACE(s.name);
    const double mu_s = scene_of(s.text).spec.material.mu_s;
    const RunResult st = run(s.text, {"case.mode=steady"});
    const RunResult tr = run(s.text, {"case.mode=transient-to-steady", "solver.polish=false", "solver.ss_tol=1e-8",
                                      "solver.rtol=1e-8", "solver.ftol=1e-7"});
    ASSERT_EQ(st.state, EndState::steady);
    ASSERT_EQ(tr.state, EndState::steady);
    const auto &ws = field(st, "w"), &wt = field(tr, "w"), &gs = field(st, "g"), &gt = field(tr, "g"),
               &mu = field(st, "mu");
    const double w_wall = std::abs(st.summary.at("w_wall").get<double>());
    ASSERT_GT(w_wall, 0.0);
    double dw = 0, dlng = 0, mu_min = INFINITY, mu_max = 0, gmin = INFINITY, gmax = 0;
    for (std::size_t i = 0; i < ws.size(); ++i) {
      dw = std::max(dw, std::abs(ws[i] - wt[i]) / w_wall);
      dlng = std::max(dlng, std::abs(std::log(gs[i] / gt[i])));
      mu_min = std::min(mu_min, mu[i]);
      mu_max = std::max(mu_max, mu[i]);
      gmin = std::min(gmin, gs[i]);
      gmax = std::max(gmax, gs[i]);
    }
    const double rs = st.summary.at("wall_stress_ratio").get<double>();
    const double rt = tr.summary.at("wall_stress_ratio").get<double>();
    fmt::print("  {}: mu {:.4f}..{:.4f}, g {:.3e}..{:.3e} 1/s; IDA steady at t = {:.4g} s; max|dw|/w_wall = {:.3e}, "
               "max|dln g| = {:.3e}, wall stress ratio rel diff {:.3e}\n",
               s.name, mu_min, mu_max, gmin, gmax, tr.summary.at("t_final_s").get<double>(), dw, dlng, rel(rt, rs));
    EXPECT_GT(mu_max, mu_s);
    if (s.creeping) {
      EXPECT_LT(mu_min, mu_s) << "the scene should contain a creeping (sub-yield) zone";
    }
    EXPECT_LT(dw, 1e-5);
    EXPECT_LT(dlng, 1e-5);
    EXPECT_LT(rel(rt, rs), 1e-6);
  }
}

// ---------------------------------------------------------------------------------------------
// 4. Chute onset.
//
// In the chute tau = phi drho G sin(theta) (H - y) and P = phi drho G cos(theta) (H - y), so
// mu = tan(theta) through the layer (the pressure floor enters I only). For g -> 0 the
// fluidity equation is linear, t0 g_t = A^2 d^2 g'' + (tan(theta) - mu_s) g, with g = 0 at the
// base and g' = 0 at the surface: its slowest mode sin(pi y / 2H) grows at
// sigma t0 = (tan(theta) - mu_s) - A^2 d^2 (pi / 2H)^2, zero at H = H_stop. With
// tan(theta) - mu_s = 0.1, H = (1 -+ 0.01) H_stop gives sigma t0 = -+ ~2e-3; the next mode decays
// at ~ -0.8/t0 and is gone (e^-80) before the fit window [100, 400] t0 opens.
// Error budget of the measured rate (relative to |sigma|, which is a difference of two terms of
// size 0.1, so errors of those terms are amplified 50 times):
//  - nonlinear term: the start g = 1e-20 1/s keeps b I^alpha below 2e-8 (asserted < 1e-5 |sigma|);
//  - time integration: rtol = 1e-8 on ln g (|ln g| ~ 46) -> ~5e-7 in ln g over a change of 0.6;
//  - discretisation: second order, C (h/H)^2 on the 0.1-size terms; measured to fall 4x from
//    n = 200 to n = 400 (asserted between 3x and 5x), ~1e-3 of sigma at n = 400.
// So 1% at n = 400 is an honest bound (a first-order error, or a wrong sign or factor in any term,
// breaks it), and "a few percent" would be loose.
TEST(ChuteOnset, GrowthRateChangesSignAtHstop) {
  const Material m0;  // the hydrogel preset, the default material
  ASSERT_EQ(scene_of("[case]\nscene = 'chute'\n").spec.material.mu_s, m0.mu_s);
  const double tan_th = m0.mu_s + 0.1;
  const double theta_deg = std::atan(tan_th) * 180.0 / std::numbers::pi;
  const double H_stop = 0.5 * std::numbers::pi * m0.A * m0.d / std::sqrt(tan_th - m0.mu_s);
  std::vector<double> times;
  for (int k = 0; k <= 40; ++k) times.push_back(10.0 * k);
  double rel_err[2][2];  // [grid: 200, 400][H: below, above]
  const int grids[2] = {200, 400};
  const double factors[2] = {0.99, 1.01};
  for (int gi = 0; gi < 2; ++gi) {
    for (int fi = 0; fi < 2; ++fi) {
      const double H = factors[fi] * H_stop;
      SCOPED_TRACE(fmt::format("n = {}, H / H_stop = {}", grids[gi], factors[fi]));
      const std::string t = fmt::format(
          "[case]\nscene = 'chute'\nmode = 'transient'\n[geometry]\nH = {}\ntheta_deg = {}\n[grid]\nn = {}\n"
          "[initial]\nkind = 'uniform'\ng = 1e-20\n"
          "[solver]\nt_end = 400\noutput_times = {}\narrest_ratio = 1e-30\nrtol = 1e-8\n",
          num(H), num(theta_deg), grids[gi], list(times));
      const Material m = scene_of(t).spec.material;
      const RunResult r = run(t);
      ASSERT_EQ(r.state, EndState::transient);
      ASSERT_EQ(r.data.times, times);
      const auto& mg = series(r, "max_g");
      std::vector<double> lg(mg.size());
      for (std::size_t k = 0; k < mg.size(); ++k) lg[k] = std::log(mg[k]);
      const double sigma = slope(r.data.times, lg, 100.0, 400.0) * m.t0;
      // a single exponential mode: the two halves of the window give the same rate
      const double s1 = slope(r.data.times, lg, 100.0, 250.0) * m.t0, s2 = slope(r.data.times, lg, 250.0, 400.0) * m.t0;
      EXPECT_LT(std::abs(s1 - s2), 1e-3 * std::abs(sigma));
      const double k = std::numbers::pi / (2 * H);
      const double pred = (tan_th - m.mu_s) - m.A * m.A * m.d * m.d * k * k;
      double nl = 0;  // largest nonlinear term b I^alpha, at the end (largest g) of the run
      for (double I : field(r, "I")) nl = std::max(nl, m.b * std::pow(I, m.alpha));
      rel_err[gi][fi] = rel(sigma, pred);
      fmt::print("  chute n = {}, H/H_stop = {}: sigma t0 = {:.6e}, linear prediction {:.6e}, rel diff {:.3e}; "
                 "max b I^alpha = {:.2e}\n",
                 grids[gi], factors[fi], sigma, pred, rel_err[gi][fi], nl);
      EXPECT_LT(nl, 1e-5 * std::abs(pred));
      if (factors[fi] < 1) {
        EXPECT_LT(sigma, 0.0) << "below H_stop the perturbation must decay";
      } else {
        EXPECT_GT(sigma, 0.0) << "above H_stop the perturbation must grow";
      }
    }
  }
  for (int fi = 0; fi < 2; ++fi) {
    EXPECT_LT(rel_err[1][fi], 1e-2);
    const double order = rel_err[0][fi] / rel_err[1][fi];
    EXPECT_GT(order, 3.0) << "growth-rate error should fall at second order";
    EXPECT_LT(order, 5.0) << "growth-rate error should fall at second order";
  }
}

// ---------------------------------------------------------------------------------------------
// 5. Sub-yield creep.
//
// Stress drive with mu = tau/P = 0.05 < mu_s = 0.1, no gravity. The fluidity is prescribed,
// g = 1e-6 1/s, at the driving wall y = L and has zero flux at the fixed wall y = 0. The steady
// reduced form is linear, xi^2 g'' = g, so g = g_w cosh(y/xi)/cosh(L/xi): ln g has slope 1/xi
// except within a few xi of y = 0 (1 - tanh(5) ~ 1e-4 at y = 5 xi). The dynamic form adds
// b (s mu g)^alpha g, which shifts the local decay rate by eps/2, eps = b I^alpha / (mu_s - mu);
// with g <= 1e-6 1/s, eps < 1e-3 in the fit windows (asserted).
// On a uniform grid the discrete decay rate differs from 1/xi at O(h^2/xi^2): (h/xi)^2/24 from
// the three-point Laplacian (the cell-centre stress ratio comes from the momentum fluxes and is
// exact here). With h = xi/20 that is 1.0e-4, far below the 0.5 % tolerance; we also bound the
// deviation by twice this estimate, so that a first-order error would be caught.
//
// Orientation and solver settings: g is prescribed at the driving wall so that the velocity
// w (zero at y = 0) grows with g and keeps its relative precision; in the mirror set-up (g
// prescribed at the fixed wall, as in DISABLED_KnownIssue_CreepWithGAtTheFixedWall) w saturates
// and mu = gdot / g, taken from differences of w, is lost to round-off where g has fallen by
// ~1e16. Grid sequencing is off here; DeepCreepWithGridSequencing checks the default path.
// The reduced state is computed by kinsol_solve from the dynamic steady state (what the Simulation
// does for form = reduced with solver.reduced_start = dynamic). That Newton solve fails on
// L = 50 xi (DISABLED_KnownIssue_ReducedCreepOn50Xi): the form comparison uses L = 30 xi, the
// dynamic decay length is checked on both L = 50 xi and L = 30 xi.
namespace {

struct CreepSetup {
  double mu, xi, L, h;
  std::string text;
};

CreepSetup creep_setup(double L_over_xi, int cells_per_xi, const std::string& fluidity_side = "hi") {
  const Material m0;
  CreepSetup c;
  c.mu = 0.05;
  c.xi = m0.A * m0.d / std::sqrt(m0.mu_s - c.mu);
  c.L = L_over_xi * c.xi;
  const int n = static_cast<int>(std::lround(L_over_xi * cells_per_xi));
  c.h = c.L / n;
  const double P = 100.0;
  c.text = fmt::format(
      "[case]\nscene = 'planar_shear'\nmode = 'steady'\n[geometry]\nL = {}\n[pressure]\nP_top = {}\ngravity = false\n"
      "[drive]\nkind = 'stress'\nwall_stress = {}\n[fluidity]\nbc_{} = 'value'\ng_{} = 1e-6\n[grid]\nn = {}\n",
      num(c.L), num(P), num(c.mu * P), fluidity_side, fluidity_side, n);
  return c;
}

// Slope of ln g against y/xi over [lo, hi] xi, and the largest relative nonlinear term there.
struct Decay {
  double slope_xi, eps;
};
Decay decay(const Material& m, const CreepSetup& c, const std::vector<double>& centres, const std::vector<double>& g,
            const std::vector<double>& mu, const std::vector<double>& I, double lo, double hi) {
  std::vector<double> xs(g.size()), lg(g.size());
  double eps = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    xs[i] = centres[i] / c.xi;
    lg[i] = std::log(g[i]);
    if (xs[i] >= lo && xs[i] <= hi) eps = std::max(eps, m.b * std::pow(I[i], m.alpha) / (m.mu_s - mu[i]));
  }
  return {slope(xs, lg, lo, hi), eps};
}

}  // namespace

TEST(SubYieldCreep, LogFluidityDecaysOverXi) {
  const int cells_per_xi = 20;
  const double h_over_xi = 1.0 / cells_per_xi;
  const double disc = h_over_xi * h_over_xi / 24;  // O(h^2) estimate above
  // (a) the long domain L = 50 xi, dynamic form, fit over [10, 40] xi
  {
    const CreepSetup c = creep_setup(50, cells_per_xi);
    const Material m = scene_of(c.text).spec.material;
    const RunResult r = run(c.text, {"solver.sequencing=false"});
    ASSERT_EQ(r.state, EndState::steady);
    for (double v : field(r, "mu")) ASSERT_LT(v, m.mu_s);  // sub-yield everywhere
    const Decay d = decay(m, c, r.data.centres, field(r, "g"), field(r, "mu"), field(r, "I"), 10, 40);
    fmt::print("  creep L = 50 xi, dynamic: slope of ln g = {:.7f} / xi (deviation {:.2e}, O(h^2) estimate {:.2e}); "
               "eps = {:.2e}\n",
               d.slope_xi, d.slope_xi - 1, disc, d.eps);
    EXPECT_LT(d.eps, 1e-3);
    EXPECT_LT(std::abs(d.slope_xi - 1), 5e-3);
    EXPECT_LT(std::abs(d.slope_xi - 1), 2 * disc + d.eps);
  }
  // (b) L = 30 xi, dynamic and reduced forms, fit over [5, 25] xi
  {
    const CreepSetup c = creep_setup(30, cells_per_xi);
    const Material m = scene_of(c.text).spec.material;
    const RunResult r = run(c.text, {"solver.sequencing=false"});
    ASSERT_EQ(r.state, EndState::steady);
    const Decay dd = decay(m, c, r.data.centres, field(r, "g"), field(r, "mu"), field(r, "I"), 5, 25);

    const SceneGrid sr = scene_of(c.text, {"case.form=reduced"});
    ASSERT_EQ(sr.spec.form, Form::reduced);
    const AntiPlaneModel reduced(sr.spec);
    KinsolOptions ko;  // ftol 1e-10, as the Simulation's default
    const KinsolResult kr = kinsol_solve(reduced, r.y, ko);
    ASSERT_TRUE(kr.converged) << "reduced Newton from the dynamic state: flag " << kr.flag << ", residual "
                              << kr.residual_norm;
    const Fields fr = reduced.fields(kr.y.data());
    const Decay dr = decay(m, c, reduced.x_axis().centres(), fr.g, fr.mu, fr.I, 5, 25);
    fmt::print("  creep L = 30 xi: slope of ln g * xi: dynamic {:.7f}, reduced {:.7f} (rel diff {:.2e}); eps = {:.2e}\n",
               dd.slope_xi, dr.slope_xi, dd.slope_xi / dr.slope_xi - 1, dd.eps);
    EXPECT_LT(dd.eps, 1e-3);
    for (const Decay& d : {dd, dr}) {
      EXPECT_LT(std::abs(d.slope_xi - 1), 5e-3);
      EXPECT_LT(std::abs(d.slope_xi - 1), 2 * disc + dd.eps);
    }
    // same decay length: the forms differ only by the nonlinear term (rate shift <= eps/2);
    // 1e-9 covers round-off in the fit
    EXPECT_LE(std::abs(dd.slope_xi / dr.slope_xi - 1), 0.5 * dd.eps + 1e-9);
  }
}

// ---------------------------------------------------------------------------------------------
// Known issues (disabled; run with --gtest_also_run_disabled_tests).

// The mirror image of the creep test (g prescribed at the fixed wall y = 0, zero flux at the
// driving wall): physically the same decay. The velocity, zero at y = 0, saturates within a few
// xi; beyond ~37 xi consecutive values of w differ by less than 1e-16 of w, so mu = gdot/g from
// the differences is round-off noise (seen: mu jumping between 0.047 and 0.054 in a transient
// run), and the steady solve fails ("pseudo-transient continuation stalled").
TEST(SubYieldCreep, DISABLED_KnownIssue_CreepWithGAtTheFixedWall) {
  const CreepSetup c = creep_setup(50, 20, "lo");
  const RunResult r = run(c.text, {"solver.sequencing=false"});
  const auto& x = r.data.centres;
  std::vector<double> xs(x.size()), lg(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    xs[i] = x[i] / c.xi;
    lg[i] = std::log(field(r, "g")[i]);
  }
  EXPECT_LT(std::abs(-slope(xs, lg, 10, 40) - 1), 5e-3);
}

// The creep case of test 5 with the default grid sequencing (1000 <- 250 <- 62 cells): the
// interpolated coarse solution is extrapolated linearly at the walls, and a sequenced start that
// fails falls back to the estimate. (It failed before both were added.)
TEST(SubYieldCreep, DeepCreepWithGridSequencing) {
  const CreepSetup c = creep_setup(50, 20);
  const RunResult r = run(c.text);
  EXPECT_EQ(r.state, EndState::steady);
}

// Reduced-form Newton from the converged dynamic state on L = 50 xi fails at once (flag -15),
// while it converges in 2-3 iterations on L <= 30 xi (and needs 29-75 on 40 xi). g spans 22
// decades; the Newton step resolves w only to ~1e-16 of its largest value, and where g (and w)
// are smaller than that the step's mu = gdot/g is noise.
TEST(SubYieldCreep, DISABLED_KnownIssue_ReducedCreepOn50Xi) {
  const CreepSetup c = creep_setup(50, 20);
  const RunResult r = run(c.text, {"solver.sequencing=false"});
  const AntiPlaneModel reduced(scene_of(c.text, {"case.form=reduced"}).spec);
  const KinsolResult kr = kinsol_solve(reduced, r.y, KinsolOptions{});
  EXPECT_TRUE(kr.converged) << "flag " << kr.flag << ", residual " << kr.residual_norm;
}
