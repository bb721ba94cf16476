// Powder-bed generation (thesis §3.5, Fig. 7): radii from a distribution, a jittered
// lattice in the container, dropped under gravity with the Gear DEM until settled.
//
// Stages: 1. particles and walls, 2. time-step check, 3. the time loop (time_loop.hpp) with CSV/VTU
// output by simulated time and the settling criterion (an optional soft pre-settling stage, then a
// stiffness ramp), 4. final state (particles.csv, VTU), packing fractions, summary.json.
#include "slmsim/scenarios/powder_bed/runner.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "slmsim/dem/packing.hpp"
#include "slmsim/dem/powder.hpp"
#include "slmsim/dem/system.hpp"
#include "slmsim/io/lammps.hpp"
#include "slmsim/io/particle_file.hpp"
#include "slmsim/scenarios/dem_common.hpp"
#include "slmsim/scenarios/powder_bed/settings.hpp"
#include "slmsim/scenarios/powder_bed/settle_eta.hpp"
#include "slmsim/scenarios/time_loop.hpp"

namespace slmsim::scenarios {

namespace {

io::PowderBedSettings first_stage(const io::PowderBedSettings& pb) {
  io::PowderBedSettings stage = pb;
  if (pb.presettle_scale > 0 && pb.settle) {  // the system starts soft; a resumed run restores its own state
    stage.youngs_modulus_scale *= pb.presettle_scale;
    stage.dt = pb.presettle_dt;
  }
  return stage;
}

class PowderBedStepper final : public Stepper {
 public:
  PowderBedStepper(const io::Scenario& sc, const RunOptions& opt)
      : Stepper(sc, opt, "particles"),
        pb_(sc.settings<io::PowderBedSettings>()),
        system_(build_dem_system(first_stage(pb_), sc.seed)),
        soft_stage_(pb_.presettle_scale > 0 && pb_.settle),  // the soft stage ends by the settle criterion
        settle_eta_(pb_.settle_kinetic_energy, pb_.settle_hold_time) {
    const dem::Particles& p = system_.particles();
    spdlog::info("powder bed: {} free particles, {} wall particles, Δt = {:g} s (stable limit {:.3g} s)",
                 p.free_count, p.size() - p.free_count, pb_.dt, pb_.stable_dt);
  }

  std::vector<std::string> columns() const override { return dem_series_columns(); }
  long long step() const override { return system_.step_count(); }
  double time() const override { return system_.time(); }
  bool finished() const override { return !(system_.time() + 0.5 * system_.dt() < pb_.end_time); }
  bool fixed_steps() const override { return false; }
  double end_time() const override { return pb_.end_time; }
  double dt() const override { return system_.dt(); }

  void start() override {
    initial_potential_ = system_.diagnostics().potential_energy;
    system_.evaluate_forces();
  }
  void advance() override {
    t_prev_ = system_.time();
    system_.step();
    check_dem_state(system_);
  }
  bool after_outputs() override;
  void configure_progress(Progress& progress) override {
    if (pb_.settle) progress.set_eta_label("ETA to time.end");  // the run ends earlier when settled
    loop_t0_ = system_.time();
    loop_start_ = std::chrono::steady_clock::now();
  }
  std::string progress_note() override {
    const double t = system_.time();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start_).count();
    const std::string eta = pb_.settle && ramp_start_ < 0 && !soft_stage_
                                ? settle_eta_.text(t, t > loop_t0_ ? wall / (t - loop_t0_) : 0.0)
                                : std::string{};
    return fmt::format("{} contacts{}{}", system_.statistics().contacts, eta.empty() ? "" : ", ", eta);
  }
  std::vector<double> row(double) override { return dem_series_row(system_); }
  Frame frame() override { return {system_.particles().position, particle_fields(system_.particles())}; }
  void visit(StateVisitor& v) override {
    v.object(system_);
    std::uint8_t soft = soft_stage_ ? 1 : 0;
    v(soft);
    soft_stage_ = soft != 0;
    v(soft_stage_end_);
    v(ramp_start_);
    v(ramp_steps_done_);
    v.outputs();
    v(initial_potential_);
    v(quiet_since_);
  }
  std::string resumed_message() const override {
    return fmt::format("resumed at step {} (t = {:g} s)", system_.step_count(), system_.time());
  }
  // A physics guard: the last row, diagnostic.vtu and a checkpoint of the failing state (status 3).
  FailurePolicy on_failure(const Error&) override { return {true, true, false}; }
  io::Summary summary(const LoopOutputs& out, long long steps_done, double failure_time) override;

 private:
  void ramp_stiffness(double t);

  const io::PowderBedSettings& pb_;
  const std::chrono::steady_clock::time_point wall_start_ = std::chrono::steady_clock::now();
  dem::System system_;
  bool soft_stage_;
  double soft_stage_end_ = 0.0;
  double ramp_start_ = -1.0;  // ≥ 0 while the stiffness ramp runs
  int ramp_steps_done_ = 0;
  double initial_potential_ = 0.0, quiet_since_ = -1.0;
  SettleEta settle_eta_;
  bool settled_ = false;
  double settle_time_ = 0.0, t_prev_ = 0.0, loop_t0_ = 0.0;
  std::chrono::steady_clock::time_point loop_start_;
};

// Stiffness ramp: E_k = E_soft (E/E_soft)^(k/n), Δt_k = Δt (E/E_k)^(2/5) (Hertz: t_c ∝ E^(-2/5)).
void PowderBedStepper::ramp_stiffness(double t) {
  const int n =
      std::max(1, static_cast<int>(std::lround(pb_.presettle_ramp_time / pb_.settle_check_interval)));
  ++ramp_steps_done_;
  system_.scale_stiffness(std::pow(1.0 / pb_.presettle_scale, 1.0 / n));
  const double remaining = static_cast<double>(n - ramp_steps_done_) / n;  // fraction of the ramp left
  system_.set_dt(std::min(pb_.presettle_dt, pb_.dt * std::pow(1.0 / pb_.presettle_scale, 0.4 * remaining)));
  if (ramp_steps_done_ >= n) {
    system_.set_dt(pb_.dt);
    ramp_start_ = -1.0;
    spdlog::info("stiffness ramp done at t = {:.4g} s; settling with E x{:g}, dt = {:g} s", t,
                 pb_.youngs_modulus_scale, pb_.dt);
  }
}

// The stiffness ramp and the settling criterion (checked every settle.check_interval); true when
// the bed has settled.
bool PowderBedStepper::after_outputs() {
  const double t = system_.time();
  const bool check = interval_crossed(t_prev_, t, pb_.settle_check_interval);
  if (ramp_start_ >= 0 && check) ramp_stiffness(t);
  if (!pb_.settle || ramp_start_ >= 0 || !check) return false;
  const dem::Particles& p = system_.particles();
  const double ke =
      system_.diagnostics().kinetic_energy / static_cast<double>(std::max<std::size_t>(p.free_count, 1));
  if (!(ke < pb_.settle_kinetic_energy)) {
    quiet_since_ = -1.0;
    settle_eta_.sample(t, ke, quiet_since_);
    return false;
  }
  if (quiet_since_ < 0) quiet_since_ = t;
  settle_eta_.sample(t, ke, quiet_since_);
  if (!(t - quiet_since_ >= pb_.settle_hold_time)) return false;
  if (soft_stage_) {
    // End of the soft stage: ramp the modulus up to the real one geometrically over
    // settle.presettle_ramp_time (a jump would release the soft overlaps' energy at once).
    soft_stage_ = false;
    soft_stage_end_ = t;
    ramp_start_ = t;
    ramp_steps_done_ = 0;
    quiet_since_ = -1.0;
    spdlog::info("soft pre-settling done at t = {:.4g} s; ramping E up by {:g} over {:g} s", t,
                 1.0 / pb_.presettle_scale, pb_.presettle_ramp_time);
    return false;
  }
  settled_ = true;
  settle_time_ = t;
  return true;
}

// The final state (particles.csv), packing fractions and the summary.
io::Summary PowderBedStepper::summary(const LoopOutputs& out, long long, double) {
  const dem::Particles& p = system_.particles();
  const auto records = particle_records(p);
  io::write_file_atomic(opt_.out_dir / "particles.csv", io::format_particle_file(records));
  // The same bed for LAMMPS/LIGGGHTS (SI units, docs/outputs.md).
  const Vec3 lo{0, 0, 0}, hi = pb_.container_size;
  io::write_file_atomic(
      opt_.out_dir / "particles.data",
      io::format_lammps_data(records, pb_.material.density(pb_.material.reference_temperature), {lo, hi}));
  io::write_file_atomic(opt_.out_dir / "particles.dump",
                        io::format_lammps_dump(records, {lo, hi}, system_.step_count()));
  std::vector<Vec3> centres(p.position.begin(), p.position.begin() + static_cast<long>(p.free_count));
  std::vector<double> radii(p.radius.begin(), p.radius.begin() + static_cast<long>(p.free_count));
  const dem::PackingReport packing = dem::packing_report(centres, radii, {0, 0, 0}, pb_.container_size);
  const dem::Diagnostics d = system_.diagnostics();

  io::Summary s;
  describe_run(s, sc_, opt_);
  const long long steps = system_.step_count() - out.first_step;
  s.set("result.settled", settled_);
  s.set("result.settle_time", settle_time_);
  s.set("result.presettle_end_time", soft_stage_end_);
  s.set("result.simulated_time", system_.time());
  s.set("result.steps", static_cast<std::int64_t>(steps));
  s.set("result.free_particles", p.free_count);
  s.set("result.wall_particles", p.size() - p.free_count);
  s.set("result.contacts", system_.statistics().contacts);
  s.set("result.wall_contacts", system_.statistics().wall_contacts);
  s.set("result.max_overlap_ratio", system_.statistics().max_overlap_ratio);
  s.set("result.packing_fraction_bulk", packing.bulk);
  s.set("result.packing_fraction_overall", packing.overall);
  s.set("result.surface_height", packing.surface_height);
  s.set("result.neighbour_list_builds", system_.neighbours().builds());
  s.set("energy.kinetic_final", d.kinetic_energy);
  s.set("energy.potential_initial", initial_potential_);
  s.set("energy.potential_final", d.potential_energy);
  s.set("energy.dissipated", initial_potential_ - d.potential_energy - d.kinetic_energy);
  s.set("timing.loop_seconds", out.loop_seconds);
  s.set("timing.total_seconds",
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count());
  s.set("timing.particle_steps_per_second",
        out.loop_seconds > 0
            ? static_cast<double>(steps) * static_cast<double>(p.free_count) / out.loop_seconds
            : 0.0);
  s.set("output.particles", "particles.csv");
  s.set("output.lammps_data", "particles.data");
  s.set("output.lammps_dump", "particles.dump");
  describe_series_outputs(s, sc_, opt_, out.frames, "powder bed: " + sc_.title);
  spdlog::info(
      "{} after {:.4g} s simulated ({} steps, {:.1f} s wall); packing fraction bulk {:.3f}, overall {:.3f}; "
      "max overlap/r {:.2e}",
      settled_ ? "settled" : "not settled (end time reached)", system_.time(), steps, out.loop_seconds,
      packing.bulk, packing.overall, system_.statistics().max_overlap_ratio);
  return s;
}

}  // namespace

io::Summary run_powder_bed(const io::Scenario& sc, const RunOptions& opt) {
  return run_stepper<PowderBedStepper>(sc, opt);
}

}  // namespace slmsim::scenarios
