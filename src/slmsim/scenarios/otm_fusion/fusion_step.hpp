#pragma once
// The step shared by the laser-heated thermo-mechanical OTM kinds (otm_fusion, track): the body, its
// solver (otm/tm_solver.hpp) and heat source (laser/heat_source.hpp); Θ and u fixed at the bottom; the
// laser power per point over [t, t + Δt] on the points still in the body, where they are now (rays
// absorbed in the detection spheres, or the volumetric source on the points' equivalent spheres); one
// implicit step with the powers held: Newton, on failure halved (recursively), then the LME enlarge
// factor widened and the smallest substep repeated (thesis §4.5); the Newton counters and timings.
// The kinds differ in their body, surface, statistics and outputs, not in this.
#include <chrono>
#include <cstdint>
#include <ctime>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "slmsim/io/scenario.hpp"
#include "slmsim/io/summary.hpp"
#include "slmsim/laser/heat_source.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/tm_solver.hpp"
#include "slmsim/scenarios/otm_fusion/settings.hpp"
#include "slmsim/scenarios/otm_summary.hpp"
#include "slmsim/scenarios/run_options.hpp"
#include "slmsim/scenarios/time_loop.hpp"

namespace slmsim::scenarios {

class FusionStep {
 public:
  struct Counters {
    int newton = 0, substeps = 0, cuts = 0;
  };

  /// Generates the body of f.base, builds the solver and the heat source, and fixes Θ (and u, with
  /// fix_bottom_displacement) at the nodes with z ≤ dirichlet.below_z and u at z ≤ rigid_below_z.
  /// `kind` names the scenario kind in log lines.
  FusionStep(const io::OtmFusionSettings& f, std::string kind);
  FusionStep(const FusionStep&) = delete;
  FusionStep& operator=(const FusionStep&) = delete;

  /// The laser power per point over [t, t + Δt] into power() (the step index seeds the rays);
  /// absorbed_per_point grows by P Δt.
  void heat(long long step, double t);
  /// One step of Δt with the powers of heat(): halving and enlarge widening as above. Throws the
  /// solver's error when the smallest substep fails at the largest enlarge factor.
  void solve();
  /// Checkpoint: the point count, the solver and the heat source (first), the counters (total, row,
  /// newton_max, halvings_max, enlarge_changes, absorbed_per_point; after the kind's statistics).
  void visit_state(StateVisitor& v);
  void visit_counters(StateVisitor& v);
  /// A physics error of the update (TmStateError) leaves partial ledgers: state_consistent false.
  FailurePolicy on_failure(const Error& e);
  /// "KIND: step N (t = … s … … s) failed with … halvings and enlarge factor …: why; the state … is in FILE".
  std::string failure_message(long long step, double t, const Error& e,
                              const std::filesystem::path& diagnostic) const;

  /// A frame of the points still in the body with temperature and liquid_fraction; the kinds add
  /// theirs, and surface() and displacement() where they want them.
  Frame frame() const;
  void add_surface(Frame& f) const;
  void add_displacement(Frame& f) const;

  /// The shared part of summary.json: result.failed/failure_time/state_consistent, the run, the body's
  /// counts (discretisation.*), the energy ledgers (energy.*: the solver's by cause, the rays'
  /// emitted/reflected/in flight), the Newton counts and halvings, the enlarge factor, the points
  /// removed (result.vaporised_points/ejected_points), the power.
  void summarise(io::Summary& s, const io::Scenario& sc, const RunOptions& opt, long long steps_done,
                 double failure_time) const;
  /// The closing part (otm_summary.hpp): timings (`extra` after the step's own), linear solver, run
  /// time, outputs.
  void finish_summary(io::Summary& s, const io::Scenario& sc, const RunOptions& opt,
                      const io::PvdSeries& frames, long long steps_done,
                      std::initializer_list<std::pair<const char*, double>> extra = {}) const;

  /// After a step: marks the points at or above the solidus in `melted`; the highest temperature of the
  /// points still in the body (−1e300 if none is left).
  double mark_melted(std::vector<std::uint8_t>& melted) const;
  /// Appends the ledger columns of series.csv: emitted, absorbed, stored_change, dirichlet,
  /// structural, vaporised, ejected, imbalance.
  void append_ledger(std::vector<double>& row) const;
  /// Appends the names of append_ledger's columns, in its order.
  static void append_ledger_columns(std::vector<std::string>& columns);

  bool gone(std::size_t p) const { return solver.removed()[p] != 0; }
  const std::vector<double>& power() const { return power_; }

  const RunClock clock;
  otm::Discretisation d;
  std::size_t np, nn;
  otm::ThermoMechanicalSolver solver;
  laser::HeatSource source;
  std::size_t fixed = 0, rigid = 0;  // Dirichlet nodes, nodes held at u = 0 by rigid_below_z
  std::vector<Vec3> initial_positions;
  Counters total, row;  // over the run, since the last series row
  int newton_max = 0, halvings_max = 0, enlarge_changes = 0;
  std::vector<double> absorbed_per_point;  // J, what the laser gave each point
  double seconds_laser = 0;
  TmSolveSeconds solve_seconds;
  bool state_consistent = true;  // false after a failed update (TmStateError): the ledgers are partial

 private:
  const io::OtmFusionSettings& f_;
  const io::OtmThermalSettings& o_;
  std::string kind_;
  double point_spacing_;
  // Heat source buffers: absorbers (detection or equivalent spheres; the points still in the body).
  std::vector<double> radii_, equivalent_, power_;
  std::vector<Vec3> alive_x_;
  std::vector<double> alive_r_, alive_v_;
  std::vector<std::uint32_t> alive_;
};

}  // namespace slmsim::scenarios
