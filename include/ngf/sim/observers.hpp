// Observers of the time loop, attached to a Simulation in the manner of Oceananigans' callbacks:
// each is told about every internal IDA step (and may stop the run), every output time and the
// end, and writes what it recorded into the result. The steady-state detector, the arrest guard,
// the time-series and snapshot recorders and the progress reporter are the ones a run uses.
#pragma once
#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <string>
#include <vector>

#include "ngf/io/hdf5_writer.hpp"
#include "ngf/model/antiplane_model.hpp"
#include "ngf/scenes/scene.hpp"

namespace ngf {

// What a recorded entry of a transient is (the /series/entry values of docs/output.md).
enum class Entry { requested = 0, stage_start = 1, stage_end = 2, stop = 3 };

// What an observer sees of the run it observes. The loop keeps the fields after `t_end` current:
// at every call, they describe the moment the call is about.
struct TimeLoop {
  const AntiPlaneModel& model;
  const Scene* scene = nullptr;  // the scene at the current drive values (a schedule's scene of the moment)
  double t0 = 1.0;               // fluidity time scale (s)
  double t_end = 1.0;            // (s)
  bool scheduled = false;        // the case has a schedule
  std::size_t stage = 0, stages = 1;
  std::string stage_name;
  Entry entry = Entry::requested;       // of the entry being recorded (at_output)
  double travel = 0.0;                  // rotation (rad) or displacement (m) of the driving wall so far
  std::map<std::string, double> drive;  // the schedule keys' values at the moment
};

class Observer {
 public:
  virtual ~Observer() = default;
  virtual void begin(const TimeLoop&) {}
  // After every internal step; true stops the integration there.
  virtual bool after_step(double /*t*/, const double* /*y*/, const double* /*yp*/) { return false; }
  // At every output time (the interpolated state).
  virtual void at_output(double /*t*/, const double* /*y*/, const double* /*yp*/) {}
  // Once, with the state the integration ended at.
  virtual void end(double /*t*/, const double* /*y*/, const double* /*yp*/) {}
  // What the observer recorded, into the result file.
  virtual void write(ResultData& /*data*/) const {}
};

// max over cells of |t0 dg/dt| / g = |t0 du/dt|: a relative rate, the steady-state measure.
double steady_measure(const double* yp, long size, double t0);
// Largest ln g of an interleaved (w, ln g) state.
double max_log_g(const double* y, long size);

// Stops the run when the steady measure falls below `ss_tol`.
class SteadyDetector final : public Observer {
 public:
  explicit SteadyDetector(double ss_tol) : ss_tol_(ss_tol) {}
  void begin(const TimeLoop& loop) override { size_ = loop.model.size(), t0_ = loop.t0; }
  bool after_step(double t, const double* y, const double* yp) override;
  bool fired() const { return fired_; }
  double time() const { return t_; }

 private:
  double ss_tol_, t0_ = 1.0, t_ = 0.0;
  long size_ = 0;
  bool fired_ = false;
};

// Stops the run when max ln g falls below `arrest_log_g` (the flow collapsed towards g = 0).
class ArrestGuard final : public Observer {
 public:
  explicit ArrestGuard(double arrest_log_g) : level_(arrest_log_g) {}
  void begin(const TimeLoop& loop) override { size_ = loop.model.size(); }
  bool after_step(double t, const double* y, const double* yp) override;
  bool fired() const { return fired_; }

 private:
  double level_;
  long size_ = 0;
  bool fired_ = false;
};

// The scene's scalars (and the steady measure) at every output time, and at the end if later.
class SeriesRecorder final : public Observer {
 public:
  void begin(const TimeLoop& loop) override { loop_ = &loop; }
  void at_output(double t, const double* y, const double* yp) override;
  void end(double t, const double* y, const double* yp) override;
  void write(ResultData& data) const override;
  const std::vector<double>& times() const { return times_; }

 private:
  const TimeLoop* loop_ = nullptr;
  std::vector<double> times_;
  std::vector<ResultData::Field> series_;
  std::vector<double> steady_;
  // stage, entry kind and travel of every entry; the drive values (a scheduled run)
  std::vector<double> stage_, entry_, travel_;
  std::vector<ResultData::Field> drive_;
};

// Field snapshots (w and g) at every output time, and at the end if later.
class SnapshotRecorder final : public Observer {
 public:
  void begin(const TimeLoop& loop) override { loop_ = &loop; }
  void at_output(double t, const double* y, const double* yp) override;
  void end(double t, const double* y, const double* yp) override;
  void write(ResultData& data) const override;

 private:
  const TimeLoop* loop_ = nullptr;
  double last_t_ = -1.0;
  bool any_ = false;
  std::vector<double> w_, g_;
};

// One line of progress on a stream: silent for the first `delay_s` of wall time (a short run
// prints nothing); then on a terminal one live line rewritten every `interval_s`, elsewhere (a
// log, CI) a plain line every `plain_interval_s`; the final line always once anything was shown.
class ProgressLine {
 public:
  explicit ProgressLine(std::FILE* out = stderr, double interval_s = 0.2, double delay_s = 1.0,
                        double plain_interval_s = 10.0);
  void restart();
  double elapsed() const;
  // Whether a line is due now (call show then).
  bool due() const;
  void show(const std::string& text, bool final = false);

 private:
  std::FILE* out_;
  double interval_, delay_, plain_interval_;
  bool live_ = false, printed_ = false, open_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

// The progress of a transient on a stream: stage, simulated time over the end time, IDA steps,
// the steady measure, elapsed and estimated remaining wall time. Silent for the first
// `delay_s` of wall time (a short run prints nothing); then on a terminal one live line
// rewritten every `interval_s`, elsewhere (a log, CI) a plain line every `plain_interval_s`, and
// a last line at the end.
class ProgressReporter final : public Observer {
 public:
  explicit ProgressReporter(std::FILE* out = stderr, double interval_s = 0.2, double delay_s = 1.0,
                            double plain_interval_s = 10.0);
  void begin(const TimeLoop& loop) override;
  bool after_step(double t, const double* y, const double* yp) override;
  void end(double t, const double* y, const double* yp) override;

 private:
  void print(double t, const double* yp, bool final);
  ProgressLine line_;
  const TimeLoop* loop_ = nullptr;
  long steps_ = 0;
};

}  // namespace ngf
