// PLANNED PUBLIC API of the unified model (issue 9). Implemented in
//   include/ngf/discretization/boundary.hpp   (VelocityBC, FluidityBC, BoundaryData, Boundary)
//   include/ngf/discretization/face_grid.hpp  (faces with geometry, cell volumes, operators)
//   include/ngf/discretization/interpolation.hpp (interpolate, bilinear, prolong)
//   include/ngf/model/antiplane_model.hpp     (ModelSpec, Fields, AntiPlaneModel)
// `enum class Form { dynamic, reduced }` moves to include/ngf/physics/rheology.hpp.
// This file is a design note and is deleted once the headers exist.

namespace ngf {

// ---- discretization/boundary.hpp ----
struct VelocityBC {
  enum Kind { velocity, traction, free } kind = velocity;
  double value = 0.0;  // wall velocity (w units) or traction the wall applies in +w (Pa)
};
struct FluidityBC {
  enum Kind { zero_flux, dirichlet } kind = zero_flux;
  double value = 0.0;  // 1/s
};
enum class Boundary { x_lo, x_hi, y_lo, y_hi };
// Data per boundary face: x_lo/x_hi one entry per row of cells (ny; 1 for a 1D grid),
// y_lo/y_hi one per column (nx; empty for a 1D grid).
template <class T>
struct BoundaryData {
  std::vector<T> x_lo, x_hi, y_lo, y_hi;
  std::vector<T>& operator[](Boundary b);
  const std::vector<T>& operator[](Boundary b) const;
};

// ---- model/antiplane_model.hpp ----
struct ModelSpec {
  Geometry geometry = Geometry::planar;
  AxisSpec x_axis;                  // y (planar) or r (axisymmetric)
  std::optional<AxisSpec> y_axis;   // none: one column of cells along x (a 1D scene); z for the split-bottom cell
  Material material;
  Form form = Form::dynamic;
  std::vector<double> P;            // per cell (index i + nx j), unfloored (Pa)
  double P_min = 0.0;               // floor in I only (Pa)
  std::vector<double> body_force;   // per cell, momentum source per plain volume; empty = none
  std::vector<double> g_source;     // per cell, extra source in t0 dg/dt (1/s); tests only
  BoundaryData<VelocityBC> w_bc;
  BoundaryData<FluidityBC> g_bc;
  double mu_eps = 1e-9;
  double w_scale = 1.0;
};

struct Fields {
  std::vector<double> w, g, mu, gdot, I, xi, g_loc;  // per cell
};

class AntiPlaneModel final : public CellPairSystem {
 public:
  explicit AntiPlaneModel(ModelSpec spec);   // validates sizes, P > 0, a velocity BC somewhere, r > 0
  AntiPlaneModel(const AntiPlaneModel&) = delete;

  // DaeSystem: band (lower = upper = 3) on a 1D grid, sparse with a fixed pattern in 2D.
  int lower_bandwidth() const override;
  int upper_bandwidth() const override;
  void sparsity(std::vector<long>& row_ptr, std::vector<long>& cols) const override;
  int residual(double t, const double* y, const double* yp, double* F) const override;
  int jacobian(double t, double cj, const double* y, const double* yp, JacobianSink& J) const override;
  void residual_scales(double* s) const override;
  bool is_transient() const override;

  bool one_dimensional() const;     // no y axis
  int nx() const;
  int ny() const;                   // 1 on a 1D grid
  int cells() const;
  int cell(int i, int j) const;     // i + nx j
  const Axis& x_axis() const;
  const Axis& y_axis() const;       // 1D: a single cell [0, 1] (unit depth), no faces along y
  const ModelSpec& spec() const;
  double P_rate(int c) const;       // max(P, P_min)

  Fields fields(const double* y) const;
  // Momentum flux Phi through every boundary face, oriented along +x or +y: (axisymmetric) the
  // torque through the face is 2 pi Phi; (planar) the force per unit length (1D: per unit area).
  BoundaryData<double> boundary_fluxes(const double* y) const;
  // Shear stress on a boundary face: Phi over its traction factor (r_f^2 dy or the face length) (Pa).
  double boundary_shear_stress(const double* y, Boundary b, int k) const;
  // Overwrites the velocities of y with the solution of the momentum balance for the fluidity of y
  // (linear in w): a consistent state, mu = tau/P everywhere. 1D: one tridiagonal solve.
  void solve_momentum(double* y) const;
};

// ---- discretization/interpolation.hpp ----
double interpolate(const std::vector<double>& centres, const std::vector<double>& f, double x, bool extrapolate = false);
double bilinear(const std::vector<double>& xc, const std::vector<double>& yc, const std::vector<double>& f,
                double x, double y, bool extrapolate = false);
// A state of `coarse` carried to the cells of `fine` (w and ln g (bi)linearly, extrapolated at walls).
std::vector<double> prolong(const AntiPlaneModel& coarse, const std::vector<double>& y, const AntiPlaneModel& fine);
// ^ lives in model/ (it needs the model); interpolate/bilinear in discretization/.

}  // namespace ngf
