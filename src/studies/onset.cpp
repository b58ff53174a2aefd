// `ngf onset` (see include/ngf/studies/onset.hpp). The leading eigenvalue comes from the scene
// (Scene::onset_analysis: the stress ratio that momentum balance fixes, the model's own
// Laplacian and fluidity conditions, Sturm bisection on the symmetric tridiagonal form); the
// critical value of the parameter is the root of lambda(p), bracketed by factors of 2 from the
// case's value (or onset.bracket) and refined by bisection to onset.rtol. Each evaluation is
// the case with the parameter overridden and validated again, so any numeric key works and a
// value the case cannot take ends the search in that direction.
#include "ngf/studies/onset.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <optional>

#include "ngf/errors.hpp"
#include "ngf/io/hdf5_writer.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/version.hpp"

namespace ngf {

namespace {

// The sign of lambda: +1 unstable (flows), -1 stable, 0 within its round-off bound (the onset).
int sign_of(const OnsetAnalysis& a) { return a.lambda > a.lambda_error ? 1 : a.lambda < -a.lambda_error ? -1 : 0; }

struct Evaluator {
  const CaseConfig& base;
  std::string key;
  GridSize grid;
  int evaluations = 0;
  std::string last_error;  // why the last refused value was refused

  // lambda at parameter value p on `grid`; nullopt where the case cannot take the value
  std::optional<OnsetAnalysis> at(double p) {
    CaseConfig c;
    try {
      c = with_overrides(base, {fmt::format("{}={:.17g}", key, p)});
    } catch (const InputError& e) {
      last_error = e.what();
      return std::nullopt;
    }
    ++evaluations;
    const auto scene = Scene::create(c);
    OnsetAnalysis a = scene->onset_analysis(grid);
    if (!a.defined) {
      last_error = a.why_not;
      return std::nullopt;
    }
    return a;
  }
};

struct Root {
  bool found = false;
  std::string reason;
  double value = NAN, lo = NAN, hi = NAN;
};

// The root of lambda(p) in [lo, hi] (signs differ, or one end is at the onset itself).
Root bisect(Evaluator& ev, double lo, int s_lo, double hi, int s_hi, double rtol) {
  Root r;
  if (s_lo == 0 || s_hi == 0) {
    r.found = true;
    r.value = s_lo == 0 ? lo : hi;
    r.lo = r.hi = r.value;
    return r;
  }
  // relative to the values, with the bracket's own width as the floor (a root at 0)
  const double width0 = std::abs(hi - lo);
  for (int it = 0; it < 200 && std::abs(hi - lo) > rtol * std::max({std::abs(lo), std::abs(hi), width0}); ++it) {
    const double mid = 0.5 * (lo + hi);
    const auto a = ev.at(mid);
    if (!a) {
      r.reason = fmt::format("{} = {:.10g} inside the bracket is not a valid case value: {}", ev.key, mid, ev.last_error);
      return r;
    }
    const int s = sign_of(*a);
    if (s == 0) {
      lo = hi = mid;
      break;
    }
    (s == s_lo ? lo : hi) = mid;
  }
  r.found = true;
  r.lo = std::min(lo, hi);
  r.hi = std::max(lo, hi);
  r.value = 0.5 * (lo + hi);
  return r;
}

// Brackets the root from the case's value p0 by factors of 2 both ways, then bisects.
Root find_root(Evaluator& ev, const CaseConfig& c, double p0, int s0) {
  const auto& br = c.onset.bracket;
  if (br.size() == 2) {
    const auto a = ev.at(br[0]), b = ev.at(br[1]);
    if (!a || !b)
      throw InputError(fmt::format("onset.bracket = [{:g}, {:g}]: {} = {:g} is not a valid case value: {}", br[0], br[1],
                                   ev.key, !a ? br[0] : br[1], ev.last_error));
    const int sa = sign_of(*a), sb = sign_of(*b);
    if (sa * sb > 0)
      throw InputError(fmt::format("onset.bracket = [{:g}, {:g}]: the growth rate of g = 0 has the same sign at both ends "
                                   "({:.4g} and {:.4g} /t0): the onset is not between them",
                                   br[0], br[1], a->lambda, b->lambda));
    return bisect(ev, br[0], sa, br[1], sb, c.onset.rtol);
  }
  Root r;
  if (s0 == 0) {
    r.found = true;
    r.value = r.lo = r.hi = p0;
    return r;
  }
  if (p0 == 0.0) {
    r.reason = fmt::format("the case's {} is 0, from which factors of 2 do not search: give onset.bracket", ev.key);
    return r;
  }
  // up: p0 2^k, down: p0 / 2^k; stop a direction at a value the case cannot take
  bool up = true, down = true;
  double last_up = p0, last_down = p0;
  for (int k = 1; k <= 60 && (up || down); ++k) {
    if (up) {
      const double p = p0 * std::ldexp(1.0, k);
      const auto a = ev.at(p);
      if (!a) up = false;
      else if (sign_of(*a) != s0) return bisect(ev, last_up, s0, p, sign_of(*a), c.onset.rtol);
      else last_up = p;
    }
    if (down) {
      const double p = p0 * std::ldexp(1.0, -k);
      const auto a = ev.at(p);
      if (!a) down = false;
      else if (sign_of(*a) != s0) return bisect(ev, p, sign_of(*a), last_down, s0, c.onset.rtol);
      else last_down = p;
    }
  }
  r.reason = fmt::format("the growth rate of g = 0 keeps its sign ({}) for {} from {:.6g} to {:.6g}: no onset found "
                         "(give onset.bracket to search elsewhere)",
                         s0 > 0 ? "unstable, flows" : "stable, no flow", ev.key, std::min(last_down, last_up),
                         std::max(last_down, last_up));
  return r;
}

}  // namespace

OnsetReport run_onset(const CaseConfig& c) {
  if (c.is_series())
    throw InputError("ngf onset takes a single case: the case is a series (set series.key = \"\" or use onset.parameter)");
  const auto scene = Scene::create(c);
  const GridSize grid = scene->grid();
  if (grid.two_d())
    throw InputError(fmt::format("ngf onset: not for the 2D {} scene (driven at a prescribed speed, it flows at any "
                                 "drive); the onset of flow is computed for the 1D scenes that fix the stress ratio",
                                 to_string(c.scene)));
  const OnsetAnalysis here = scene->onset_analysis(grid);
  if (!here.defined) throw InputError("ngf onset: " + here.why_not);
  const std::string key = !c.onset.parameter.empty() ? c.onset.parameter : scene->onset_parameter();
  if (key.empty()) throw InputError("ngf onset: the scene has no load parameter of its own here: set onset.parameter");
  const double p0 = numeric_value(c, key, "onset.parameter");
  const int s0 = sign_of(here);
  const double t0 = c.material.t0;

  Evaluator ev{c, key, grid, 0, {}};
  const Root root = find_root(ev, c, p0, s0);
  // the same on the grid of half the cells: a Richardson value (order 2) and an error estimate
  Root coarse;
  const GridSize half{grid.nx / 2, 0};
  const double ratio2 = std::pow(static_cast<double>(grid.nx) / half.nx, 2);  // (h_half / h)^2, 4 for even n
  if (root.found && half.nx >= 2) {
    Evaluator evc{c, key, half, 0, {}};
    CaseConfig cb = c;
    cb.onset.bracket.clear();
    const auto a = evc.at(root.value);
    if (a) coarse = find_root(evc, cb, root.value, sign_of(*a));
    ev.evaluations += evc.evaluations;
  }
  const std::optional<double> closed = scene->onset_closed_form(key);

  nlohmann::ordered_json j;
  j["ngf_version"] = version;
  j["case"] = c.name;
  j["scene"] = to_string(c.scene);
  j["grid_cells"] = grid.nx;
  j["parameter"] = key;
  j["value"] = p0;
  j["lambda_per_t0"] = here.lambda;
  j["lambda_error"] = here.lambda_error;
  j["growth_rate_per_s"] = here.lambda / t0;
  j["state"] = s0 > 0 ? "unstable: g = 0 grows, the case flows" : s0 < 0 ? "stable: g = 0 is the only steady state"
                                                                    : "at the onset (lambda within its round-off bound)";
  if (s0 != 0) j["time_scale_s"] = t0 / std::abs(here.lambda);
  j["max_mu"] = *std::max_element(here.mu.begin(), here.mu.end());
  j["mu_s"] = c.material.mu_s;
  nlohmann::ordered_json crit;
  if (root.found) {
    crit["value"] = root.value;
    crit["bracket"] = {root.lo, root.hi};
    if (root.value != 0.0) crit["distance"] = p0 / root.value - 1.0;  // the case's value relative to its onset
    if (coarse.found) {
      crit["value_half_grid"] = coarse.value;
      crit["half_grid_cells"] = half.nx;
      crit["richardson"] = root.value + (root.value - coarse.value) / (ratio2 - 1.0);
      crit["error_estimate"] = std::abs(root.value - coarse.value) / (ratio2 - 1.0);
    } else {
      crit["value_half_grid"] = nlohmann::ordered_json{
          {"reason", coarse.reason.empty() ? std::string("the grid has too few cells to halve") : coarse.reason}};
    }
    if (closed && std::isfinite(*closed)) {
      crit["closed_form"] = *closed;
      if (*closed != 0.0) crit["relative_to_closed_form"] = root.value / *closed - 1.0;
    }
  } else {
    crit["reason"] = root.reason;
  }
  crit["evaluations"] = ev.evaluations;
  j["critical"] = crit;

  OnsetReport rep;
  rep.json = j;
  std::string& t = rep.text;
  t += fmt::format("ngf onset: {} ({}), {} cells\n", c.name, to_string(c.scene), grid.nx);
  t += fmt::format("  {:<26} {} = {:.10g}\n", "case value", key, p0);
  t += fmt::format("  {:<26} {:.6g} /t0 (+- {:.1g}): {}\n", "leading eigenvalue", here.lambda, here.lambda_error,
                   j["state"].get<std::string>());
  if (s0 != 0)
    t += fmt::format("  {:<26} {:.6g} s (t0 / |lambda|, t0 = {:g} s)\n", s0 > 0 ? "growth time" : "decay time",
                     t0 / std::abs(here.lambda), t0);
  if (root.found) {
    t += fmt::format("  {:<26} {} = {:.10g}{}\n", "onset on this grid", key, root.value,
                     root.value != 0.0 ? fmt::format(" (case value {:+.4g} relative to it)", p0 / root.value - 1.0) : "");
    if (coarse.found)
      t += fmt::format("  {:<26} {:.10g} ({} cells {:.10g}; error estimate {:.2g})\n", "Richardson (order 2)",
                       crit["richardson"].get<double>(), half.nx, coarse.value, crit["error_estimate"].get<double>());
    if (crit.contains("relative_to_closed_form"))
      t += fmt::format("  {:<26} {:.10g} (grid value {:+.3g} relative)\n", "closed form", *closed,
                       crit["relative_to_closed_form"].get<double>());
  } else {
    t += fmt::format("  {:<26} {}\n", "onset", root.reason);
  }
  return rep;
}

OnsetReport run_onset_and_write(const CaseConfig& c, const std::string& dir) {
  OnsetReport rep = run_onset(c);
  const auto scene = Scene::create(c);
  const OnsetAnalysis a = scene->onset_analysis(scene->grid());
  const auto path = [&](const char* f) { return (std::filesystem::path(dir) / f).string(); };
  try {
    write_text_atomic(path("onset.json"), rep.json.dump(2) + "\n");
    ResultData d;
    d.string_attrs["ngf_version"] = version;
    d.string_attrs["scene"] = to_string(c.scene);
    d.string_attrs["case"] = c.name;
    d.string_attrs["coordinate"] = a.coordinate;
    d.string_attrs["parameter"] = rep.json["parameter"].get<std::string>();
    d.double_attrs["lambda_per_t0"] = a.lambda;
    d.double_attrs["lambda_error"] = a.lambda_error;
    d.double_attrs["mu_s"] = c.material.mu_s;
    d.double_attrs["t0"] = c.material.t0;
    if (rep.json["critical"].contains("value")) d.double_attrs["critical_value"] = rep.json["critical"]["value"].get<double>();
    d.centres = a.x;
    d.fields = {{"mode", "1", a.mode}, {"log_mode", "1", a.log_mode}, {"mu", "1", a.mu}};
    d.case_text = resolved_toml(c, scene->resolved());
    write_hdf5(path("onset.h5"), d);
  } catch (const std::exception& e) {
    throw InputError(fmt::format("cannot write the onset report to '{}': {}", dir, e.what()));
  }
  return rep;
}

}  // namespace ngf
