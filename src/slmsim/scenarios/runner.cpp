#include "slmsim/scenarios/runner.hpp"

#include <omp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "slmsim/core/error.hpp"
#include "slmsim/core/parallel.hpp"
#include "slmsim/io/output.hpp"
#include "slmsim/scenarios/registry.hpp"
#include "slmsim/scenarios/run_folder.hpp"
#include "slmsim/version.hpp"

namespace slmsim::scenarios {

namespace {

io::Summary dispatch(const io::Scenario& scenario, const RunOptions& options) {
  if (scenario.sweep.active()) return run_sweep(scenario, options);
  const KindEntry* kind = find_kind(scenario.kind);
  if (!kind || !kind->run) throw Error("scenario kind '" + scenario.kind + "' has no runner");
  return kind->run(scenario, options);
}

}  // namespace

io::Summary run(const io::Scenario& scenario, const RunOptions& options) {
  if (options.threads > 0) omp_set_num_threads(options.threads);
  parallel::on_rank0([&] {  // MPI: rank 0 prepares the folder, the others wait (core/parallel.hpp)
    io::prepare_output_directory(options.out_dir);
    // A complete result (summary.json) is neither resumed nor replaced by accident (run_folder.hpp).
    guard_complete_result(options);
    if (!options.resume) {
      io::remove_previous_outputs(options.out_dir);
      io::write_file_atomic(options.out_dir / "scenario.resolved.toml", scenario.resolved_toml);
    }
  });
  for (const auto& w : scenario.warnings) spdlog::warn("{}", w);
  io::Summary summary;
  try {
    summary = dispatch(scenario, options);
  } catch (const Error&) {
    if (parallel::writes_files())
      drop_previous_result(options.out_dir);  // only if this run wrote its summary (a failed result)
    throw;
  }
  if (parallel::writes_files()) drop_previous_result(options.out_dir);
  return summary;
}

void describe_run(io::Summary& s, const io::Scenario& scenario, const RunOptions& options) {
  s.set("slmsim.version", version_string);
  s.set("slmsim.git_revision", git_revision);
  s.set("scenario.file", scenario.file);
  s.set("scenario.kind", scenario.kind);
  s.set("scenario.title", scenario.title);
  s.set("scenario.seed", static_cast<std::int64_t>(scenario.seed));
  s.set("run.threads", omp_get_max_threads());
  if (parallel::size() > 1) s.set("run.mpi_ranks", parallel::size());
  if (!options.command_line.empty()) s.set("run.command_line", options.command_line);
  s.list("warnings");
  for (const auto& w : scenario.warnings) s.append("warnings", w);
}

void describe_run_time(io::Summary& s, long long steps, const RunClock& start) {
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start.wall).count();
  s.set("timing.per_step", wall / static_cast<double>(std::max(steps, 1LL)));
  s.set("timing.total_seconds", wall);
  s.set("timing.cpu_seconds", static_cast<double>(std::clock() - start.cpu) / CLOCKS_PER_SEC);
}

}  // namespace slmsim::scenarios
