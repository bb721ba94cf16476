#include "slmsim/scenarios/time_loop.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "slmsim/io/checkpoint.hpp"

namespace slmsim::scenarios {

void StateVisitor::check(std::uint64_t n, const char* what) {
  if (!r_) {
    w_->put<std::uint64_t>(n);
    return;
  }
  if (r_->get<std::uint64_t>() != n) throw Error(fmt::format("checkpoint: the number of {} differs", what));
}

bool interval_crossed(double t_prev, double t, double interval) {
  return interval > 0 && std::floor(t / interval + 1e-9) > std::floor(t_prev / interval + 1e-9);
}

namespace {

/// When rows and frames fall due: every N steps (fixed steps) or every T of simulated time.
struct Cadence {
  bool fixed;
  long long steps_per_row = 1, steps_per_frame = 0;
  double row_interval = 0.0, frame_interval = 0.0;

  Cadence(const io::OutputSettings& o, const Stepper& st) : fixed(st.fixed_steps()) {
    if (fixed) {
      steps_per_row = std::max(1LL, std::llround(o.series_interval / st.dt()));
      steps_per_frame = o.interval > 0 ? std::max(1LL, std::llround(o.interval / st.dt())) : 0;
    } else {
      row_interval = o.series_interval;
      frame_interval = o.interval;
    }
  }
  bool row(long long s, double t_prev, double t) const {
    return fixed ? s % steps_per_row == 0 : interval_crossed(t_prev, t, row_interval);
  }
  bool frame(long long s, double t_prev, double t) const {
    return fixed ? steps_per_frame > 0 && s % steps_per_frame == 0
                 : interval_crossed(t_prev, t, frame_interval);
  }
};

}  // namespace

io::Summary run_time_loop(const io::Scenario& sc, const RunOptions& opt, Stepper& st) {
  const std::string kind = st.kind();
  LoopOutputs out{io::PvdSeries(opt.out_dir, st.frame_basename(), sc.output.vtk_format),
                  io::CsvSeries(opt.out_dir / "series.csv", st.columns())};
  const auto write_frame = [&](double t) {
    if (!sc.output.vtu && !opt.on_frame) return;
    const Frame f = st.frame();
    if (opt.on_frame) opt.on_frame(t, f.points, f.fields);
    if (sc.output.vtu) out.frames.write_frame(t, f.points, f.fields);
  };
  // Checkpoints: the header (kind, scenario fingerprint, for fixed steps the step), then the
  // stepper's state in its visiting order.
  const std::uint64_t scenario_hash = scenario_fingerprint(sc, opt);
  const auto payload = [&](long long step) {
    BinaryWriter w;
    if (st.fixed_steps())
      put_checkpoint_header(w, kind, scenario_hash, step);
    else
      put_checkpoint_header(w, kind, scenario_hash);
    StateVisitor v(w, out);
    st.visit(v);
    return w.bytes();
  };
  if (opt.resume) {
    if (st.fixed_steps()) {
      ResumedCheckpoint ck(opt.out_dir, kind, scenario_hash);
      st.resume_at(ck.step);
      StateVisitor v(ck.in, out);
      st.visit(v);
    } else {
      const auto bytes = load_newest_checkpoint(opt.out_dir);
      BinaryReader r(bytes.data(), bytes.size(), "checkpoint");
      check_checkpoint_header(r, kind, scenario_hash, opt.out_dir);
      StateVisitor v(r, out);
      st.visit(v);
    }
    spdlog::info("{}", st.resumed_message());
  } else {
    st.start();
    write_frame(st.time());
    out.series.add_row(st.row(st.time()));
  }

  const Cadence cadence(sc.output, st);
  CheckpointClock checkpoints(sc.checkpoint, opt.stop_at_step);
  Progress progress(kind, st.end_time(), opt.progress && sc.output.progress);
  st.configure_progress(progress);
  const long long first_step = st.step();
  const auto loop_start = std::chrono::steady_clock::now();
  bool row_written = true, frame_written = true;
  while (!st.finished()) {
    const double t_prev = st.time();
    const long long s_prev = st.step();
    try {
      st.advance();
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::physics) throw;
      // The failure path: keep the evidence (a series row, diagnostic.vtu, a checkpoint of the
      // failing state or the summary of the failed run), then stop with status 3.
      const FailurePolicy policy = st.on_failure(e);
      out.series.add_row(st.row(policy.row_at_step_end ? static_cast<double>(s_prev + 1) * st.dt() : t_prev));
      out.series.flush();
      const auto diagnostic = opt.out_dir / "diagnostic.vtu";
      const Frame f = st.diagnostic_frame();
      io::write_file_atomic(diagnostic, io::vtu_points(f.points, f.fields));
      std::filesystem::path checkpoint;
      if (policy.checkpoint) checkpoint = io::write_checkpoint(opt.out_dir, s_prev + 1, payload(s_prev + 1));
      if (policy.summary) st.summary(out, s_prev, t_prev).write(opt.out_dir / "summary.json");
      const std::string message = st.failure_message(e, diagnostic, checkpoint);
      if (message.empty()) throw;
      throw Error(message, ErrorKind::physics);
    }
    const long long s = st.step();
    const double t = st.time();
    row_written = cadence.row(s, t_prev, t);
    if (row_written) out.series.add_row(st.row(t));
    frame_written = cadence.frame(s, t_prev, t);
    if (frame_written) {
      write_frame(t);
      out.series.flush();
    }
    if (st.after_outputs()) break;
    checkpoints.save_if_due(s, t, opt.out_dir, out.series, progress, [&] { return payload(s); });
    if (progress.due()) progress.update(t, s, st.progress_note());
    if (opt.poll && (s & 15) == 0) opt.poll();
  }
  const double t_end = st.fixed_steps() ? st.end_time() : st.time();
  progress.finish(t_end, st.step());
  out.loop_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
  out.first_step = first_step;

  // The last row and frame, unless the last step wrote them.
  const long long steps = st.step();
  const bool last_row = st.fixed_steps() ? steps % cadence.steps_per_row == 0 : row_written;
  const bool last_frame =
      st.fixed_steps() ? cadence.steps_per_frame > 0 && steps % cadence.steps_per_frame == 0 : frame_written;
  if (!last_row) out.series.add_row(st.row(t_end));
  out.series.flush();
  if (!last_frame) write_frame(t_end);
  io::Summary s = st.summary(out, steps, -1.0);
  s.write(opt.out_dir / "summary.json");
  return s;
}

}  // namespace slmsim::scenarios
