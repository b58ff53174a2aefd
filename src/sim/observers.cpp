// The observers of the time loop (see include/ngf/sim/observers.hpp).
#include "ngf/sim/observers.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>

namespace ngf {

double steady_measure(const double* yp, long size, double t0) {
  double m = 0.0;
  for (long k = 1; k < size; k += 2) m = std::max(m, std::abs(yp[k]));
  return m * t0;
}

double max_log_g(const double* y, long size) {
  double m = -INFINITY;
  for (long k = 1; k < size; k += 2) m = std::max(m, y[k]);
  return m;
}

bool SteadyDetector::after_step(double t, const double*, const double* yp) {
  if (!fired_ && steady_measure(yp, size_, t0_) < ss_tol_) {
    fired_ = true;
    t_ = t;
  }
  return fired_;
}

bool ArrestGuard::after_step(double, const double* y, const double*) {
  if (max_log_g(y, size_) < level_) fired_ = true;
  return fired_;
}

void SeriesRecorder::at_output(double t, const double* y, const double* yp) {
  const auto v = loop_->scene.series_scalars(loop_->model, y);
  if (series_.empty())
    for (const auto& s : v) series_.push_back({s.name, s.unit, {}});
  for (std::size_t k = 0; k < v.size(); ++k) series_[k].values.push_back(v[k].value);
  times_.push_back(t);
  steady_.push_back(steady_measure(yp, loop_->model.size(), loop_->t0));
}

// the final state is always part of the series
void SeriesRecorder::end(double t, const double* y, const double* yp) {
  if (times_.empty() || times_.back() < t) at_output(t, y, yp);
}

void SeriesRecorder::write(ResultData& data) const {
  data.times = times_;
  for (const auto& s : series_) data.series_scalars.push_back(s);
  data.series_scalars.push_back({"steady_measure", "1", steady_});
}

void SnapshotRecorder::at_output(double t, const double* y, const double*) {
  const int n = loop_->model.cells();
  for (int c = 0; c < n; ++c) {
    w_.push_back(y[AntiPlaneModel::iw(c)]);
    g_.push_back(std::exp(y[AntiPlaneModel::iu(c)]));
  }
  last_t_ = t;
  any_ = true;
}

void SnapshotRecorder::end(double t, const double* y, const double* yp) {
  if (!any_ || last_t_ < t) at_output(t, y, yp);
}

void SnapshotRecorder::write(ResultData& data) const {
  data.series_fields.push_back({"w", loop_->scene.w_unit(), w_});
  data.series_fields.push_back({"g", "1/s", g_});
}

void ProgressReporter::begin(const TimeLoop& loop) {
  loop_ = &loop;
  start_ = last_ = std::chrono::steady_clock::now();
}

void ProgressReporter::print(double t, const double* yp, const char* tag) {
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  fmt::print(out_, "ngf: {} t = {:.4g} s ({:.1f} % of t_end), {} steps, steady measure {:.3g}, {:.1f} s\n", tag, t,
                  100.0 * t / loop_->t_end, steps_, steady_measure(yp, loop_->model.size(), loop_->t0), wall);
  std::fflush(out_);
}

bool ProgressReporter::after_step(double t, const double*, const double* yp) {
  ++steps_;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() >= interval_) {
    last_ = now;
    print(t, yp, "at");
  }
  return false;
}

void ProgressReporter::end(double t, const double*, const double* yp) { print(t, yp, "ended at"); }

}  // namespace ngf
