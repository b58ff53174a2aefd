// The unknown layout shared by the anti-plane models: per cell the velocity w (algebraic: the
// quasi-static momentum balance) and u = ln g (differential in the dynamic form), interleaved
// as (w_0, u_0, w_1, u_1, ...). The layout-only parts of DaeSystem live here once.
#pragma once
#include "ngf/model/dae_system.hpp"

namespace ngf {

class CellPairSystem : public DaeSystem {
 public:
  static long iw(int c) { return 2L * c; }      // index of w in cell c
  static long iu(int c) { return 2L * c + 1; }  // index of u = ln g in cell c

  long size() const override { return 2L * cell_count(); }
  void differential_ids(double* id) const override {
    const double d = is_transient() ? 1.0 : 0.0;
    for (int c = 0; c < cell_count(); ++c) {
      id[iw(c)] = 0.0;
      id[iu(c)] = d;
    }
  }
  // The fluidity rows hold t0 u' (the reduced form's pseudo-time included).
  void derivative_coefficients(double* k) const override {
    for (int c = 0; c < cell_count(); ++c) {
      k[iw(c)] = 0.0;
      k[iu(c)] = time_scale();
    }
  }
  // w relative to the velocity scale; ln g absolute (g relative).
  void unknown_scales(double* s) const override {
    for (int c = 0; c < cell_count(); ++c) {
      s[iw(c)] = velocity_scale();
      s[iu(c)] = 1.0;
    }
  }

 protected:
  virtual int cell_count() const = 0;
  virtual double velocity_scale() const = 0;
  virtual double time_scale() const = 0;  // t0 (s)
};

}  // namespace ngf
