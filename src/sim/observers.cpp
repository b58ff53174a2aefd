// The observers of the time loop (see include/ngf/sim/observers.hpp).
#include "ngf/sim/observers.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <unistd.h>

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
  const auto v = loop_->scene->series_scalars(loop_->model, y);
  if (series_.empty())
    for (const auto& s : v) series_.push_back({s.name, s.unit, {}});
  for (std::size_t k = 0; k < v.size(); ++k) series_[k].values.push_back(v[k].value);
  times_.push_back(t);
  steady_.push_back(steady_measure(yp, loop_->model.size(), loop_->t0));
  stage_.push_back(static_cast<double>(loop_->stage));
  entry_.push_back(static_cast<double>(loop_->entry));
  travel_.push_back(loop_->travel);
  if (loop_->scheduled) {
    if (drive_.empty())
      for (const auto& [key, value] : loop_->drive) {
        std::string name = key;
        std::replace(name.begin(), name.end(), '.', '_');
        drive_.push_back({name, "", {}});
      }
    std::size_t k = 0;
    for (const auto& [key, value] : loop_->drive) drive_[k++].values.push_back(value);
  }
}

// the final state is always part of the series
void SeriesRecorder::end(double t, const double* y, const double* yp) {
  if (times_.empty() || times_.back() < t) at_output(t, y, yp);
}

namespace {
// The unit of a schedule key's series (drive_omega0, pressure_P_top, ...).
std::string drive_unit(const std::string& name, const std::string& w_unit) {
  if (name == "pressure_P_top" || name == "drive_wall_stress") return "Pa";
  if (name == "drive_inner_torque") return "N m/m";
  if (name == "geometry_theta_deg") return "deg";
  return w_unit;
}
}  // namespace

void SeriesRecorder::write(ResultData& data) const {
  data.times = times_;
  for (const auto& s : series_) data.series_scalars.push_back(s);
  data.series_scalars.push_back({"steady_measure", "1", steady_});
  data.series_scalars.push_back({"stage", "1", stage_});
  data.series_scalars.push_back({"entry", "1", entry_});
  const std::string w_unit = loop_ ? loop_->scene->w_unit() : "";
  // the travel of the driving wall: its speed integrated in time (rad/s -> rad, m/s -> m)
  data.series_scalars.push_back({"wall_travel", w_unit == "rad/s" ? "rad" : "m", travel_});
  for (auto d : drive_) {
    d.unit = drive_unit(d.name, w_unit);
    data.series_scalars.push_back(std::move(d));
  }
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
  data.series_fields.push_back({"w", loop_->scene->w_unit(), w_});
  data.series_fields.push_back({"g", "1/s", g_});
}

ProgressLine::ProgressLine(std::FILE* out, double interval_s, double delay_s, double plain_interval_s)
    : out_(out), interval_(interval_s), delay_(delay_s), plain_interval_(plain_interval_s) {
  live_ = out_ && isatty(fileno(out_));
  restart();
}

void ProgressLine::restart() { start_ = last_ = std::chrono::steady_clock::now(); }

double ProgressLine::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

bool ProgressLine::due() const {
  if (!out_) return false;
  const auto now = std::chrono::steady_clock::now();
  const double since_last = std::chrono::duration<double>(now - last_).count();
  return elapsed() >= delay_ && (!printed_ || since_last >= (live_ ? interval_ : plain_interval_));
}

void ProgressLine::show(const std::string& text, bool final) {
  if (!out_ || (final && !printed_ && elapsed() < delay_)) return;
  last_ = std::chrono::steady_clock::now();
  if (live_) {
    fmt::print(out_, "\r\033[K{}{}", text, final ? "\n" : "");
    open_ = !final;
  } else {
    fmt::print(out_, "{}\n", text);
  }
  std::fflush(out_);
  printed_ = true;
}

ProgressReporter::ProgressReporter(std::FILE* out, double interval_s, double delay_s, double plain_interval_s)
    : line_(out, interval_s, delay_s, plain_interval_s) {}

void ProgressReporter::begin(const TimeLoop& loop) {
  loop_ = &loop;
  line_.restart();
}

void ProgressReporter::print(double t, const double* yp, bool final) {
  const double wall = line_.elapsed();
  const double frac = loop_->t_end > 0.0 ? std::clamp(t / loop_->t_end, 0.0, 1.0) : 1.0;
  // (simulated time is no clock of the work: a start-up spends most steps early; an estimate)
  const std::string eta = final || !(frac > 0.0) ? "" : fmt::format(", ~{:.0f} s left", wall * (1.0 - frac) / frac);
  const std::string stage = loop_->stages > 1 ? fmt::format("stage {}/{} '{}', ", loop_->stage + 1, loop_->stages,
                                                            loop_->stage_name)
                                              : "";
  line_.show(fmt::format("ngf: {}{}t = {:.4g} / {:.4g} s ({:.1f} %), {} IDA steps, steady measure {:.2e}, {:.1f} s{}",
                         final ? "ended: " : "", stage, t, loop_->t_end, 100.0 * frac, steps_,
                         steady_measure(yp, loop_->model.size(), loop_->t0), wall, eta),
             final);
}

bool ProgressReporter::after_step(double t, const double*, const double* yp) {
  ++steps_;
  if (line_.due()) print(t, yp, false);
  return false;
}

void ProgressReporter::end(double t, const double*, const double* yp) { print(t, yp, true); }

}  // namespace ngf
