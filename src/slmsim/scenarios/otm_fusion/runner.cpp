// Thermo-mechanical OTM: particles on a bed melt under a moving laser and fuse by surface tension
// (thesis §4.5, Figs. 15–16; docs/otm_mechanics.md, docs/scenarios.md).
//
// Stages: 1. discretise the body (otm_thermal's generator), the monolithic solver
// (otm/tm_solver.hpp: displacements and temperatures, Miehe solid blended into a viscous liquid,
// Nanson surface energy on the detected surface points), Dirichlet Θ and u at the bottom,
// 2. the heat source (laser/heat_source.hpp) on the *current* point positions each step (rays
// absorbed in the detection spheres, eq. 55–57, or the volumetric source on the moved points),
// 3. the time loop (time_loop.hpp): laser power per point -> one implicit step; a failed Newton solve
// splits the step in halves, and if the smallest substep still fails the LME enlarge factor is
// widened (the thesis's remedy, §4.5) and the substep repeated, 4. outputs: VTU/PVD of the points
// (Fig. 15), CSV series, summary.json with the Fig. 16 quantities (consolidation time, enlarge
// factor) and the energy ledger.
#include "slmsim/scenarios/otm_fusion/runner.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <numbers>

#include "slmsim/io/solver_settings.hpp"
#include "slmsim/laser/heat_source.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/surface.hpp"
#include "slmsim/otm/tm_solver.hpp"
#include "slmsim/scenarios/otm_fusion/fusion_step.hpp"
#include "slmsim/scenarios/otm_fusion/settings.hpp"
#include "slmsim/scenarios/otm_summary.hpp"
#include "slmsim/scenarios/time_loop.hpp"

namespace slmsim::scenarios {

namespace {

class FusionStepper final : public FixedStepper {
 public:
  FusionStepper(const io::Scenario& sc, const RunOptions& opt);

  std::vector<std::string> columns() const override {
    std::vector<std::string> c{"time"};
    FusionStep::append_ledger_columns(c);
    c.insert(c.end(),
             {"max_temperature", "mean_temperature", "liquid_points", "melted_points", "evaporated_points",
              "removed_points", "kinetic_energy", "surface_energy", "particle_centroid_z",
              "newton_iterations", "substeps", "enlarge", "evaporated", "surface_loss", "evaporated_mass"});
    return c;
  }

  void advance() override;
  std::vector<double> row(double t) override;
  Frame frame() override;

  // Checkpoint state (written at step boundaries; a resumed run continues bit-identically).
  void visit(StateVisitor& v) override {
    core_.visit_state(v);
    v.vector(melted_, np_);
    v.vector(evaporated_, np_);
    v(last_above_solidus_);
    v(max_temperature_ever_);
    v(beam_end_);
    core_.visit_counters(v);
    v.outputs();
  }
  std::string resumed_message() const override {
    return fmt::format("resumed at step {} (t = {:g} s), {} points removed, enlarge factor {:g}", step_,
                       solver_.time(), solver_.removed_count(), solver_.enlarge());
  }
  std::string progress_note() override {
    return fmt::format("T_max {:.0f} K, {} Newton/step", tmax_step_,
                       core_.total.newton / std::max(1LL, step_));
  }
  FailurePolicy on_failure(const Error& e) override { return core_.on_failure(e); }
  std::string failure_message(const Error& e, const std::filesystem::path& diagnostic,
                              const std::filesystem::path&) override {
    return core_.failure_message(step_, time(), e, diagnostic);
  }
  io::Summary summary(const LoopOutputs& out, long long steps_done, double failure_time) override;

 private:
  bool gone(std::size_t p) const { return core_.gone(p); }
  // Mass centroid height of the particles' points still in the body (masses are constant).
  double particle_centroid_z(const std::vector<Vec3>& x) const {
    double z = 0.0, m = 0.0;
    for (std::size_t p = 0; p < np_; ++p)
      if (particle_[p] && !gone(p)) {
        z += d_.points.mass[p] * x[p].z;
        m += d_.points.mass[p];
      }
    return m > 0 ? z / m : 0.0;
  }
  double liquid_fraction(std::size_t p) const {
    return otm::liquid_fraction(f_.mechanics, d_.points.temperature[p]);
  }

  const io::OtmFusionSettings& f_;
  const io::OtmThermalSettings& o_;
  FusionStep core_;  // the body, solver, heat source, step and counters (fusion_step.hpp)
  otm::Discretisation& d_ = core_.d;
  const std::size_t np_ = core_.np, nn_ = core_.nn;
  otm::ThermoMechanicalSolver& solver_ = core_.solver;
  laser::HeatSource& source_ = core_.source;
  std::size_t surface_points_ = 0;
  double point_spacing_ = 0.0, total_mass_ = 0.0, initial_centroid_z_ = 0.0;
  std::vector<std::uint8_t> particle_;  // points that start outside every box: the particles (Fig. 15)
  // Statistics (checkpointed).
  std::vector<std::uint8_t> melted_, evaporated_;
  double last_above_solidus_ = -1.0, max_temperature_ever_ = 0.0, beam_end_ = 0.0, tmax_step_ = 0.0;
};

FusionStepper::FusionStepper(const io::Scenario& sc, const RunOptions& opt)
    : FixedStepper(sc, opt, "points", sc.settings<io::OtmFusionSettings>().base.dt,
                   sc.settings<io::OtmFusionSettings>().base.end_time),
      f_(sc.settings<io::OtmFusionSettings>()),
      o_(f_.base),
      core_(f_, "otm_fusion") {
  // The surface (the bottom conditions: FusionStep). Points removed as vaporised
  // (TmSettings::remove_vaporised) are left out of the statistics, the absorbers and the output frames.
  double exact_area = 0.0;
  try {
    exact_area = otm::body_surface_area(o_.body);
  } catch (const Error&) {
    exact_area = 0.0;  // unions of spheres and boxes: raw areas V_p/h (docs/otm_mechanics.md)
  }
  point_spacing_ = d_.spacing / o_.generator.points_per_edge;
  if (f_.surface_tension) {
    solver_.detect_surface(f_.surface, exact_area, point_spacing_);
    for (const auto s : solver_.point_mechanics().surface) surface_points_ += s;
    // No vapour or radiation leaves where the body lies on its Dirichlet plate: downward-facing surface
    // points within one spacing of the Dirichlet plane take no surface fluxes.
    if (f_.tm.surface_fluxes.any() && o_.dirichlet)
      for (std::size_t p = 0; p < np_; ++p)
        if (solver_.point_mechanics().surface[p] && solver_.point_mechanics().normal[p].z() < -0.5 &&
            d_.points.positions[p].z <= o_.dirichlet_below_z + d_.spacing)
          solver_.exclude_from_surface_fluxes(p);
  }
  particle_.assign(np_, 0);
  for (std::size_t p = 0; p < np_; ++p) {
    const Vec3& x = d_.points.positions[p];
    bool in_box = false;
    for (const auto& b : o_.body.boxes)
      in_box = in_box || (x.x >= b.lo.x && x.x <= b.hi.x && x.y >= b.lo.y && x.y <= b.hi.y && x.z >= b.lo.z &&
                          x.z <= b.hi.z);
    particle_[p] = in_box ? 0 : 1;
  }
  total_mass_ = d_.points.total_mass();
  melted_.assign(np_, 0);
  evaporated_.assign(np_, 0);
  initial_centroid_z_ = particle_centroid_z(core_.initial_positions);
}

void FusionStepper::advance() {
  const double t = time();
  const double step_energy = o_.beam.energy(t, t + o_.dt);
  core_.heat(step_, t);
  core_.solve();
  ++step_;
  const double t1 = time();
  const double tmax = core_.mark_melted(melted_);
  for (std::size_t p = 0; p < np_; ++p)
    if (d_.points.temperature[p] >= o_.material.boiling_temperature) evaporated_[p] = 1;
  tmax_step_ = tmax;
  max_temperature_ever_ = std::max(max_temperature_ever_, tmax);
  if (tmax >= f_.mechanics.solidus) last_above_solidus_ = t1;
  if (step_energy > 0.0) beam_end_ = t1;
}

std::vector<double> FusionStepper::row(double t) {
  double tmax = -1e300, tmean = 0.0;
  double mass = 0.0;
  std::size_t liquid = 0, nm = 0, ne = 0;
  for (std::size_t p = 0; p < np_; ++p) {
    nm += melted_[p];
    ne += evaporated_[p];
    if (gone(p)) continue;
    tmax = std::max(tmax, d_.points.temperature[p]);
    tmean += d_.points.mass[p] * d_.points.temperature[p];
    mass += d_.points.mass[p];
    liquid += liquid_fraction(p) > 0.0 ? 1 : 0;
  }
  const auto& L = solver_.ledger();
  std::vector<double> r{t};
  core_.append_ledger(r);
  r.insert(r.end(),
           {tmax, mass > 0.0 ? tmean / mass : 0.0, static_cast<double>(liquid), static_cast<double>(nm),
            static_cast<double>(ne), static_cast<double>(solver_.removed_count()), solver_.kinetic_energy(),
            solver_.surface_energy(), particle_centroid_z(d_.points.positions),
            static_cast<double>(core_.row.newton), static_cast<double>(core_.row.substeps), solver_.enlarge(),
            L.evaporated, L.surface_loss, L.evaporated_mass});
  core_.row = {};
  return r;
}

// Frames show the points still in the body (vaporised ones are gone; FusionStep::frame).
Frame FusionStepper::frame() {
  Frame f = core_.frame();
  const auto& T = d_.points.temperature;
  f.scalar(
      "phase",
      [this, &T](std::size_t p) {
        return static_cast<double>(o_.material.phase_from_enthalpy(o_.material.enthalpy(T[p])));
      },
      true);
  f.scalar("pressure", [this](std::size_t p) { return -solver_.point_mechanics().cauchy[p].trace() / 3.0; });
  core_.add_surface(f);
  core_.add_displacement(f);
  f.values("volume", d_.points.volume);
  f.values("absorbed_energy", core_.absorbed_per_point);
  return f;
}

// The summary (Fig. 16 quantities, the energy ledger, where the time went); also written for a run
// that failed (result.failed, result.failure_time), so that a sweep over the power can go on.
io::Summary FusionStepper::summary(const LoopOutputs& out, long long steps_done, double failure_time) {
  const auto& L = solver_.ledger();
  std::size_t nm = 0, ne = 0, npart = 0, pm = 0, pv = 0;
  double tmax_end = -1e300, particle_mass = 0.0, particle_gone = 0.0;
  for (std::size_t p = 0; p < np_; ++p) {
    nm += melted_[p];
    ne += evaporated_[p];
    npart += particle_[p];
    pm += particle_[p] && melted_[p] ? 1 : 0;
    pv += particle_[p] && gone(p) ? 1 : 0;
    if (particle_[p]) {
      particle_mass += d_.points.mass[p];
      if (gone(p)) particle_gone += d_.points.mass[p];
    }
    if (!gone(p)) tmax_end = std::max(tmax_end, d_.points.temperature[p]);
  }
  if (tmax_end < -1e299) tmax_end = 0.0;  // everything vaporised
  const double np = static_cast<double>(np_);
  io::Summary s;
  core_.summarise(s, sc_, opt_, steps_done, failure_time);  // ledgers, counts, Newton (fusion_step.hpp)
  s.set("discretisation.particle_points", npart);
  s.set("discretisation.surface_points", surface_points_);
  s.set("discretisation.mass", total_mass_);
  s.set("result.max_temperature", max_temperature_ever_);
  s.set("result.end_temperature_max", tmax_end);
  s.set("result.melted", last_above_solidus_ >= 0.0);
  s.set("result.melted_fraction", static_cast<double>(nm) / np);
  s.set("result.particle_melted_fraction",
        npart ? static_cast<double>(pm) / static_cast<double>(npart) : 0.0);
  s.set("result.evaporated_fraction", static_cast<double>(ne) / np);
  // Removed as vaporised (mechanics.remove_vaporised): mass fraction, particles' share.
  s.set("result.vaporised_mass_fraction", L.vaporised_mass / total_mass_);
  // Vapour by the Langmuir flux (surface_physics.evaporation), and all vapour (flux + removed points).
  s.set("result.evaporated_mass_fraction", L.evaporated_mass / total_mass_);
  s.set("result.vapour_mass", L.evaporated_mass + L.vaporised_mass);
  s.set("result.ejected_mass_fraction", L.ejected_mass / total_mass_);
  s.set("result.particle_vaporised_points", pv);
  s.set("result.particle_vaporised_mass_fraction", particle_mass > 0.0 ? particle_gone / particle_mass : 0.0);
  const bool consolidated = tmax_end < f_.mechanics.solidus;
  s.set("result.consolidated", consolidated);
  // Fig. 16 (left): until the last material point is below the solidus; 0 if nothing melted,
  // −1 if a point is still at or above it at the end. Fig. 16 (right): result.enlarge_factor.
  s.set("result.consolidation_time", !consolidated ? -1.0 : std::max(last_above_solidus_, 0.0));
  s.set("result.beam_end_time", beam_end_);
  s.set("result.particle_centroid_z_change", particle_centroid_z(d_.points.positions) - initial_centroid_z_);
  core_.finish_summary(s, sc_, opt_, out.frames, steps_done);
  return s;
}

}  // namespace

io::Summary run_otm_fusion(const io::Scenario& sc, const RunOptions& opt) {
  return run_stepper<FusionStepper>(sc, opt);
}

}  // namespace slmsim::scenarios
