// Laser processing of a powder bed with the thermal DEM (thesis §3.4, §3.6, Fig. 8).
//
// Stages: 1. the bed (fixed positions, or a DEM system in the staggered thermo-mechanical mode),
// 2. the heat source (laser/heat_source.hpp: ray tracer or volumetric Beer-Lambert) and the thermal
// model, 3. the time loop (time_loop.hpp): [mechanics] -> laser power per particle -> thermal step ->
// remove vapour, 4. outputs: VTU (temperature, state, absorbed energy), CSV energy ledger, summary.json.
#include "slmsim/scenarios/laser_dem/runner.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <optional>

#include "slmsim/dem/exchange_time.hpp"
#include "slmsim/dem/system.hpp"
#include "slmsim/dem/thermal.hpp"
#include "slmsim/laser/heat_source.hpp"
#include "slmsim/scenarios/dem_common.hpp"
#include "slmsim/scenarios/laser_dem/settings.hpp"
#include "slmsim/scenarios/time_loop.hpp"

namespace slmsim::scenarios {

namespace {

dem::Particles bed_particles(const io::LaserDemSettings& ld) {
  const material::Material& m = ld.material;
  const double E = m.youngs_modulus(m.reference_temperature);  // already scaled (laser_dem_settings.cpp)
  const double rho = m.density(m.reference_temperature);
  dem::Particles p;
  p.reserve(ld.particles.size());
  for (int pass = 0; pass < 2; ++pass)  // free particles first, then wall particles
    for (const auto& r : ld.particles) {
      if (r.wall != (pass == 1)) continue;
      p.add(r.position, r.radius, rho, E, m.poisson_ratio, 0, r.wall, r.temperature);
      p.id.back() = static_cast<std::int32_t>(r.id);
    }
  return p;
}

std::optional<dem::System> bed_system(const io::LaserDemSettings& ld) {
  if (ld.mode != "thermo_mechanical") return std::nullopt;
  dem::Particles p = bed_particles(ld);
  const double E = ld.material.youngs_modulus(ld.material.reference_temperature);
  double r_max = 0;
  for (double r : p.radius) r_max = std::max(r_max, r);
  std::optional<dem::System> system;
  system.emplace(
      std::move(p), dem::ContactModel(ld.contact), dem::open_box_walls({0, 0, 0}, ld.container_size),
      (1 - ld.material.poisson_ratio * ld.material.poisson_ratio) / E, ld.gravity, ld.dt, ld.skin * r_max);
  system->initialise_accelerations();
  return system;
}

laser::AbsorberView absorbers(const dem::Particles& p) { return {p.position, p.radius, {}}; }

class LaserDemStepper final : public FixedStepper {
 public:
  LaserDemStepper(const io::Scenario& sc, const RunOptions& opt)
      : FixedStepper(sc, opt, "particles", sc.settings<io::LaserDemSettings>().dt,
                     sc.settings<io::LaserDemSettings>().end_time),
        ld_(sc.settings<io::LaserDemSettings>()),
        mechanics_(ld_.mode == "thermo_mechanical"),
        system_(bed_system(ld_)),
        fixed_bed_(mechanics_ ? dem::Particles{} : bed_particles(ld_)),
        thermal_(ld_.thermal, {ld_.material}),
        source_(ld_.source, ld_.rays, ld_.volumetric) {
    // The thermal model books P·Δt as absorbed energy.
    thermal_.initialise(bed());
    // Conductive exchange time C/ΣH of the bed as loaded (issue 14): on which time scale the thermal
    // DEM conducts at all. From the initial state, so a resumed run reports the same.
    spatial::VerletList contacts;
    contacts.build(bed().position, bed().radius, bed().free_count, 0.0);
    exchange_ = dem::exchange_time_statistics(bed(), contacts, ld_.thermal, {ld_.material});
    source_.set_absorbers(absorbers(bed()));
    power_.resize(bed().size());
    track_peaks();
  }

  std::vector<std::string> columns() const override {
    return {"time",          "emitted",      "absorbed",     "reflected_out",   "in_flight",        "cut_off",
            "stored_change", "carried_away", "surface_loss", "max_temperature", "mean_temperature", "solid",
            "melting",       "liquid",       "evaporating",  "removed"};
  }

  void advance() override;
  std::vector<double> row(double t) override;
  Frame frame() override {
    const dem::Particles& p = bed();
    Frame f{p.position, particle_fields(p)};
    f.scalar("peak_temperature",
             [this, ids = &p.id](std::size_t i) { return peak_by_id_[static_cast<std::size_t>((*ids)[i])]; });
    return f;
  }
  // Checkpoint state: particles (or the DEM system), the thermal ledger, rays in flight, the
  // runner's counters and the output series.
  void visit(StateVisitor& v) override {
    if (mechanics_)
      v.object(*system_);
    else
      v.custom([&](BinaryWriter& w) { fixed_bed_.serialize(w); },
               [&](BinaryReader& r) { fixed_bed_ = dem::Particles::deserialize(r); });
    v.custom([&](BinaryWriter& w) { w.put(thermal_.ledger()); },
             [&](BinaryReader& r) { thermal_.restore_ledger(r.get<dem::ThermalLedger>()); });
    v.custom([&](BinaryWriter& w) { thermal_.serialize_substrate(w); },  // nothing without a conducting plate
             [&](BinaryReader& r) { thermal_.restore_substrate(r); });
    if (v.reading()) source_.set_absorbers(absorbers(bed()));
    v.object(source_);
    v(removed_total_);
    v(max_temperature_ever_);
    v.vector(peak_by_id_);
    v.outputs();
    if (v.reading()) power_.assign(bed().size(), 0.0);
  }
  std::string resumed_message() const override {
    return fmt::format("resumed at step {} (t = {:g} s), {} rays in flight", step_, time(),
                       source_.live_rays());
  }
  std::string progress_note() override { return fmt::format("T_max {:.0f} K", max_temperature_ever_); }
  // A physics guard of the DEM: the last row, diagnostic.vtu and a checkpoint of the failing state.
  FailurePolicy on_failure(const Error&) override { return {true, true, false}; }
  io::Summary summary(const LoopOutputs& out, long long steps_done, double failure_time) override;

 private:
  dem::Particles& bed() { return mechanics_ ? system_->particles() : fixed_bed_; }
  const dem::Particles& bed() const { return mechanics_ ? system_->particles() : fixed_bed_; }
  // Peak temperature of each particle so far (by id), to show the molten track.
  void track_peaks() {
    const dem::Particles& p = bed();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto id = static_cast<std::size_t>(p.id[i]);
      if (id >= peak_by_id_.size()) peak_by_id_.resize(id + 1, 0.0);
      peak_by_id_[id] = std::max(peak_by_id_[id], p.temperature[i]);
    }
  }

  const io::LaserDemSettings& ld_;
  const std::chrono::steady_clock::time_point wall_start_ = std::chrono::steady_clock::now();
  bool mechanics_;
  std::optional<dem::System> system_;
  dem::Particles fixed_bed_;
  dem::ThermalModel thermal_;
  dem::ExchangeTimeStatistics exchange_;
  laser::HeatSource source_;
  std::vector<double> power_;
  std::uint64_t removed_total_ = 0;
  double max_temperature_ever_ = 0.0;
  std::vector<double> peak_by_id_;
  double seconds_laser_ = 0, seconds_thermal_ = 0, seconds_mechanics_ = 0;
  int max_iterations_ = 0;
};

void LaserDemStepper::advance() {
  const double t = time();
  const auto clock = [] { return std::chrono::steady_clock::now(); };
  const auto since = [&](auto t0) { return std::chrono::duration<double>(clock() - t0).count(); };
  dem::Particles& p = bed();
  if (mechanics_) {
    const auto t0 = clock();
    system_->step();
    check_dem_state(*system_);
    seconds_mechanics_ += since(t0);
  }
  // Laser power per particle over [t, t + Δt) (moving particles: absorbers where they are now).
  auto t0 = clock();
  if (mechanics_) source_.set_absorbers(absorbers(p));
  source_.deposit(ld_.beam, step_, t, ld_.dt, power_);
  seconds_laser_ += since(t0);
  // Heat conduction and the energy balance (eq. 36–41).
  t0 = clock();
  const auto report = mechanics_ && !ld_.thermal.gas.enabled
                          ? thermal_.step(p, system_->neighbours(), power_, ld_.dt)
                          : thermal_.step(p, power_, ld_.dt);
  max_iterations_ = std::max(max_iterations_, report.iterations);
  if (report.vaporised > 0) {
    const auto removed = thermal_.remove_vaporised(p);
    removed_total_ += removed.count;
    power_.resize(p.size());
    source_.set_absorbers(absorbers(p));
    if (mechanics_) system_->invalidate_neighbours();
  }
  if (mechanics_) {
    dem::update_compliance_from_temperature(p, std::span<const material::Material>(&ld_.material, 1));
    system_->refresh_pair_constants();
  }
  seconds_thermal_ += since(t0);
  track_peaks();
  ++step_;
}

std::vector<double> LaserDemStepper::row(double t) {
  const dem::Particles& p = bed();
  const auto& L = thermal_.ledger();
  const laser::HeatSourceLedger H = source_.ledger();
  double tmax = 0, tsum = 0;
  for (double T : p.temperature) {
    tmax = std::max(tmax, T);
    tsum += T;
  }
  max_temperature_ever_ = std::max(max_temperature_ever_, tmax);
  const auto c = thermal_.phase_counts(p);
  return {t,
          H.emitted,
          L.absorbed,
          H.escaped,
          H.in_flight,
          H.cut_off,
          L.stored - L.initial_stored,
          L.carried_away,
          L.surface_loss,
          tmax,
          p.size() ? tsum / static_cast<double>(p.size()) : 0.0,
          static_cast<double>(c.solid),
          static_cast<double>(c.melting),
          static_cast<double>(c.liquid),
          static_cast<double>(c.evaporating),
          static_cast<double>(removed_total_)};
}

// The summary with the energy ledger.
io::Summary LaserDemStepper::summary(const LoopOutputs& out, long long steps, double) {
  const auto& L = thermal_.ledger();
  const laser::HeatSourceLedger H = source_.ledger();
  const double emitted = H.emitted;
  io::Summary s;
  describe_run(s, sc_, opt_);
  s.set("energy.emitted", emitted);
  s.set("energy.absorbed", L.absorbed);
  s.set("energy.reflected_out", H.escaped);
  s.set("energy.in_flight", H.in_flight);
  s.set("energy.cut_off", H.cut_off);
  s.set("energy.stored_change", L.stored - L.initial_stored);
  s.set("energy.carried_away", L.carried_away);
  s.set("energy.surface_loss", L.surface_loss);
  s.set("energy.substrate",
        L.plates);  // heat from the substrate plate into the bed (negative: into the plate)
  if (const dem::ConductingSubstrate* b = thermal_.substrate()) {  // the conducting plate (issue 18)
    s.set("energy.substrate_stored", b->ledger().stored);
    s.set("energy.substrate_bottom", b->ledger().bottom);
    s.set("energy.substrate_imbalance", b->ledger().imbalance());
    double peak = 0.0;
    for (const double t : b->temperatures()) peak = std::max(peak, t);
    s.set("result.substrate_peak_temperature", peak);
  }
  s.set("energy.balance_error", L.balance_error());
  s.set("energy.balance_error_relative", L.absorbed > 0 ? L.balance_error() / L.absorbed : 0.0);
  if (source_.rays()) s.set("energy.laser_ledger_relative_imbalance", source_.relative_imbalance());
  s.set("energy.effective_absorptivity", emitted > 0 ? L.absorbed / emitted : 0.0);
  // A₀ of the source in use: 1 − R(0°) of the rays' reflectance, or α of the volumetric source.
  s.set("energy.flat_surface_absorptivity", source_.flat_surface_absorptivity());
  s.set("thermal.exchange_time_mean", exchange_.mean);
  s.set("thermal.exchange_time_median", exchange_.median);
  s.set("thermal.exchange_time_min", exchange_.minimum);
  s.set("thermal.isolated_particles", exchange_.isolated);
  s.set("thermal.contacts", exchange_.contacts);
  s.set("thermal.contact_radius_median", exchange_.contact_radius_median);
  const dem::Particles& p = bed();
  const auto c = thermal_.phase_counts(p);
  s.set("result.particles_initial", ld_.particles.size());
  s.set("result.particles_final", p.size());
  s.set("result.removed_vaporised", removed_total_);
  s.set("result.solid", c.solid);
  s.set("result.melting", c.melting);
  s.set("result.liquid", c.liquid);
  s.set("result.evaporating", c.evaporating);
  s.set("result.max_temperature", max_temperature_ever_);
  std::size_t melted = 0;
  for (double T : peak_by_id_)
    melted += T >= ld_.material.melting_temperature - 0.5 * ld_.material.melting_interval;
  s.set("result.particles_melted", melted);  // peak temperature reached the melting window (incl. vaporised)
  s.set("result.steps", static_cast<std::int64_t>(steps));
  s.set("result.max_trapezoidal_iterations", max_iterations_);
  const double n = static_cast<double>(std::max(steps, 1LL));
  s.set("timing.loop_seconds", out.loop_seconds);
  s.set("timing.laser_seconds", seconds_laser_);
  s.set("timing.thermal_seconds", seconds_thermal_);
  s.set("timing.mechanics_seconds", seconds_mechanics_);
  s.set("timing.per_step_laser", seconds_laser_ / n);
  s.set("timing.per_step_thermal", seconds_thermal_ / n);
  s.set("timing.per_step_mechanics", seconds_mechanics_ / n);
  s.set("timing.total_seconds",
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count());
  describe_series_outputs(s, sc_, opt_, out.frames, "laser_dem: " + sc_.title);
  spdlog::info(
      "laser_dem: emitted {:.4g} J, absorbed {:.4g} J ({:.1f} %), vaporised {} particles, T_max {:.0f} K, "
      "{:.2f} s (laser {:.2f}, thermal {:.2f}, mechanics {:.2f}); balance error {:.2e}",
      emitted, L.absorbed, emitted > 0 ? 100 * L.absorbed / emitted : 0.0, removed_total_,
      max_temperature_ever_, out.loop_seconds, seconds_laser_, seconds_thermal_, seconds_mechanics_,
      L.balance_error());
  return s;
}

}  // namespace

io::Summary run_laser_dem(const io::Scenario& sc, const RunOptions& opt) {
  return run_stepper<LaserDemStepper>(sc, opt);
}

}  // namespace slmsim::scenarios
