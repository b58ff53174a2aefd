// The split-bottom shear cell (docs/model.md section 5): r in [R_shaft, R_out], z in [0, H] up
// from the bottom plate. Shaft and disk r < R_S rotate at omega0 (the bottom speed falls over the
// split width), the ring beyond R_S and the outer wall are still; the top is traction-free (free
// surface, or a top plate carrying P_top without shear traction); zero fluidity flux on every
// boundary. P = P_top + phi drho G (H - z). The scene itself is made by Scene::create.
#pragma once

namespace ngf {

// Mean of the bottom speed profile (omega0 inside, a linear or smooth (C1) fall over the split,
// 0 outside) over [a, b]: the prescribed speed of a bottom face.
double bottom_speed(double a, double b, double R_S, double width, double omega0, bool smooth = false);

// The limit T* of T(h) = T* + a h^2 ln h + b h^2 through the values on h, 2h, 4h (the smooth split
// profile's torque expansion, docs/model.md section 7): T0 + (7 (T0 - T1) - (T1 - T2)) / 9.
double extrapolate_h2_log_h(double t_h, double t_2h, double t_4h);

}  // namespace ngf
