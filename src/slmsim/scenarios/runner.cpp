#include "slmsim/scenarios/runner.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <omp.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/core/interrupt.hpp"
#include "slmsim/io/checkpoint.hpp"
#include "slmsim/io/output.hpp"
#include "slmsim/version.hpp"

extern char** environ;

namespace slmsim::scenarios {

io::Summary run(const io::Scenario& scenario, const RunOptions& options) {
  if (options.threads > 0) omp_set_num_threads(options.threads);
  io::prepare_output_directory(options.out_dir);
  if (!options.resume) {
    io::remove_previous_outputs(options.out_dir);
    io::write_file_atomic(options.out_dir / "scenario.resolved.toml", scenario.resolved_toml);
  } else {
    std::error_code ec;
    std::filesystem::remove(options.out_dir / "summary.json", ec);
  }
  if (scenario.kind == "powder_bed") return run_powder_bed(scenario, options);
  if (scenario.kind == "absorptivity") return run_absorptivity(scenario, options);
  if (scenario.kind == "laser_dem") return run_laser_dem(scenario, options);
  if (scenario.kind == "otm_thermal") return run_otm_thermal(scenario, options);
  throw Error("scenario kind '" + scenario.kind + "' has no runner");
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
  return d;
}

void CheckpointClock::written() { last_ = std::chrono::steady_clock::now(); }

std::uint64_t scenario_fingerprint(const io::Scenario& sc, const RunOptions& opt) {
  if (!opt.resume) return fnv1a64(sc.resolved_toml.data(), sc.resolved_toml.size());
  std::ifstream in(opt.out_dir / "scenario.resolved.toml", std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  return fnv1a64(text.data(), text.size());
}

void describe_run(io::Summary& s, const io::Scenario& scenario, const RunOptions& options) {
  s.set("slmsim.version", version_string);
  s.set("slmsim.git_revision", git_revision);
  s.set("scenario.file", scenario.file);
  s.set("scenario.kind", scenario.kind);
  s.set("scenario.title", scenario.title);
  s.set("scenario.seed", static_cast<std::int64_t>(scenario.seed));
  s.set("run.threads", omp_get_max_threads());
  if (!options.command_line.empty()) s.set("run.command_line", options.command_line);
}

bool run_plot_tool(const std::string& script_name, const std::filesystem::path& csv,
                   const std::filesystem::path& png, const std::string& title) {
  const std::filesystem::path script = std::filesystem::path(SLMSIM_SOURCE_DIR) / "tools" / script_name;
  if (!std::filesystem::exists(script)) {
    spdlog::warn("plot skipped: {} not found", script.string());
    return false;
  }
  // Debian's matplotlib lives with /usr/bin/python3; no shell is involved (no quoting issues).
  const std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::vector<std::string> args{python, script.string(), csv.string(), png.string(), "--title", title};
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  int status = -1;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc == 0) waitpid(pid, &status, 0);
  if (rc != 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    spdlog::warn("plot skipped: {} failed (is python3-matplotlib installed?)", script.string());
    return false;
  }
  return true;
}

bool plot_series(const std::filesystem::path& csv, const std::filesystem::path& png,
                 const std::string& title) {
  return run_plot_tool("plot_series.py", csv, png, title);
}

}  // namespace slmsim::scenarios
