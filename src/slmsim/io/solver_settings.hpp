#pragma once
// The [linear_solver] table of the OTM kinds (otm_thermal, otm_fusion, otm_droplet, plate_track): which
// linear solver the implicit Newton iterations use (otm/linear_solver.hpp; docs/otm_solvers.md), and its
// convergence in summary.json. Keys: docs/scenarios.md.
#include <string>

#include "slmsim/otm/linear_solver.hpp"

namespace slmsim::io {

class TomlReader;
class Summary;

/// Reads root's [linear_solver] table (absent: the kind's Eigen solver) into s.
void read_linear_solver(TomlReader& root, otm::LinearSolverSettings& s);

/// linear_solver.* of the summary (backend, solver, solves, iterations, residuals, fallbacks, seconds);
/// nothing for the default backend (whose summary stays as it was).
void summarise_linear_solver(Summary& summary, const otm::LinearSolverSettings& s,
                             const otm::LinearSolveStats& stats, const std::string& description);

}  // namespace slmsim::io
