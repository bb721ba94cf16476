#pragma once
// The closing part of the summary of the OTM kinds (otm_thermal, otm_fusion, otm_droplet): the
// Newton counts of the thermo-mechanical kinds, the timings, linear_solver.* and the outputs.
#include <initializer_list>
#include <string>
#include <utility>

#include "slmsim/io/output.hpp"
#include "slmsim/io/scenario.hpp"
#include "slmsim/io/solver_settings.hpp"
#include "slmsim/io/summary.hpp"
#include "slmsim/otm/linear_solver.hpp"
#include "slmsim/otm/tm_solver.hpp"
#include "slmsim/scenarios/run_options.hpp"
#include "slmsim/scenarios/runner.hpp"

namespace slmsim::scenarios {

/// The Newton counts of a thermo-mechanical run (the kind checkpoints them).
struct NewtonCounts {
  long long steps = 0, substeps = 0;
  long long newton = 0;  // iterations over all substeps
  int newton_max = 0;    // the most in one substep
  long long cuts = 0;    // line-search cuts
};

/// result.steps, result.substeps, result.newton_iterations, result.<per_substep_key> (iterations per
/// substep), result.max_newton_iterations, result.line_search_cuts.
void summarise_newton(io::Summary& s, const NewtonCounts& n, const std::string& per_substep_key);

using Timings = std::initializer_list<std::pair<const char*, double>>;

/// timing.<name> for each (name, seconds), timing.per_step, timing.total_seconds, timing.cpu_seconds
/// (from `clock`), and output.* with the series plot titled "<kind>: <title>" (plots.hpp).
void finish_otm_outputs(io::Summary& s, const io::Scenario& scenario, const RunOptions& options,
                        const io::PvdSeries& frames, long long steps_done, const RunClock& clock,
                        Timings timings);

/// linear_solver.* of `solver` (its linear_stats() and linear_description(); io/solver_settings.hpp)
/// solving with `linear`, then finish_otm_outputs.
template <class Solver>
void finish_otm_summary(io::Summary& s, const io::Scenario& scenario, const RunOptions& options,
                        const io::PvdSeries& frames, long long steps_done,
                        const otm::LinearSolverSettings& linear, const Solver& solver, const RunClock& clock,
                        Timings timings = {}) {
  io::summarise_linear_solver(s, linear, solver.linear_stats(), solver.linear_description());
  finish_otm_outputs(s, scenario, options, frames, steps_done, clock, timings);
}

/// The wall seconds of a thermo-mechanical run's solves by part, summed over its substeps (not
/// checkpointed: a resumed run counts its own).
struct TmSolveSeconds {
  double assembly = 0.0, solve = 0.0, update = 0.0;
  void add(const otm::TmStepReport& substep) {
    assembly += substep.assembly_seconds;
    solve += substep.solve_seconds;
    update += substep.update_seconds;
  }
  /// timing.assembly_seconds, timing.solve_seconds, timing.update_seconds.
  void summarise(io::Summary& s) const;
};

}  // namespace slmsim::scenarios
