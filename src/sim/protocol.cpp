// The protocol of a transient run (see include/ngf/sim/protocol.hpp).
#include "ngf/sim/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ngf {

Protocol::Protocol(const CaseConfig& c) {
  keys_ = schedule_keys(c);
  DriveValues now;
  for (const auto& k : keys_) now[k] = schedule_value(c, k);
  const auto stages = schedule_stages(c);
  scheduled_ = !stages.empty();
  if (!scheduled_) {
    StagePlan s;
    s.name = "run";
    s.end = c.solver.t_end;
    s.until_steady = c.mode == Mode::transient_to_steady;
    s.from = s.to = now;
    stages_.push_back(s);
    return;
  }
  double t = 0.0;
  for (const auto& st : stages) {
    StagePlan s;
    s.name = st.name;
    s.start = t;
    s.end = t + st.duration;
    s.until_steady = st.until_steady;
    s.from = s.to = now;
    for (const auto& set : st.settings) {
      if (set.ramp) s.to[set.key] = set.value;
      else s.from[set.key] = s.to[set.key] = set.value;
    }
    s.ramps = s.from != s.to;
    const std::string& drive = keys_.front();
    s.drive_off = drive != "geometry.theta_deg" && s.from.at(drive) == 0.0 && s.to.at(drive) == 0.0;
    now = s.to;
    t = s.end;
    stages_.push_back(std::move(s));
  }
  // the end of the schedule is solver.t_end exactly (resolved so), not a sum one rounding away
  stages_.back().end = std::max(stages_.back().start, c.solver.t_end);
  if (c.mode == Mode::transient_to_steady) stages_.back().until_steady = true;
}

DriveValues Protocol::values(std::size_t k, double tau) const {
  const StagePlan& s = stages_.at(k);
  if (!s.ramps) return s.from;
  const double d = s.end - s.start;
  const double f = d > 0.0 ? std::clamp(tau / d, 0.0, 1.0) : 1.0;
  DriveValues v = s.from;
  for (auto& [key, value] : v) value = s.from.at(key) + f * (s.to.at(key) - s.from.at(key));
  return v;
}

std::size_t Protocol::stage_at(double t) const {
  for (std::size_t k = 0; k < stages_.size(); ++k)
    if (t < stages_[k].end) return k;
  return stages_.size() - 1;
}

ProtocolLoads::ProtocolLoads(const CaseConfig& c, const Protocol& p, AntiPlaneModel& model)
    : base_(c), p_(p), model_(model), spec_(model.spec()) {
  base_.schedule = {};
  enter(0, 0.0, 0.0);
}

void ProtocolLoads::apply(const DriveValues& v) {
  if (scene_ && v == values_) return;
  values_ = v;
  scene_ = Scene::create(with_schedule_values(base_, v));
  scene_->set_loads(spec_);
  model_.set_loads(spec_);
}

void ProtocolLoads::enter(std::size_t k, double stage_start, double t) {
  k_ = k;
  start_ = stage_start;
  t_ = t;
  apply(p_.values(k, t - start_));
}

void ProtocolLoads::at(double t) {
  if (!p_.stages()[k_].ramps || t == t_) return;
  t_ = t;
  apply(p_.values(k_, t - start_));
}

}  // namespace ngf
