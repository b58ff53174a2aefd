// Text form of a run summary (the JSON form is written by the Simulation).
#include "ngf/io/summary.hpp"

#include <fmt/core.h>

namespace ngf {

std::string summary_text(const nlohmann::json& s) {
  std::string out;
  auto line = [&](const std::string& k, const std::string& v) { out += fmt::format("  {:<22} {}\n", k, v); };
  auto num = [&](const char* key) { return s.contains(key) ? fmt::format("{:.6g}", s[key].get<double>()) : std::string("-"); };
  out += fmt::format("ngf {}: case '{}' ({} scene, {} form, mode {})\n", s["ngf_version"].get<std::string>(),
                     s["case"].get<std::string>(), s["scene"].get<std::string>(), s["form"].get<std::string>(),
                     s["mode"].get<std::string>());
  const std::string state = s["state"].get<std::string>();
  line("state", state + (state == "steady" ? (s["converged"].get<bool>() ? " (verified: residual check passed)" : " (NOT verified)")
                         : state == "transient" ? " (end time reached)" : " (g collapsed towards 0: no flow)"));
  line("solve path", s["solve_path"].get<std::string>());
  line("residual max-norm", num("residual_max_norm"));
  line("w_wall", num("w_wall") + " " + s["w_unit"].get<std::string>());
  if (s.contains("wall_stress_ratio")) {
    line("wall stress ratio", num("wall_stress_ratio"));
    line("wall shear stress", num("wall_shear_stress_Pa") + " Pa");
  }
  if (s.contains("torque_per_height_N")) line("torque per height", num("torque_per_height_N") + " N m/m");
  if (s.contains("flow_rate_m2_per_s")) line("flow rate", num("flow_rate_m2_per_s") + " m^2/s");
  if (s.contains("torque_drive_Nm")) {
    line("torque drive / still", num("torque_drive_Nm") + " / " + num("torque_still_Nm") + " N m");
    line("torque imbalance", num("torque_imbalance"));
    const auto& b = s["band_fit"];
    auto mm = [](const nlohmann::json& v) { return v.is_number() ? fmt::format("{:.4g} mm", 1e3 * v.get<double>()) : std::string("-"); };
    line("mid-plane erf fit", fmt::format("R_c = {}, delta = {}{}", mm(b["R_c_m"]), mm(b["delta_m"]),
                                          b["ill_conditioned"].get<bool>() ? " (ill-conditioned: band not crossing the mid-plane?)" : ""));
    const auto& dh = s["dome_height_m"];
    line("dome height", fmt::format("{} at r = 0.5 R_S, {} at r = 0.8 R_S", mm(dh["r_0.5R_S"]), mm(dh["r_0.8R_S"])));
  }
  line("max g", num("max_g_per_s") + " 1/s");
  if (s.contains("t_final_s")) line("final time", num("t_final_s") + " s");
  for (const auto& p : s["probes"]) {
    std::string pos;
    for (auto it = p.begin(); it != p.end(); ++it)
      if (it.key().size() > 2 && it.key().substr(it.key().size() - 2) == "_m") pos = fmt::format("{} = {:.4g} m", it.key().substr(0, it.key().size() - 2), it.value().get<double>());
    if (p.contains("r_over_R_S"))
      pos = fmt::format("({:.3g} R_S, {:.3g} H)", p["r_over_R_S"].get<double>(), p["z_over_H"].get<double>());
    line("probe " + pos, fmt::format("w/w_wall = {:.6g}, g = {:.4g} 1/s, mu = {:.5g}", p["w_norm"].get<double>(),
                                     p["g_per_s"].get<double>(), p["mu"].get<double>()));
  }
  line("solve wall time", fmt::format("{:.2f} ms", 1e3 * s["solve_wall_time_s"].get<double>()));
  return out;
}

}  // namespace ngf
