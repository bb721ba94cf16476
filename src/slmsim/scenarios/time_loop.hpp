#pragma once
// The one time loop of every time-stepping scenario kind (the pattern of CabanaPD's Solver::run):
// it owns the output cadence (series.csv rows, VTU frames and their PVD), checkpoints (written and
// restored through the stepper's one state-visiting function), the progress line and the failure
// path (a last series row, diagnostic.vtu, a checkpoint or a failed summary, then the error). A
// kind supplies a Stepper: one step, a series row, a frame, its summary and visit().
// docs/architecture.md ("One time loop"), docs/extending.md ("Adding a scenario kind").
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/core/progress.hpp"
#include "slmsim/io/output.hpp"
#include "slmsim/io/summary.hpp"
#include "slmsim/scenarios/runner.hpp"

namespace slmsim::scenarios {

/// The loop-owned outputs a stepper's summary and checkpoint refer to.
struct LoopOutputs {
  io::PvdSeries frames;
  io::CsvSeries series;
  // Set after the last step (0 on the failure path): the loop's wall seconds and the step this
  // process started at.
  double loop_seconds = 0.0;
  long long first_step = 0;
};

/// Visits the state a checkpoint carries: the same calls write it (checkpoint) and read it back
/// (resume), so a field listed once is both saved and restored.
class StateVisitor {
 public:
  StateVisitor(BinaryWriter& w, LoopOutputs& outputs) : w_(&w), outputs_(&outputs) {}
  StateVisitor(BinaryReader& r, LoopOutputs& outputs) : r_(&r), outputs_(&outputs) {}
  bool reading() const { return r_ != nullptr; }

  /// Trivially copyable values, in the order given (`v(a, b, c)` is `v(a); v(b); v(c);`).
  template <class... T>
  void operator()(T&... x) {
    (value(x), ...);
  }
  /// A vector; on reading, a size other than `expected` (if given) is a corrupt checkpoint.
  template <class T>
  void vector(std::vector<T>& v, std::size_t expected = static_cast<std::size_t>(-1)) {
    if (!r_) {
      w_->put_vector(v);
      return;
    }
    v = r_->get_vector<T>();
    if (expected != static_cast<std::size_t>(-1) && v.size() != expected)
      throw Error("checkpoint: truncated or corrupt data");
  }
  /// An object with serialize(BinaryWriter&) const and restore(BinaryReader&).
  template <class T>
  void object(T& x) {
    if (r_)
      x.restore(*r_);
    else
      x.serialize(*w_);
  }
  /// A count fixed by the scenario (written, and checked on reading).
  void check(std::uint64_t n, const char* what);
  /// State with its own write and read functions.
  void custom(const std::function<void(BinaryWriter&)>& write,
              const std::function<void(BinaryReader&)>& read) {
    if (r_)
      read(*r_);
    else
      write(*w_);
  }
  /// The loop's frames and series (every stepper calls this once, where its layout has them).
  void outputs() {
    object(outputs_->frames);
    object(outputs_->series);
  }

 private:
  template <class T>
  void value(T& x) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (r_)
      x = r_->get<T>();
    else
      w_->put(x);
  }

  BinaryWriter* w_ = nullptr;
  BinaryReader* r_ = nullptr;
  LoopOutputs* outputs_;
};

/// A frame: point positions and their fields (VTU frames and diagnostic.vtu), both views of the
/// state (a position vector, getters), written straight from it: no second copy of the state.
struct Frame {
  io::PointView points;
  std::vector<io::Field> fields;

  /// A field of one value per point: `get(p)` of the state's point p, for each point of the view.
  void scalar(std::string name, std::function<double(std::size_t)> get, bool integer = false) {
    fields.push_back({std::move(name), 1, integer, {}, [pts = points, get = std::move(get)](std::size_t k) {
                        return get(pts.point(k));
                      }});
  }
  /// A field of one value per point held in a vector of the state (indexed by point).
  void values(std::string name, const std::vector<double>& v, bool integer = false) {
    scalar(
        std::move(name), [&v](std::size_t p) { return v[p]; }, integer);
  }
  /// A 3-component field: `get(p)` of the state's point p.
  void vector(std::string name, std::function<Vec3(std::size_t)> get) {
    fields.push_back({std::move(name), 3, false, {}, [pts = points, get = std::move(get)](std::size_t k) {
                        return get(pts.point(k / 3))[static_cast<int>(k % 3)];
                      }});
  }
};

/// What the loop writes when a step fails with a physics error (ErrorKind::physics).
struct FailurePolicy {
  bool row_at_step_end = false;  // the last series row at the end of the failing step (else its start)
  bool checkpoint = false;       // a checkpoint of the failing state (at the step after)
  bool summary = false;          // summary.json of the failed run (summary(steps, t) with t ≥ 0)
};

/// One kind's part of the loop.
class Stepper {
 public:
  /// A stepper of `scenario` (its kind is the checkpoint kind and the progress label) run with
  /// `options`; `frame_basename`: the VTU frames' basename ("points" / "particles"). The stepper
  /// keeps both references (sc_, opt_): they outlive the run.
  Stepper(const io::Scenario& scenario, const RunOptions& options, std::string frame_basename)
      : sc_(scenario), opt_(options), frame_basename_(std::move(frame_basename)) {}
  virtual ~Stepper() = default;
  const std::string& kind() const { return sc_.kind; }
  const std::string& frame_basename() const { return frame_basename_; }
  virtual std::vector<std::string> columns() const = 0;

  /// Steps done and the simulated time now.
  virtual long long step() const = 0;
  virtual double time() const = 0;
  /// Whether the run is over (time.end reached, or the kind's own criterion).
  virtual bool finished() const = 0;
  /// Fixed-step kinds (the default): the checkpoint header holds the step, rows and frames fall due
  /// every N steps. Otherwise the step is part of the visited state and rows and frames fall due
  /// by simulated time (the step may change).
  virtual bool fixed_steps() const { return true; }
  /// Fixed steps: the step a resumed run goes on from (read from the checkpoint header).
  virtual void resume_at(long long /*step*/) {}
  /// time.end (the progress line's end); for fixed steps also the time of the last row and frame
  /// (otherwise they are at time()).
  virtual double end_time() const = 0;
  virtual double dt() const = 0;

  /// Before the first step of a fresh run (after which frame 0 and row 0 are written).
  virtual void start() {}
  /// One step; a physics Error stops the run through the failure path.
  virtual void advance() = 0;
  /// After a step's row and frame, before its checkpoint: true ends the run now (no checkpoint).
  virtual bool after_outputs() { return false; }
  /// The progress line of the run (e.g. its ETA label).
  virtual void configure_progress(Progress& /*progress*/) {}

  virtual std::vector<double> row(double t) = 0;
  virtual Frame frame() = 0;
  virtual Frame diagnostic_frame() { return frame(); }
  virtual void visit(StateVisitor& v) = 0;
  virtual std::string resumed_message() const = 0;
  /// The progress line's note (called only when the line is printed).
  virtual std::string progress_note() = 0;
  /// Called first on a physics error of advance(): what the failure path writes.
  virtual FailurePolicy on_failure(const Error& /*e*/) { return {}; }
  /// The error thrown after the failure path's files are written; empty: the original error.
  virtual std::string failure_message(const Error& /*e*/, const std::filesystem::path& /*diagnostic*/,
                                      const std::filesystem::path& /*checkpoint*/) {
    return {};
  }
  /// After the loop: the final files of the kind (e.g. particles.csv) and the summary; with
  /// failure_time ≥ 0 for a failed run. The loop writes it to summary.json.
  virtual io::Summary summary(const LoopOutputs& outputs, long long steps_done, double failure_time) = 0;

 protected:
  const io::Scenario& sc_;
  const RunOptions& opt_;

 private:
  std::string frame_basename_;
};

/// The clock of a fixed-step kind: steps = llround(end / dt), t = step · dt, the step a resumed run
/// goes on from. `end_at_last_step`: the last row and frame at steps · dt instead of time.end.
class FixedStepper : public Stepper {
 public:
  FixedStepper(const io::Scenario& scenario, const RunOptions& options, std::string frame_basename, double dt,
               double end_time, bool end_at_last_step = false)
      : Stepper(scenario, options, std::move(frame_basename)),
        dt_(dt),
        steps_(std::llround(end_time / dt)),
        end_time_(end_at_last_step ? static_cast<double>(steps_) * dt : end_time) {}
  long long step() const final { return step_; }
  double time() const final { return static_cast<double>(step_) * dt_; }
  bool finished() const final { return step_ >= steps_; }
  void resume_at(long long step) final { step_ = step; }
  double end_time() const final { return end_time_; }
  double dt() const final { return dt_; }

 protected:
  double dt_;
  long long steps_, step_ = 0;
  double end_time_;
};

/// Runs the stepper to its end: resume or first frame/row, steps with rows, frames, checkpoints,
/// progress, the failure path, the last row and frame, summary.json (written last).
io::Summary run_time_loop(const io::Scenario& sc, const RunOptions& opt, Stepper& stepper);

/// One step of dt with step halving: `attempt(dt, depth)`; a physics error of it splits the step in
/// two halves (recursively, up to max_halvings deep; `on_split(e, dt)` is called first); when the
/// smallest substep fails, `on_exhausted(e, dt)` may change something and return true to repeat it,
/// else the error is rethrown. A `Final` error (a partly updated state) is never retried.
template <class Final, class Attempt, class OnSplit, class OnExhausted>
void step_with_halving(double dt, int depth, int max_halvings, Attempt&& attempt, OnSplit&& on_split,
                       OnExhausted&& on_exhausted) {
  for (;;) {
    try {
      attempt(dt, depth);
      return;
    } catch (const Final&) {
      throw;
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::physics) throw;
      if (depth < max_halvings) {
        on_split(e, dt);
        for (int half = 0; half < 2; ++half)
          step_with_halving<Final>(0.5 * dt, depth + 1, max_halvings, attempt, on_split, on_exhausted);
        return;
      }
      if (!on_exhausted(e, dt)) throw;
    }
  }
}

/// Whether a multiple of `interval` (> 0) lies in (t_prev, t] (to a relative 1e-9).
bool interval_crossed(double t_prev, double t, double interval);

/// The runner of a kind: builds its stepper and runs the loop.
template <class KindStepper>
io::Summary run_stepper(const io::Scenario& sc, const RunOptions& opt) {
  KindStepper stepper(sc, opt);
  return run_time_loop(sc, opt, stepper);
}

}  // namespace slmsim::scenarios
