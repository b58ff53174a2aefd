// Boundary conditions as data: one velocity and one fluidity condition per boundary face of a
// structured grid, grouped by side (docs/model.md).
#pragma once
#include <vector>

namespace ngf {

// Velocity boundary condition. `traction` is the shear traction the wall applies to the
// material in the +w direction (Pa); `free` is traction-free.
struct VelocityBC {
  enum Kind { velocity, traction, free } kind = velocity;
  double value = 0.0;  // wall velocity (w units) or traction (Pa)
};

// Fluidity boundary condition: zero flux, or a prescribed value (g = value, 1/s; 0 for a
// rough wall that stops fluidity).
struct FluidityBC {
  enum Kind { zero_flux, dirichlet } kind = zero_flux;
  double value = 0.0;
};

enum class Boundary { x_lo, x_hi, y_lo, y_hi };
inline constexpr Boundary all_boundaries[] = {Boundary::x_lo, Boundary::x_hi, Boundary::y_lo, Boundary::y_hi};

// Data per boundary face: x_lo/x_hi one entry per row of cells (ny; 1 on a 1D grid),
// y_lo/y_hi one per column (nx; empty on a 1D grid).
template <class T>
struct BoundaryData {
  std::vector<T> x_lo, x_hi, y_lo, y_hi;

  std::vector<T>& operator[](Boundary b) {
    return const_cast<std::vector<T>&>(static_cast<const BoundaryData&>(*this)[b]);
  }
  const std::vector<T>& operator[](Boundary b) const {
    switch (b) {
      case Boundary::x_lo: return x_lo;
      case Boundary::x_hi: return x_hi;
      case Boundary::y_lo: return y_lo;
      case Boundary::y_hi: return y_hi;
    }
    return x_lo;
  }
};

}  // namespace ngf
