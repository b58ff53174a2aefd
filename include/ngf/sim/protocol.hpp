// The protocol of a transient run (docs/model.md section 9): the stages of the case's schedule,
// with the value of every drive and load key at each moment, and the model's loads moved with
// them. Without a schedule a run is one stage at the case's constant drive. The Simulation runs
// the stages one after another on one IDA session, stopping exactly at every stage boundary.
#pragma once
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ngf/config/config.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/model/dae_system.hpp"
#include "ngf/scenes/scene.hpp"

namespace ngf {

using DriveValues = std::map<std::string, double>;  // schedule key -> value

struct StagePlan {
  std::string name;
  double start = 0.0, end = 0.0;  // s
  bool until_steady = false;      // ends early once steady (the end is the cap)
  DriveValues from, to;           // every schedule key at the stage start (after its steps) and end
  bool ramps = false;             // some key changes during the stage
  bool drive_off = false;         // the drive (the first schedule key, not a tilt) is 0 throughout
};

class Protocol {
 public:
  // The stages of `c`; without a schedule one stage "run" over [0, solver.t_end], until steady
  // in mode transient-to-steady. With a schedule in that mode the last stage runs until steady.
  explicit Protocol(const CaseConfig& c);
  bool scheduled() const { return scheduled_; }
  const std::vector<StagePlan>& stages() const { return stages_; }
  const std::vector<std::string>& keys() const { return keys_; }
  double end() const { return stages_.back().end; }
  // The values of stage k at time tau after its start (clamped to the stage). A stage that ends
  // early (until steady) moves the later ones: a stage lasts its duration from its actual start.
  DriveValues values(std::size_t k, double tau) const;
  // The stage that contains t (the later one at a boundary; the last one at or after the end).
  std::size_t stage_at(double t) const;

 private:
  bool scheduled_ = false;
  std::vector<std::string> keys_;
  std::vector<StagePlan> stages_;
};

// The model's loads as the protocol moves them: the scene of the case at the values of a moment
// sets the loads on the model's grid (Scene::set_loads). Constant within a stage unless it ramps.
class ProtocolLoads {
 public:
  ProtocolLoads(const CaseConfig& c, const Protocol& p, AntiPlaneModel& model);
  // Stage k, started at `stage_start`, from now on; the loads of time t.
  void enter(std::size_t k, double stage_start, double t);
  // The loads of time t in the current stage (a no-op unless it ramps and t moved).
  void at(double t);
  std::size_t stage() const { return k_; }
  const DriveValues& values() const { return values_; }
  // The scene of the case at the current values (its diagnostics read the drive and load from it).
  const Scene& scene() const { return *scene_; }

 private:
  void apply(const DriveValues& v);
  CaseConfig base_;  // the case without its schedule
  const Protocol& p_;
  AntiPlaneModel& model_;
  ModelSpec spec_;  // the model's specification, its loads overwritten per moment
  std::size_t k_ = 0;
  double start_ = 0.0, t_ = NAN;
  DriveValues values_;
  std::unique_ptr<Scene> scene_;
};

// The model as IDA sees it under a protocol: the loads of the time of every residual and
// Jacobian evaluation (ramps), otherwise the model itself.
class ScheduledSystem final : public DaeSystem {
 public:
  ScheduledSystem(const AntiPlaneModel& m, ProtocolLoads& loads) : m_(m), loads_(loads) {}
  long size() const override { return m_.size(); }
  int lower_bandwidth() const override { return m_.lower_bandwidth(); }
  int upper_bandwidth() const override { return m_.upper_bandwidth(); }
  int residual(double t, const double* y, const double* yp, double* F) const override {
    loads_.at(t);
    return m_.residual(t, y, yp, F);
  }
  int jacobian(double t, double cj, const double* y, const double* yp, JacobianSink& J) const override {
    loads_.at(t);
    return m_.jacobian(t, cj, y, yp, J);
  }
  void sparsity(std::vector<long>& row_ptr, std::vector<long>& cols) const override { m_.sparsity(row_ptr, cols); }
  void differential_ids(double* id) const override { m_.differential_ids(id); }
  void derivative_coefficients(double* c) const override { m_.derivative_coefficients(c); }
  void unknown_scales(double* s) const override { m_.unknown_scales(s); }
  void residual_scales(double* s) const override { m_.residual_scales(s); }
  bool is_transient() const override { return m_.is_transient(); }

 private:
  const AntiPlaneModel& m_;
  ProtocolLoads& loads_;
};

}  // namespace ngf
