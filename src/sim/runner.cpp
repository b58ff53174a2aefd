// The run loop (see include/ngf/sim/runner.hpp).
#include "ngf/sim/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string_view>
#include <fmt/core.h>

#include "ngf/errors.hpp"
#include "ngf/solvers/kinsol_driver.hpp"
#include "ngf/version.hpp"
#include "ngf/io/xdmf.hpp"
#include "run_common.hpp"

namespace ngf {

namespace {

using detail::all_finite;
using detail::max_log_g;
using detail::stats_json;

// Steady solve with grid sequencing: the solution on a 4 times coarser grid (itself found the
// same way) is prolonged, ln g and w linearly, as the first guess. Newton then needs a few
// iterations on the fine grid instead of many from the local-rheology estimate.
KinsolResult steady_sequenced(const Case& c, const SceneSetup& scene, const AntiPlaneModel& model,
                              const KinsolOptions& kopt, std::string& path, int depth = 0) {
  const int n = model.nx();
  std::vector<double> y0 = scene.y0;
  std::string coarse_path;
  SolverStats coarse_stats;
  if (c.flag("solver.sequencing") && n > 100) {
    const int nc = n / 4;
    Case cc = c.with("grid.n=" + std::to_string(nc));
    const SceneSetup sc = build_scene(cc);
    const AntiPlaneModel mc(sc.spec);
    const KinsolResult rc = steady_sequenced(cc, sc, mc, kopt, coarse_path, depth + 1);
    coarse_stats = rc.stats;
    y0 = prolong(mc, rc.y, model);
  }
  return detail::finish_sequenced(model, y0, scene.y0, scene.y_estimate, scene.initial_desc, kopt,
                                  model.spec().material.t0, coarse_path, coarse_stats, fmt::format("{} cells", n), path);
}

// Why a 1D scene has no flowing steady state, from what is known before any solve: the stress
// ratio that momentum balance fixes for a stress or gravity drive, and a chute's H_stop.
std::string onset_advice(const Case& c, const SceneSetup& scene, const std::string& fallback) {
  const Material& m = scene.spec.material;
  if (scene.scene == "chute") {
    const double tan_theta = std::tan(c.number("geometry.theta_deg") * std::numbers::pi / 180.0);
    if (tan_theta <= m.mu_s)
      return fmt::format("tan(theta) = {:.4g} <= mu_s = {:.4g}: the stress ratio stays below yield in a layer of any "
                         "thickness, g = 0 is the only steady state; tilt the chute beyond atan(mu_s) = {:.4g} deg",
                         tan_theta, m.mu_s, std::atan(m.mu_s) * 180.0 / std::numbers::pi);
    if (c.number("pressure.P_top") == 0.0 && scene.spec.g_bc.x_lo[0].kind == FluidityBC::dirichlet && scene.spec.g_bc.x_lo[0].value == 0.0) {
      const double H = c.number("geometry.H");
      const double H_stop = 0.5 * std::numbers::pi * m.A * m.d / std::sqrt(tan_theta - m.mu_s);
      if (H < H_stop)
        return fmt::format("H = {:.4g} m is below H_stop = (pi/2) A d / sqrt(tan(theta) - mu_s) = {:.4g} m: the layer "
                           "arrests (g = 0 is the only steady state); a thicker layer or a steeper chute flows",
                           H, H_stop);
    }
  }
  const VelocityBC &w_lo = scene.spec.w_bc.x_lo[0], &w_hi = scene.spec.w_bc.x_hi[0];
  const bool speed_driven = (w_lo.kind == VelocityBC::velocity && w_lo.value != 0.0) ||
                            (w_hi.kind == VelocityBC::velocity && w_hi.value != 0.0);
  if (!speed_driven) {
    // the stress ratio follows from momentum balance alone
    const LocalSolution loc = local_solution(scene.spec);
    const double mu_max = *std::max_element(loc.mu.begin(), loc.mu.end());
    if (mu_max <= m.mu_s)
      return fmt::format("the stress ratio that the drive fixes is at most {:.4g} <= mu_s = {:.4g} everywhere: below "
                         "yield, g = 0 is the only steady state; drive harder", mu_max, m.mu_s);
  }
  return fallback;
}

}  // namespace

RunOutput run_case(Case& c) {
  if (c.scene() == "split_bottom") return run_split_bottom(c);
  const auto t_start = std::chrono::steady_clock::now();
  SceneSetup scene = build_scene(c);
  AntiPlaneModel model(scene.spec);
  const Material& mat = scene.spec.material;
  const int n = model.nx();
  const std::string mode = c.str("case.mode");

  double arrest_log_g = 0.0;
  const KinsolOptions kopt = detail::kinsol_options(c, scene.g_nominal, arrest_log_g, &scene.y0);

  RunOutput out;
  std::vector<double> y;
  std::string path;
  SolverStats ida_stats, kin_stats;
  double t_final = 0.0;
  double polish_dw = NAN, polish_dlng = NAN;
  ResultData& data = out.data;

  if (mode == "steady") {
    KinsolResult r;
    try {
      if (scene.spec.form == Form::reduced && c.str("solver.reduced_start") == "dynamic") {
        // The reduced form's kink at mu = mu_s makes Newton harder than on the dynamic form; the
        // dynamic steady state differs from the reduced one at second order: start from it.
        Case cd = c.with("case.form=dynamic");
        const SceneSetup sd = build_scene(cd);
        const AntiPlaneModel md(sd.spec);
        std::string dyn_path;
        const KinsolResult rd = steady_sequenced(cd, sd, md, kopt, dyn_path);
        r = detail::reduced_from_dynamic(model, rd, dyn_path, kopt, mat.t0, path);
      } else {
        r = steady_sequenced(c, scene, model, kopt, path);
      }
    } catch (const SolverError& e) {
      if (std::string_view(e.what()).starts_with("no flowing steady state"))
        throw SolverError(e.what(), e.flag(), e.time(), onset_advice(c, scene, e.advice()));
      throw;
    }
    y = r.y;
    kin_stats = r.stats;
    if (max_log_g(y) < arrest_log_g)
      throw SolverError("the steady solve landed on g = 0 (no flow): max g is below solver.arrest_ratio times "
                        "the nominal fluidity", 0, 0.0,
                        "the scene is below its flow onset; run mode = \"transient-to-steady\" to confirm the arrest");
    out.state = "steady";
  } else {
    const IdaOptions iopt = detail::ida_options(c, mat.t0);
    const bool snapshots = c.flag("output.snapshots");
    std::vector<double> s_ratio, s_tau, s_torque, s_maxg, s_q, s_meas, snap_w, snap_g;
    auto on_output = [&](double t, const double* yy, const double* yp) {
      std::vector<double> v(yy, yy + model.size());
      const Diagnostics d = diagnose(scene, model, v);
      data.times.push_back(t);
      s_ratio.push_back(d.wall_stress_ratio);
      s_tau.push_back(d.wall_shear_stress);
      s_torque.push_back(d.torque_per_height);
      s_maxg.push_back(d.max_g);
      s_q.push_back(d.flow_rate);
      s_meas.push_back(detail::steady_measure(yp, model.size(), mat.t0));
      if (snapshots)
        for (int i = 0; i < n; ++i) {
          snap_w.push_back(yy[AntiPlaneModel::iw(i)]);
          snap_g.push_back(std::exp(yy[AntiPlaneModel::iu(i)]));
        }
    };
    const bool to_steady = mode == "transient-to-steady";
    const double ss_tol = c.number("solver.ss_tol");
    bool arrested = false, steady = false;
    auto monitor = [&](double, const double* yy, const double* yp) {
      double mlg = -INFINITY;
      for (int i = 0; i < n; ++i) mlg = std::max(mlg, yy[AntiPlaneModel::iu(i)]);
      if (mlg < arrest_log_g) {
        arrested = true;
        return true;
      }
      if (to_steady && detail::steady_measure(yp, model.size(), mat.t0) < ss_tol) {
        steady = true;
        return true;
      }
      return false;
    };
    const IdaResult r = integrate(model, scene.y0, iopt, on_output, monitor);
    ida_stats = r.stats;
    y = r.y;
    t_final = r.t;
    // the final state is always part of the series
    if (data.times.empty() || data.times.back() < r.t) on_output(r.t, r.y.data(), r.yp.data());
    data.series_scalars = {{"wall_stress_ratio", "1", s_ratio}, {"wall_shear_stress", "Pa", s_tau},
                           {"max_g", "1/s", s_maxg},           {"flow_rate", "m^2/s", s_q},
                           {"steady_measure", "1", s_meas}};
    if (scene.spec.geometry == Geometry::axisymmetric)
      data.series_scalars.push_back({"torque_per_height", "N m/m", s_torque});
    if (snapshots) {
      data.series_fields.push_back({"w", scene.w_unit, snap_w});
      data.series_fields.push_back({"g", "1/s", snap_g});
    }
    detail::finish_transient(c, model, r, arrested, steady, kopt, y, out, path, kin_stats, polish_dw, polish_dlng);
  }
  const double solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  double res_norm = 0.0, res_tol = 0.0;
  detail::verify_final_state(c, model, y, t_final, out, res_norm, res_tol);

  const Fields f = model.fields(y.data());
  const Diagnostics d = diagnose(scene, model, y);
  std::vector<double> w_norm(n);
  for (int i = 0; i < n; ++i) w_norm[i] = f.w[i] / d.w_wall;
  std::vector<double> I(n), P = scene.spec.P;
  for (int i = 0; i < n; ++i) I[i] = f.I[i];

  // summary
  nlohmann::json& s = out.summary;
  detail::common_summary(s, c, scene.scene, out, res_norm, res_tol, path, solve_seconds);
  s["w_name"] = scene.w_name;
  s["w_unit"] = scene.w_unit;
  s["w_wall"] = d.w_wall;
  s["wall_stress_ratio"] = d.wall_stress_ratio;
  s["wall_shear_stress_Pa"] = d.wall_shear_stress;
  if (scene.spec.geometry == Geometry::axisymmetric) s["torque_per_height_N"] = d.torque_per_height;
  s["flow_rate_m2_per_s"] = d.flow_rate;
  s["max_g_per_s"] = d.max_g;
  if (mode != "steady") s["t_final_s"] = t_final;
  // (polish_dw is in units of the velocity scale, the nominal wall speed)
  if (!std::isnan(polish_dw)) s["polish_change"] = {{"max_dw_over_w_scale", polish_dw}, {"max_dln_g", polish_dlng}};
  s["grid"] = {{"n", n}, {"min_width_m", model.x_axis().min_width()}, {"max_width_m", model.x_axis().max_width()}};
  s["stats"] = {{"ida", stats_json(ida_stats)}, {"kinsol", stats_json(kin_stats)}};
  nlohmann::json probes = nlohmann::json::array();
  const auto& xc = model.x_axis().centres();
  std::vector<double> ln_g(n);  // g is interpolated in log space: it spans decades
  for (int i = 0; i < n; ++i) ln_g[i] = std::log(f.g[i]);
  for (double x : scene.probes)
    probes.push_back({{scene.coordinate + "_m", x},
                      {"w_norm", interpolate(xc, w_norm, x)},
                      {"g_per_s", std::exp(interpolate(xc, ln_g, x))},
                      {"mu", interpolate(xc, f.mu, x)}});
  s["probes"] = probes;

  // result data
  data.string_attrs = {{"ngf_version", ngf::version}, {"scene", scene.scene}, {"form", c.str("case.form")},
                       {"mode", mode}, {"geometry", to_string(scene.spec.geometry)}, {"coordinate", scene.coordinate},
                       {"w_name", scene.w_name}, {"w_unit", scene.w_unit}, {"state", out.state},
                       {"solve_path", path}};
  data.double_attrs = {{"w_wall", d.w_wall}, {"mu_s", mat.mu_s}, {"residual_max_norm", res_norm}};
  data.int_attrs = {{"converged", out.converged ? 1 : 0}};
  data.centres = xc;
  data.faces = model.x_axis().faces();
  data.fields = {{"w", scene.w_unit, f.w}, {"w_norm", "1", w_norm}, {"g", "1/s", f.g},  {"mu", "1", f.mu},
                 {"P", "Pa", P},           {"gdot", "1/s", f.gdot}, {"I", "1", I},     {"xi", "m", f.xi},
                 {"g_loc", "1/s", f.g_loc}};
  if (c.flag("output.local_solution")) {
    const LocalSolution loc = local_solution(scene.spec);
    std::vector<double> lw(n);
    for (int i = 0; i < n; ++i) lw[i] = loc.w[i] / d.w_wall;
    data.local = {{"w", scene.w_unit, loc.w}, {"w_norm", "1", lw}, {"g", "1/s", loc.g}, {"mu", "1", loc.mu}};
  }
  data.case_text = c.resolved_toml();
  data.stats = {{"ida_steps", double(ida_stats.steps)},
                {"ida_residual_evals", double(ida_stats.residual_evals)},
                {"ida_jacobian_evals", double(ida_stats.jacobian_evals)},
                {"ida_newton_iters", double(ida_stats.newton_iters)},
                {"kinsol_newton_iters", double(kin_stats.newton_iters)},
                {"kinsol_residual_evals", double(kin_stats.residual_evals)},
                {"kinsol_jacobian_evals", double(kin_stats.jacobian_evals)},
                {"solve_wall_time_s", solve_seconds}};
  detail::check_outputs_finite(data, s, t_final);
  return out;
}

void record_run_failure(const std::string& dir, const std::string& name, const std::string& kind,
                        const std::string& message) {
  namespace fs = std::filesystem;
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!name.empty())
    for (const char* ext : {".h5", ".xdmf", ".resolved.toml"}) fs::remove(fs::path(dir) / (name + ext), ec);
  for (const char* f : {"summary.json", "series.csv", "series.json"}) fs::remove(fs::path(dir) / f, ec);
  const nlohmann::json j = {{"case", name}, {"error", kind}, {"message", message}};
  try {
    write_text_atomic((fs::path(dir) / "error.json").string(), j.dump(2) + "\n");
  } catch (...) {
  }
}

RunOutput run_and_write(Case& c, const std::string& dir) {
  RunOutput out = run_case(c);
  // An output that cannot be written is a problem of the given directory: an input error.
  try {
    std::filesystem::create_directories(dir);
    const std::string base = (std::filesystem::path(dir) / c.name()).string();
    write_text_atomic(base + ".resolved.toml", c.resolved_toml());
    write_hdf5(base + ".h5", out.data);
    if (!out.data.field_shape.empty()) {  // 2D: an XDMF file beside it for ParaView
      XdmfGrid2D x;
      x.h5_file = c.name() + ".h5";
      for (const auto& f : out.data.grid) {
        if (f.name == "r_faces") x.x_faces = f.values;
        if (f.name == "z_faces") x.y_faces = f.values;
      }
      for (const auto& f : out.data.fields) x.cell_fields.push_back("/fields/" + f.name);
      for (const auto& f : out.data.series_fields) x.series_fields.push_back("/series/" + f.name);
      if (!x.series_fields.empty()) x.times = out.data.times;
      write_xdmf(base + ".xdmf", x);
    }
    write_text_atomic((std::filesystem::path(dir) / "summary.json").string(), out.summary.dump(2) + "\n");
  } catch (const std::exception& e) {
    throw InputError(fmt::format("cannot write the results to '{}': {}", dir, e.what()));
  }
  return out;
}

}  // namespace ngf
