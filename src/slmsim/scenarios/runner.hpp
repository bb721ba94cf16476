#pragma once
// One runner per scenario kind: builds the parts from a Scenario and drives the loop. The kinds and
// their runners are the rows of the kind registry (registry.hpp); run() dispatches through it.
// Helpers every runner uses: checkpoint_clock.hpp, plots.hpp; sweeps: sweep.hpp.
#include <chrono>
#include <ctime>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/progress.hpp"
#include "slmsim/io/checkpoint.hpp"
#include "slmsim/io/output.hpp"
#include "slmsim/io/scenario.hpp"
#include "slmsim/io/summary.hpp"
#include "slmsim/scenarios/checkpoint_clock.hpp"
#include "slmsim/scenarios/plots.hpp"
#include "slmsim/scenarios/run_options.hpp"
#include "slmsim/scenarios/sweep.hpp"

namespace slmsim::scenarios {

/// Runs the scenario (a sweep, or one run through the kind registry), writes all outputs into
/// options.out_dir, returns the summary.
io::Summary run(const io::Scenario& scenario, const RunOptions& options);

/// Common summary header (version, scenario, threads).
void describe_run(io::Summary& s, const io::Scenario& scenario, const RunOptions& options);
/// The wall and process CPU clocks at a run's start (a member of a stepper: started when it is built).
struct RunClock {
  std::chrono::steady_clock::time_point wall = std::chrono::steady_clock::now();
  std::clock_t cpu = std::clock();
};
/// timing.per_step (wall seconds per step), timing.total_seconds and timing.cpu_seconds (process CPU)
/// of a run that started at `start` and has done `steps` steps.
void describe_run_time(io::Summary& s, long long steps, const RunClock& start);

}  // namespace slmsim::scenarios
