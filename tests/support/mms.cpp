// Manufactured solutions for the tests (see tests/support/mms.hpp).
#include "mms.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "ngf/solvers/kinsol_driver.hpp"

namespace ngf::test {

namespace {
constexpr double pi = std::numbers::pi;
bool axi(Geometry g) { return g == Geometry::axisymmetric; }
}  // namespace

MmsDerived mms_derived(Geometry geometry, const Material& m, double x, const MmsExact& E) {
  MmsDerived D{};
  const double metric = axi(geometry) ? x : 1.0;
  D.gdot = metric * std::hypot(E.wx, E.wy);
  D.mu = D.gdot / E.g;
  D.I = D.gdot * std::sqrt(m.rho * m.d * m.d / E.P);
  D.lap = E.gxx + E.gyy + (axi(geometry) ? E.gx / x : 0.0);
  D.g_loc = D.mu > m.mu_s ? std::sqrt(E.P / (m.rho * m.d * m.d)) / D.mu * std::pow((D.mu - m.mu_s) / m.b, 1.0 / m.alpha)
                          : 0.0;
  return D;
}

double mms_momentum_source(Geometry geometry, double x, const MmsExact& E) {
  const double a = axi(geometry) ? x * x * x : 1.0;
  const double ax = axi(geometry) ? 3.0 * x * x : 0.0;
  const double K = E.P / E.g;
  const double Kx = E.Px / E.g - E.P * E.gx / (E.g * E.g);
  const double Ky = E.Py / E.g - E.P * E.gy / (E.g * E.g);
  return -(ax * K * E.wx + a * Kx * E.wx + a * K * E.wxx + a * Ky * E.wy + a * K * E.wyy);
}

double mms_fluidity_source(Geometry geometry, Form form, const Material& m, double x, const MmsExact& E) {
  const MmsDerived D = mms_derived(geometry, m, x, E);
  const double A2d2 = m.A * m.A * m.d * m.d;
  if (form == Form::dynamic) return -(A2d2 * D.lap - m.mu_s * E.g + D.gdot - m.b * std::pow(D.I, m.alpha) * E.g);
  if (D.mu <= m.mu_s) return -(A2d2 * D.lap - (m.mu_s - D.mu) * E.g);
  return -(A2d2 * D.lap - m.alpha * (D.mu - m.mu_s) * (E.g - D.g_loc));
}

ModelSpec mms_spec(const MmsProblem& p) {
  ModelSpec s;
  s.geometry = p.geometry;
  s.form = p.form;
  s.material = p.material;
  s.x_axis = p.x_axis;
  s.y_axis = p.y_axis;
  s.P_min = 0.0;
  s.mu_eps = 1e-12;
  s.w_scale = std::abs(p.V);
  const Axis ax(p.x_axis), ay(p.y_axis ? Axis(*p.y_axis) : Axis::unit_depth());
  for (double y : ay.centres())
    for (double x : ax.centres()) {
      const MmsExact E = p.exact(x, y);
      s.P.push_back(E.P);
      s.body_force.push_back(mms_momentum_source(p.geometry, x, E));
      s.g_source.push_back(mms_fluidity_source(p.geometry, p.form, p.material, x, E));
    }
  auto wall = [&](Boundary b, double x, double y) {
    const MmsExact E = p.exact(x, y);
    const FluidityBC::Kind k = p.g_kind[static_cast<int>(b)];
    const VelocityBC::Kind wk = p.w_kind[static_cast<int>(b)];
    s.w_bc[b].push_back({wk, wk == VelocityBC::velocity ? E.w : 0.0});
    s.g_bc[b].push_back({k, k == FluidityBC::dirichlet ? E.g : 0.0});
  };
  for (double y : ay.centres()) {
    wall(Boundary::x_lo, ax.lo(), y);
    wall(Boundary::x_hi, ax.hi(), y);
  }
  if (p.y_axis)
    for (double x : ax.centres()) {
      wall(Boundary::y_lo, x, ay.lo());
      wall(Boundary::y_hi, x, ay.hi());
    }
  return s;
}

std::vector<double> mms_state(const AntiPlaneModel& m, const MmsField& exact, bool perturb) {
  const Axis &ax = m.x_axis(), &ay = m.y_axis();
  std::vector<double> y(m.size());
  for (int j = 0; j < m.ny(); ++j)
    for (int i = 0; i < m.nx(); ++i) {
      const double x = ax.centres()[i], yy = ay.centres()[j];
      const MmsExact E = exact(x, yy);
      double t = 0.0;
      if (perturb) {
        t = std::sin(2.0 * pi * (x - ax.lo()) / (ax.hi() - ax.lo()) + 0.3);
        if (!m.one_dimensional()) t *= std::cos(pi * (yy - ay.lo()) / (ay.hi() - ay.lo()) + 0.2);
      }
      const int c = m.cell(i, j);
      y[AntiPlaneModel::iw(c)] = E.w * (1.0 + 0.001 * t);
      y[AntiPlaneModel::iu(c)] = std::log(E.g) + 0.01 * t;
    }
  return y;
}

MmsLevel mms_level(const MmsProblem& p) {
  const AntiPlaneModel m(mms_spec(p));
  MmsLevel L;
  L.nx = m.nx();
  L.ny = m.ny();
  // the boundary cells of a cell-centred scheme carry an O(h) or O(1) truncation error in the
  // fluidity rows that does not spoil the global second order: interior cells only there
  auto interior = [&](int i, int j) {
    return i > 0 && i + 1 < m.nx() && (m.one_dimensional() || (j > 0 && j + 1 < m.ny()));
  };
  {
    const std::vector<double> y = mms_state(m, p.exact, false);
    std::vector<double> F(m.size());
    EXPECT_EQ(m.residual(0.0, y.data(), nullptr, F.data()), 0);
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i) {
        const int c = m.cell(i, j);
        L.res_w = std::max(L.res_w, std::abs(F[AntiPlaneModel::iw(c)]) / std::abs(p.V));
        if (interior(i, j)) L.res_g = std::max(L.res_g, std::abs(F[AntiPlaneModel::iu(c)]));
      }
  }
  const KinsolResult res = kinsol_solve(m, mms_state(m, p.exact, true), KinsolOptions{});
  L.converged = res.converged;
  L.newton = res.stats.newton_iters;
  L.seconds = res.stats.wall_seconds;
  const Fields f = m.fields(res.y.data());
  double wmax = 0.0, gmax = 0.0;
  for (int j = 0; j < m.ny(); ++j)
    for (int i = 0; i < m.nx(); ++i) {
      const int c = m.cell(i, j);
      const MmsExact E = p.exact(m.x_axis().centres()[i], m.y_axis().centres()[j]);
      wmax = std::max(wmax, std::abs(E.w));
      gmax = std::max(gmax, E.g);
      L.err_w = std::max(L.err_w, std::abs(f.w[c] - E.w));
      L.err_g = std::max(L.err_g, std::abs(f.g[c] - E.g));
    }
  L.err_w /= wmax;
  L.err_g /= gmax;
  return L;
}

double mms_order(const MmsLevel& coarse, const MmsLevel& fine, double e_coarse, double e_fine) {
  return std::log(e_coarse / e_fine) / std::log(static_cast<double>(fine.nx) / coarse.nx);
}

std::string mms_table(const std::string& title, const std::vector<MmsLevel>& levels) {
  std::string out = title + "\n     nx x ny   newton   err_w       p_w     err_g       p_g     res_w(exact) res_g(exact)  time(s)\n";
  char buf[256];
  for (std::size_t l = 0; l < levels.size(); ++l) {
    const MmsLevel& L = levels[l];
    if (l == 0) {
      std::snprintf(buf, sizeof buf, "  %4d x %-4d   %4ld    %.3e    -      %.3e    -      %.3e    %.3e     %.3f\n", L.nx,
                    L.ny, L.newton, L.err_w, L.err_g, L.res_w, L.res_g, L.seconds);
    } else {
      const MmsLevel& C = levels[l - 1];
      std::snprintf(buf, sizeof buf, "  %4d x %-4d   %4ld    %.3e  %5.2f    %.3e  %5.2f    %.3e    %.3e     %.3f\n", L.nx,
                    L.ny, L.newton, L.err_w, mms_order(C, L, C.err_w, L.err_w), L.err_g,
                    mms_order(C, L, C.err_g, L.err_g), L.res_w, L.res_g, L.seconds);
    }
    out += buf;
  }
  return out;
}

}  // namespace ngf::test
