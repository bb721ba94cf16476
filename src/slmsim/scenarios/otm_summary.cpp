#include "slmsim/scenarios/otm_summary.hpp"

#include <algorithm>

#include "slmsim/scenarios/plots.hpp"

namespace slmsim::scenarios {

void summarise_newton(io::Summary& s, const NewtonCounts& n, const std::string& per_substep_key) {
  s.set("result.steps", static_cast<std::int64_t>(n.steps));
  s.set("result.substeps", static_cast<std::int64_t>(n.substeps));
  s.set("result.newton_iterations", static_cast<std::int64_t>(n.newton));
  s.set("result." + per_substep_key,
        static_cast<double>(n.newton) / static_cast<double>(std::max(1LL, n.substeps)));
  s.set("result.max_newton_iterations", n.newton_max);
  s.set("result.line_search_cuts", static_cast<std::int64_t>(n.cuts));
}

void finish_otm_outputs(io::Summary& s, const io::Scenario& scenario, const RunOptions& options,
                        const io::PvdSeries& frames, long long steps_done, const RunClock& clock,
                        Timings timings) {
  for (const auto& [name, seconds] : timings) s.set(std::string("timing.") + name, seconds);
  describe_run_time(s, steps_done, clock);
  describe_series_outputs(s, scenario, options, frames, scenario.kind + ": " + scenario.title);
}

void TmSolveSeconds::summarise(io::Summary& s) const {
  s.set("timing.assembly_seconds", assembly);
  s.set("timing.solve_seconds", solve);
  s.set("timing.update_seconds", update);
}

}  // namespace slmsim::scenarios
