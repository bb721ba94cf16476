// Powder-bed generation (thesis §3.5, Fig. 7): radii from a distribution, a jittered
// lattice in the container, dropped under gravity with the Gear DEM until settled.
//
// Stages: 1. particles and walls, 2. time-step check, 3. loop with CSV/VTU output and the
// settling criterion, 4. final state (particles.csv, VTU), packing fractions, summary.json.
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/interrupt.hpp"
#include "slmsim/core/progress.hpp"
#include "slmsim/io/checkpoint.hpp"
#include "slmsim/dem/packing.hpp"
#include "slmsim/dem/powder.hpp"
#include "slmsim/dem/system.hpp"
#include "slmsim/io/output.hpp"
#include "slmsim/io/particle_file.hpp"
#include "slmsim/scenarios/dem_common.hpp"
#include "slmsim/scenarios/runner.hpp"

namespace slmsim::scenarios {

io::Summary run_powder_bed(const io::Scenario& sc, const RunOptions& opt) {
  const io::PowderBedSettings& pb = sc.powder_bed;
  const auto wall_start = std::chrono::steady_clock::now();

  // 1. Particles and walls.
  dem::System system = build_dem_system(pb, sc.seed);
  dem::Particles& p = system.particles();
  const Vec3 lo{0, 0, 0}, hi = pb.container_size;
  spdlog::info("powder bed: {} free particles, {} wall particles, Δt = {:g} s (stable limit {:.3g} s)", p.free_count,
               p.size() - p.free_count, pb.dt, pb.stable_dt);

  // 2. Outputs, and the state a checkpoint carries.
  io::PvdSeries frames(opt.out_dir, "particles");
  io::CsvSeries series(opt.out_dir / "series.csv", dem_series_columns());
  const auto write_frame = [&] {
    if (sc.output.vtu) frames.write_frame(system.time(), p.position, particle_fields(p));
  };
  double initial_potential = 0.0;
  double quiet_since = -1.0;
  const std::uint64_t scenario_hash = scenario_fingerprint(sc, opt);
  const auto checkpoint_payload = [&] {
    BinaryWriter w;
    w.put_string("powder_bed");
    w.put(scenario_hash);
    system.serialize(w);
    frames.serialize(w);
    series.serialize(w);
    w.put(initial_potential);
    w.put(quiet_since);
    return w.bytes();
  };
  if (opt.resume) {
    const auto payload = load_newest_checkpoint(opt.out_dir);
    BinaryReader r(payload.data(), payload.size(), "checkpoint");
    if (r.get_string() != "powder_bed") throw Error("checkpoint: not a powder_bed run");
    if (r.get<std::uint64_t>() != scenario_hash)
      throw Error(fmt::format("{}: scenario.resolved.toml was changed after the checkpoint was written",
                              opt.out_dir.string()));
    system.restore(r);
    frames.restore(r);
    series.restore(r);
    initial_potential = r.get<double>();
    quiet_since = r.get<double>();
    spdlog::info("resumed at step {} (t = {:g} s)", system.step_count(), system.time());
  } else {
    initial_potential = system.diagnostics().potential_energy;
    system.evaluate_forces();
    write_frame();
    series.add_row(dem_series_row(system));
  }

  // 3. Loop.
  const long long steps_per_row = std::max(1LL, std::llround(sc.output.series_interval / pb.dt));
  const long long steps_per_frame = sc.output.interval > 0 ? std::max(1LL, std::llround(sc.output.interval / pb.dt)) : 0;
  const long long steps_per_check = std::max(1LL, std::llround(pb.settle_check_interval / pb.dt));
  const long long max_steps = std::llround(pb.end_time / pb.dt);
  Progress progress("powder_bed", pb.end_time, opt.progress && sc.output.progress);
  bool settled = false;
  double settle_time = 0.0;
  const auto loop_start = std::chrono::steady_clock::now();
  auto last_checkpoint = loop_start;
  const long long first_step = system.step_count();
  while (system.step_count() < max_steps) {
    system.step();
    const long long s = system.step_count();
    check_dem_state(system);
    if (s % steps_per_row == 0) series.add_row(dem_series_row(system));
    if (steps_per_frame > 0 && s % steps_per_frame == 0) {
      write_frame();
      series.flush();
    }
    if (pb.settle && s % steps_per_check == 0) {
      const double ke = system.diagnostics().kinetic_energy / static_cast<double>(std::max<std::size_t>(p.free_count, 1));
      if (ke < pb.settle_kinetic_energy) {
        if (quiet_since < 0) quiet_since = system.time();
        if (system.time() - quiet_since >= pb.settle_hold_time) {
          settled = true;
          settle_time = system.time();
          break;
        }
      } else {
        quiet_since = -1.0;
      }
    }
    // Checkpoints: every N steps, every T seconds of wall time, and on SIGINT/SIGTERM.
    const int signal_number = sc.checkpoint.on_signal ? interrupt_signal() : 0;
    const bool stop = signal_number != 0 || s == opt.stop_at_step;
    const bool by_steps = sc.checkpoint.every_steps > 0 && s % sc.checkpoint.every_steps == 0;
    const bool by_wall = sc.checkpoint.wall_interval > 0 && (s & 255) == 0 &&
                         std::chrono::duration<double>(std::chrono::steady_clock::now() - last_checkpoint).count() >=
                             sc.checkpoint.wall_interval;
    if (stop || by_steps || by_wall) {
      series.flush();
      const auto file = io::write_checkpoint(opt.out_dir, s, checkpoint_payload());
      last_checkpoint = std::chrono::steady_clock::now();
      if (stop) {
        progress.finish(system.time(), s);
        throw Interrupted{signal_number, file.string()};
      }
    }
    progress.update(system.time(), s, fmt::format("{} contacts", system.statistics().contacts));
  }
  progress.finish(system.time(), system.step_count());
  const double loop_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();

  // 4. Final state.
  if (system.step_count() % steps_per_row != 0) series.add_row(dem_series_row(system));
  series.flush();
  if (steps_per_frame == 0 || system.step_count() % steps_per_frame != 0) write_frame();
  io::write_file_atomic(opt.out_dir / "particles.csv", io::format_particle_file(particle_records(p)));

  std::vector<Vec3> centres(p.position.begin(), p.position.begin() + static_cast<long>(p.free_count));
  std::vector<double> radii(p.radius.begin(), p.radius.begin() + static_cast<long>(p.free_count));
  const dem::PackingReport packing = dem::packing_report(centres, radii, lo, hi);
  const dem::Diagnostics d = system.diagnostics();

  io::Summary s;
  describe_run(s, sc, opt);
  const long long steps = system.step_count() - first_step;
  s.set("result.settled", settled);
  s.set("result.settle_time", settle_time);
  s.set("result.simulated_time", system.time());
  s.set("result.steps", static_cast<std::int64_t>(steps));
  s.set("result.free_particles", p.free_count);
  s.set("result.wall_particles", p.size() - p.free_count);
  s.set("result.contacts", system.statistics().contacts);
  s.set("result.wall_contacts", system.statistics().wall_contacts);
  s.set("result.max_overlap_ratio", system.statistics().max_overlap_ratio);
  s.set("result.packing_fraction_bulk", packing.bulk);
  s.set("result.packing_fraction_overall", packing.overall);
  s.set("result.surface_height", packing.surface_height);
  s.set("result.neighbour_list_builds", system.neighbours().builds());
  s.set("energy.kinetic_final", d.kinetic_energy);
  s.set("energy.potential_initial", initial_potential);
  s.set("energy.potential_final", d.potential_energy);
  s.set("energy.dissipated", initial_potential - d.potential_energy - d.kinetic_energy);
  s.set("timing.loop_seconds", loop_seconds);
  s.set("timing.total_seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count());
  s.set("timing.particle_steps_per_second",
        loop_seconds > 0 ? static_cast<double>(steps) * static_cast<double>(p.free_count) / loop_seconds : 0.0);
  s.set("output.frames", frames.frames());
  if (sc.output.vtu) s.set("output.pvd", "particles.pvd");
  s.set("output.series", "series.csv");
  s.set("output.particles", "particles.csv");
  if (sc.output.plot && plot_series(opt.out_dir / "series.csv", opt.out_dir / "series.png", "powder bed: " + sc.title))
    s.set("output.plot", "series.png");
  s.write(opt.out_dir / "summary.json");
  spdlog::info("{} after {:.4g} s simulated ({} steps, {:.1f} s wall); packing fraction bulk {:.3f}, overall {:.3f}; "
               "max overlap/r {:.2e}",
               settled ? "settled" : "not settled (end time reached)", system.time(), steps, loop_seconds,
               packing.bulk, packing.overall, system.statistics().max_overlap_ratio);
  return s;
}

}  // namespace slmsim::scenarios
