// The run loop of the split-bottom shear cell: steady solves with grid sequencing, transients
// with IDA (KLU), verification, and the cell's diagnostics (torques and their balance, probes,
// the mid-plane erf fit, the dome height).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/core.h>
#include <numbers>

#include "ngf/errors.hpp"
#include "ngf/scenes/split_bottom.hpp"
#include "ngf/sim/band_fit.hpp"
#include "ngf/sim/runner.hpp"
#include "ngf/version.hpp"
#include "run_common.hpp"

namespace ngf {

namespace {

using detail::all_finite;
using detail::max_log_g;
using detail::stats_json;

// Steady solve with grid sequencing: coarse grids of half the cells per direction, down to
// 16 x 8 cells.
// omega/omega0 at the probe points of a state
std::vector<double> probe_values(const SplitBottomSetup& s, const AntiPlaneModel& model, const std::vector<double>& y) {
  std::vector<double> v(model.cells());
  for (int c = 0; c < model.cells(); ++c) v[c] = y[AntiPlaneModel::iw(c)] / s.omega0;
  std::vector<double> out;
  for (std::size_t k = 0; k < s.probes.size(); k += 2)
    out.push_back(bilinear(model.x_axis().centres(), model.y_axis().centres(), v, s.probes[k] * s.R_S,
                           s.probes[k + 1] * s.H, false));
  return out;
}

KinsolResult steady_2d(const Case& c, const SplitBottomSetup& setup, const AntiPlaneModel& model,
                       const KinsolOptions& kopt, std::string& path, std::vector<double>* coarse_probes = nullptr) {
  std::vector<double> y0 = setup.y0;
  std::string coarse_path;
  SolverStats coarse_stats;
  const long nr = c.integer("grid.nr"), nz = c.integer("grid.nz");
  if (c.flag("solver.sequencing") && nr >= 32 && nz >= 16) {
    Case cc = c.with("grid.nr=" + std::to_string(nr / 2)).with("grid.nz=" + std::to_string(nz / 2));
    const SplitBottomSetup sc = build_split_bottom(cc);
    const AntiPlaneModel mc(sc.spec);
    const KinsolResult rc = steady_2d(cc, sc, mc, kopt, coarse_path);
    coarse_stats = rc.stats;
    // Richardson needs the exact ratio 2 (the same mapping on half the cells)
    if (coarse_probes && nr % 2 == 0 && nz % 2 == 0) *coarse_probes = probe_values(sc, mc, rc.y);
    y0 = prolong(mc, rc.y, model);
  }
  return detail::finish_sequenced(model, y0, setup.y0, setup.y_estimate, setup.initial_desc, kopt,
                                  model.spec().material.t0, coarse_path, coarse_stats,
                                  fmt::format("{}x{}", model.nx(), model.ny()), path);
}

struct Diag2D {
  double torque_drive = 0, torque_still = 0, imbalance = 0, max_g = 0;
  std::vector<double> mid_r, mid_v;  // mid-plane profile of omega/omega0
  ErfFit fit;
  double dome_05 = NAN, dome_08 = NAN;
};

Diag2D diagnose_2d(const SplitBottomSetup& s, const AntiPlaneModel& model, const std::vector<double>& y) {
  Diag2D d;
  const auto b = model.boundary_fluxes(y.data());
  const double two_pi = 2.0 * std::numbers::pi;
  // torque applied on the material through a face: -2 pi Phi on low faces, +2 pi Phi on high faces
  for (double phi : b.x_lo) d.torque_drive += -two_pi * phi;  // shaft (rotating)
  for (double phi : b.x_hi) d.torque_still += two_pi * phi;   // outer wall
  for (double phi : b.y_hi) d.torque_still += two_pi * phi;   // free top (zero)
  // Bottom faces: the driving part is r < R_S + w/2 (disk and ramp), the still ring beyond. A face
  // that straddles that radius is apportioned by length, so that the split of the torque varies
  // continuously with the grid instead of jumping when a face end crosses the ramp end.
  const double r_end = s.R_S + 0.5 * s.split_width;
  const auto& rf = model.x_axis().faces();
  for (int i = 0; i < model.nx(); ++i) {
    const double t = -two_pi * b.y_lo[i];
    const double f = std::clamp((r_end - rf[i]) / (rf[i + 1] - rf[i]), 0.0, 1.0);
    d.torque_drive += f * t;
    d.torque_still += (1.0 - f) * t;
  }
  d.imbalance = (d.torque_drive + d.torque_still) / std::abs(d.torque_drive);
  for (int c = 0; c < model.cells(); ++c) d.max_g = std::max(d.max_g, std::exp(y[AntiPlaneModel::iu(c)]));
  const auto& rc = model.x_axis().centres();
  const auto& zc = model.y_axis().centres();
  std::vector<double> v(model.cells());
  for (int c = 0; c < model.cells(); ++c) v[c] = y[AntiPlaneModel::iw(c)] / s.omega0;
  d.mid_r = rc;
  d.mid_v.resize(rc.size());
  for (std::size_t i = 0; i < rc.size(); ++i) d.mid_v[i] = bilinear(rc, zc, v, rc[i], 0.5 * s.H, false);
  d.fit = fit_erf_band(d.mid_r, d.mid_v);
  auto dome = [&](double r) {
    std::vector<double> prof(zc.size());
    for (std::size_t j = 0; j < zc.size(); ++j) prof[j] = bilinear(rc, zc, v, r, zc[j], false);
    return crossing_height(zc, prof, 0.5);
  };
  d.dome_05 = dome(0.5 * s.R_S);
  d.dome_08 = dome(0.8 * s.R_S);
  return d;
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

RunOutput run_split_bottom(Case& c) {
  const auto t_start = std::chrono::steady_clock::now();
  SplitBottomSetup setup = build_split_bottom(c);
  AntiPlaneModel model(setup.spec);
  const Material& mat = setup.spec.material;
  const int nc = model.cells();
  const std::string mode = c.str("case.mode");
  double arrest_log_g = 0.0;
  const KinsolOptions kopt = detail::kinsol_options(c, setup.g_nominal, arrest_log_g, &setup.y0);

  RunOutput out;
  ResultData& data = out.data;
  std::vector<double> y;
  std::string path;
  SolverStats ida_stats, kin_stats;
  double t_final = 0.0;
  std::vector<double> coarse_probe_values;  // from the previous sequencing level, for Richardson
  if (mode == "steady") {
    KinsolResult r;
    if (setup.spec.form == Form::reduced && c.str("solver.reduced_start") == "dynamic") {
      Case cd = c.with("case.form=dynamic");
      const SplitBottomSetup sd = build_split_bottom(cd);
      const AntiPlaneModel md(sd.spec);
      std::string dyn_path;
      const KinsolResult rd = steady_2d(cd, sd, md, kopt, dyn_path);
      r = detail::reduced_from_dynamic(model, rd, dyn_path, kopt, mat.t0, path);
    } else {
      r = steady_2d(c, setup, model, kopt, path, &coarse_probe_values);
    }
    y = r.y;
    kin_stats = r.stats;
    if (max_log_g(y) < arrest_log_g)
      throw SolverError("the steady solve landed on g = 0 (no flow)", 0, 0.0, "check the drive and the material");
    out.state = "steady";
  } else {
    const IdaOptions iopt = detail::ida_options(c, mat.t0);
    const bool snapshots = c.flag("output.snapshots");
    const bool to_steady = mode == "transient-to-steady";
    const double ss_tol = c.number("solver.ss_tol");
    std::vector<double> s_td, s_ts, s_maxg, s_meas, s_rc, s_delta, snap_w, snap_g;
    auto on_output = [&](double t, const double* yy, const double* yp) {
      const std::vector<double> v(yy, yy + model.size());
      const Diag2D d = diagnose_2d(setup, model, v);
      data.times.push_back(t);
      s_td.push_back(d.torque_drive);
      s_ts.push_back(d.torque_still);
      s_maxg.push_back(d.max_g);
      s_meas.push_back(detail::steady_measure(yp, model.size(), mat.t0));
      // a profile that cannot be fitted (e.g. at the start) is recorded as 0, not NaN
      s_rc.push_back(d.fit.ok && std::isfinite(d.fit.R_c) ? d.fit.R_c : 0.0);
      s_delta.push_back(d.fit.ok && std::isfinite(d.fit.delta) ? d.fit.delta : 0.0);
      if (snapshots)
        for (int k = 0; k < nc; ++k) {
          snap_w.push_back(yy[AntiPlaneModel::iw(k)]);
          snap_g.push_back(std::exp(yy[AntiPlaneModel::iu(k)]));
        }
    };
    bool arrested = false, steady = false;
    auto monitor = [&](double, const double* yy, const double* yp) {
      double mlg = -INFINITY;
      for (int k = 0; k < nc; ++k) mlg = std::max(mlg, yy[AntiPlaneModel::iu(k)]);
      if (mlg < arrest_log_g) return arrested = true;
      if (to_steady && detail::steady_measure(yp, model.size(), mat.t0) < ss_tol) return steady = true;
      return false;
    };
    const IdaResult r = integrate(model, setup.y0, iopt, on_output, monitor);
    ida_stats = r.stats;
    y = r.y;
    t_final = r.t;
    if (data.times.empty() || data.times.back() < r.t) on_output(r.t, r.y.data(), r.yp.data());
    data.series_scalars = {{"torque_drive", "N m", s_td}, {"torque_still", "N m", s_ts}, {"max_g", "1/s", s_maxg},
                           {"steady_measure", "1", s_meas}, {"R_c", "m", s_rc}, {"delta", "m", s_delta}};
    if (snapshots) {
      data.series_fields.push_back({"w", "rad/s", snap_w});
      data.series_fields.push_back({"g", "1/s", snap_g});
    }
    double dw = NAN, dlng = NAN;
    detail::finish_transient(c, model, r, arrested, steady, kopt, y, out, path, kin_stats, dw, dlng);
  }
  const double solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  double res_norm = 0.0, res_tol = 0.0;
  detail::verify_final_state(c, model, y, t_final, out, res_norm, res_tol);

  const Fields f = model.fields(y.data());
  const Diag2D d = diagnose_2d(setup, model, y);
  std::vector<double> w_norm(nc);
  for (int k = 0; k < nc; ++k) w_norm[k] = f.w[k] / setup.omega0;

  nlohmann::json& s = out.summary;
  detail::common_summary(s, c, "split_bottom", out, res_norm, res_tol, path, solve_seconds);
  s["w_name"] = "omega";
  s["w_unit"] = "rad/s";
  s["w_wall"] = setup.omega0;
  s["H_m"] = setup.H;
  s["R_S_m"] = setup.R_S;
  s["P_top_Pa"] = setup.P_top;
  s["torque_drive_Nm"] = d.torque_drive;
  s["torque_still_Nm"] = d.torque_still;
  s["torque_imbalance"] = d.imbalance;
  s["max_g_per_s"] = d.max_g;
  if (mode != "steady") s["t_final_s"] = t_final;
  // A fit that did not converge has no meaningful parameters: reported as null (with the flags).
  auto fitted = [&](double v) { return d.fit.ok ? number_or_null(v) : nlohmann::json(nullptr); };
  s["band_fit"] = {{"R_c_m", fitted(d.fit.R_c)}, {"delta_m", fitted(d.fit.delta)}, {"A0", fitted(d.fit.A0)},
                   {"rms", fitted(d.fit.rms)},   {"ok", d.fit.ok},                  {"ill_conditioned", d.fit.ill_conditioned}};
  s["dome_height_m"] = {{"r_0.5R_S", number_or_null(d.dome_05)}, {"r_0.8R_S", number_or_null(d.dome_08)}};
  s["grid"] = {{"nr", model.nx()}, {"nz", model.ny()},
               {"min_dr_m", model.x_axis().min_width()}, {"min_dz_m", model.y_axis().min_width()}};
  s["stats"] = {{"ida", stats_json(ida_stats)}, {"kinsol", stats_json(kin_stats)}};
  nlohmann::json probes = nlohmann::json::array();
  const auto& rc = model.x_axis().centres();
  const auto& zc = model.y_axis().centres();
  std::vector<double> ln_g(nc);
  for (int k = 0; k < nc; ++k) ln_g[k] = std::log(f.g[k]);
  for (std::size_t k = 0; k < setup.probes.size(); k += 2) {
    const double r = setup.probes[k] * setup.R_S, z = setup.probes[k + 1] * setup.H;
    probes.push_back({{"r_over_R_S", setup.probes[k]},
                      {"z_over_H", setup.probes[k + 1]},
                      {"w_norm", bilinear(rc, zc, w_norm, r, z, false)},
                      {"g_per_s", std::exp(bilinear(rc, zc, ln_g, r, z, false))},
                      {"mu", bilinear(rc, zc, f.mu, r, z, false)}});
  }
  s["probes"] = probes;
  // Richardson extrapolation of the probe values from the last two sequencing levels (grids
  // refined by 2 with the same mapping, second order): q + (q - q_coarse)/3, and the size of the
  // correction as an error estimate of the fine-grid value.
  if (coarse_probe_values.size() == probes.size() && !coarse_probe_values.empty()) {
    for (std::size_t k = 0; k < probes.size(); ++k) {
      const double q = probes[k]["w_norm"].get<double>(), qc = coarse_probe_values[k];
      probes[k]["w_norm_richardson"] = q + (q - qc) / 3.0;
      probes[k]["w_norm_error_estimate"] = std::abs(q - qc) / 3.0;
    }
    s["probes"] = probes;
  }

  data.string_attrs = {{"ngf_version", ngf::version}, {"scene", "split_bottom"}, {"form", c.str("case.form")},
                       {"mode", mode}, {"geometry", "axisymmetric"}, {"coordinate", "r,z"},
                       {"w_name", "omega"}, {"w_unit", "rad/s"}, {"state", out.state}, {"solve_path", path},
                       {"top", setup.P_top > 0.0 ? "plate" : "free"}};
  data.double_attrs = {{"w_wall", setup.omega0}, {"mu_s", mat.mu_s}, {"residual_max_norm", res_norm},
                       {"R_S", setup.R_S},       {"R_shaft", setup.R_shaft}, {"R_out", setup.R_out},
                       {"H", setup.H},           {"split_width", setup.split_width}, {"P_top", setup.P_top}};
  data.int_attrs = {{"converged", out.converged ? 1 : 0}};
  data.grid = {{"r_centres", "m", rc}, {"z_centres", "m", zc}, {"r_faces", "m", model.x_axis().faces()},
               {"z_faces", "m", model.y_axis().faces()}};
  data.field_shape = {static_cast<std::size_t>(model.ny()), static_cast<std::size_t>(model.nx())};
  data.fields = {{"w", "rad/s", f.w}, {"w_norm", "1", w_norm}, {"g", "1/s", f.g}, {"mu", "1", f.mu},
                 {"P", "Pa", setup.spec.P}, {"gdot", "1/s", f.gdot}, {"I", "1", f.I}, {"xi", "m", f.xi},
                 {"g_loc", "1/s", f.g_loc}};
  data.case_text = c.resolved_toml();
  data.stats = {{"ida_steps", double(ida_stats.steps)},
                {"ida_jacobian_evals", double(ida_stats.jacobian_evals)},
                {"kinsol_newton_iters", double(kin_stats.newton_iters)},
                {"kinsol_jacobian_evals", double(kin_stats.jacobian_evals)},
                {"solve_wall_time_s", solve_seconds}};
  detail::check_outputs_finite(data, s, t_final);
  return out;
}

}  // namespace ngf
