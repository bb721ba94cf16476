#include "slmsim/scenarios/checkpoint_clock.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "slmsim/core/error.hpp"
#include "slmsim/core/interrupt.hpp"
#include "slmsim/core/parallel.hpp"

namespace slmsim::scenarios {

void put_checkpoint_header(BinaryWriter& w, const std::string& kind, std::uint64_t fingerprint,
                           long long step) {
  put_checkpoint_header(w, kind, fingerprint);
  w.put<std::int64_t>(step);
}

ResumedCheckpoint::ResumedCheckpoint(const std::filesystem::path& dir, const std::string& kind,
                                     std::uint64_t fingerprint)
    : payload(load_newest_checkpoint(dir)), in(payload.data(), payload.size(), "checkpoint") {
  check_checkpoint_header(in, kind, fingerprint, dir);
  step = in.get<std::int64_t>();
}

std::string load_newest_checkpoint(const std::filesystem::path& dir) {
  const auto files = io::list_checkpoints(dir);
  if (files.empty())
    throw Error(fmt::format("{}: no checkpoint to resume from (checkpoint_*.bin)", dir.string()));
  for (const auto& f : files) {
    try {
      auto payload = io::read_checkpoint(f);
      spdlog::info("resuming from {}", f.string());
      return payload;
    } catch (const Error& e) {
      spdlog::warn("{}; trying the previous checkpoint", e.what());
    }
  }
  throw Error(
      fmt::format("{}: no valid checkpoint (all {} are corrupt or truncated)", dir.string(), files.size()));
}

CheckpointClock::CheckpointClock(const io::CheckpointSettings& settings, long long stop_at_step)
    : settings_(settings), stop_at_step_(stop_at_step), last_(std::chrono::steady_clock::now()) {}

CheckpointClock::Decision CheckpointClock::check(long long step) {
  Decision d;
  d.signal_number = settings_.on_signal ? interrupt_signal() : 0;
  d.stop = d.signal_number != 0 || step == stop_at_step_;
  const bool by_steps = settings_.every_steps > 0 && step % settings_.every_steps == 0;
  const bool by_wall = settings_.wall_interval > 0 && (step & 255) == 0 &&
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - last_).count() >=
                           settings_.wall_interval;
  d.write = d.stop || by_steps || by_wall;
  if (parallel::size() > 1) {
    // MPI: the clock and the signals are rank 0's, so every rank writes and stops at the same step.
    const std::int64_t packed = parallel::broadcast(static_cast<std::int64_t>(d.signal_number) * 4 +
                                                    (d.stop ? 2 : 0) + (d.write ? 1 : 0));
    d.signal_number = static_cast<int>(packed / 4);
    d.stop = (packed & 2) != 0;
    d.write = (packed & 1) != 0;
  }
  return d;
}

void CheckpointClock::written() { last_ = std::chrono::steady_clock::now(); }

namespace {
// The kind as the header holds it: under N > 1 MPI ranks "kind|ranks=N" (the state is the same, but
// the partition and so the last bits of a solve depend on N: a run resumes on its own rank count).
std::string header_kind(const std::string& kind, int ranks) {
  return ranks > 1 ? fmt::format("{}|ranks={}", kind, ranks) : kind;
}
}  // namespace

void put_checkpoint_header(BinaryWriter& w, const std::string& kind, std::uint64_t fingerprint) {
  w.put_string(header_kind(kind, parallel::size()));
  w.put(fingerprint);
}

void check_checkpoint_header(BinaryReader& r, const std::string& kind, std::uint64_t fingerprint,
                             const std::filesystem::path& dir) {
  const std::string written = r.get_string();
  if (written != header_kind(kind, parallel::size())) {
    int ranks = 1;
    const auto bar = written.find("|ranks=");
    if (bar != std::string::npos) ranks = std::atoi(written.c_str() + bar + 7);
    if (written.substr(0, bar) == kind)
      throw Error(fmt::format(
          "{}: the checkpoint was written by a run on {} MPI rank{}, this one has {}; a run resumes on "
          "its own rank count: {}slmsim resume {}",
          dir.string(), ranks, ranks == 1 ? "" : "s", parallel::size(),
          ranks > 1 ? fmt::format("mpirun -np {} ", ranks) : std::string(), dir.string()));
    throw Error(fmt::format("checkpoint: written by a different kind of run (expected {})", kind));
  }
  if (r.get<std::uint64_t>() != fingerprint)
    throw Error(
        fmt::format("{}: scenario.resolved.toml was changed after the checkpoint was written", dir.string()));
}

std::uint64_t scenario_fingerprint(const io::Scenario& sc, const RunOptions& opt) {
  if (!opt.resume) return fnv1a64(sc.resolved_toml.data(), sc.resolved_toml.size());
  std::ifstream in(opt.out_dir / "scenario.resolved.toml", std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  return fnv1a64(text.data(), text.size());
}

}  // namespace slmsim::scenarios
