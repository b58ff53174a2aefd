// Test support: the method of manufactured solutions for AntiPlaneModel, 1D and 2D. Pointwise
// quantities and sources of exact fields are written out from docs/model.md section 2
// (independent of ngf::rheology); a manufactured problem becomes a ModelSpec, and one grid
// level is solved from the perturbed exact state and measured.
#pragma once
#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ngf/model/antiplane_model.hpp"

namespace ngf::test {

// Exact fields and their derivatives at one point (the y parts are 0 in a 1D problem).
struct MmsExact {
  double w = 0, wx = 0, wy = 0, wxx = 0, wyy = 0;
  double g = 0, gx = 0, gy = 0, gxx = 0, gyy = 0;
  double P = 0, Px = 0, Py = 0;
};
using MmsField = std::function<MmsExact(double x, double y)>;

// With the metric m = r (axisymmetric) or 1: gdot = m |grad w|, mu = gdot/g,
// I = gdot sqrt(rho d^2/P), lap = g_xx + g_yy (+ g_x/r), g_loc = sqrt(P/(rho d^2)) (1/mu) ((mu - mu_s)/b)^(1/alpha).
struct MmsDerived {
  double gdot, mu, I, lap, g_loc;
};
MmsDerived mms_derived(Geometry geometry, const Material& m, double x, const MmsExact& E);
// Momentum source f = -[d/dx(a K w_x) + d/dy(a K w_y)], K = P/g, a = r^3 (axisymmetric) or 1.
double mms_momentum_source(Geometry geometry, double x, const MmsExact& E);
// Fluidity source S (1/s) such that the exact fields satisfy the steady equation of the form:
//   dynamic   S = -[A^2 d^2 lap g - mu_s g + gdot - b I^alpha g]
//   reduced   S = -[A^2 d^2 lap g - (mu_s - mu) g]                   (mu <= mu_s)
//             S = -[A^2 d^2 lap g - alpha (mu - mu_s)(g - g_loc)]     (mu >  mu_s)
double mms_fluidity_source(Geometry geometry, Form form, const Material& m, double x, const MmsExact& E);

// A manufactured problem: per side (indexed by Boundary) the exact velocity on every boundary
// face (its value at the face centre) or a free (traction-free) side, where the exact flux
// (P/g) dw/dn must vanish (a free surface, P = 0 there); and the exact g or zero flux.
struct MmsProblem {
  Geometry geometry = Geometry::planar;
  Form form = Form::dynamic;
  Material material;
  AxisSpec x_axis;
  std::optional<AxisSpec> y_axis;  // none: a 1D problem
  MmsField exact;
  std::array<VelocityBC::Kind, 4> w_kind{};  // velocity (the default) or free
  std::array<FluidityBC::Kind, 4> g_kind{};
  double V = 1.0;  // velocity scale: w_scale, and the measure of the momentum residual
};
// P and the sources at the cell centres; P_min = 0 (the floor inactive), mu_eps = 1e-12.
// P may vanish on a free side (the cell centres are inside, where P > 0).
ModelSpec mms_spec(const MmsProblem& p);
// The exact state at the centres; `perturb` adds w (1 + 0.001 t) and ln g + 0.01 t with
// t = sin(2 pi s + 0.3), times cos(pi t_y + 0.2) in 2D (s, t_y the relative positions).
std::vector<double> mms_state(const AntiPlaneModel& m, const MmsField& exact, bool perturb);

struct MmsLevel {
  int nx = 0, ny = 0;
  double err_w = 0, err_g = 0;  // max-norm errors relative to max |w_ex| and max g_ex
  double res_w = 0, res_g = 0;  // residual of the exact state: momentum rows / |V|, fluidity rows of interior cells
  long newton = 0;
  bool converged = false;
  double seconds = 0;
};
// One level: the residual of the exact state, then kinsol_solve from the perturbed exact state.
MmsLevel mms_level(const MmsProblem& p);
// Observed order between two levels from the ratio of their cell counts along x.
double mms_order(const MmsLevel& coarse, const MmsLevel& fine, double e_coarse, double e_fine);
// The convergence table of a case (title line, then a row per level).
std::string mms_table(const std::string& title, const std::vector<MmsLevel>& levels);

}  // namespace ngf::test
