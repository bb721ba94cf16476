// kind = "spreading": powder layers spread by a recoater over a plate, layer after layer
// (docs/spreading.md). Per layer: a heap of fresh powder is rained in front of the blade and settles
// (phase settle), the blade (or roller) passes at its gap (phase spread), the layer comes to rest
// (phase rest) and is measured (metrics.hpp); the powder pushed beyond the plate end falls into the
// overflow (removed), the plate lowers by the layer thickness (in the plate's frame: the blade rises
// by it) and the next layer starts. The time loop is time_loop.hpp's.
#include "slmsim/scenarios/spreading/runner.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "slmsim/dem/powder.hpp"
#include "slmsim/dem/system.hpp"
#include "slmsim/io/lammps.hpp"
#include "slmsim/io/particle_file.hpp"
#include "slmsim/scenarios/dem_common.hpp"
#include "slmsim/scenarios/spreading/layer_output.hpp"
#include "slmsim/scenarios/spreading/metrics.hpp"
#include "slmsim/scenarios/spreading/settings.hpp"
#include "slmsim/scenarios/time_loop.hpp"

namespace slmsim::scenarios {

namespace {

enum Phase : std::int32_t { settle = 0, spread = 1, rest = 2 };
const char* phase_name(std::int32_t p) {
  return p == settle ? "settling" : p == spread ? "spreading" : "resting";
}

class SpreadingStepper final : public Stepper {
 public:
  SpreadingStepper(const io::Scenario& sc, const RunOptions& opt)
      : Stepper(sc, opt, "particles"), s_(sc.settings<SpreadingSettings>()) {
    build_system();
    spdlog::info(
        "spreading: {} layers of {} particles, gap {:g} µm, {:g} mm/s, Δt = {:g} s (stable limit {:.3g} s)",
        s_.layers, s_.count, s_.gap * 1e6, s_.speed * 1e3, s_.dt, s_.stable_dt);
  }

  std::vector<std::string> columns() const override {
    auto c = dem_series_columns();
    for (const char* k : {"layer", "phase", "blade_x", "blade_fx", "blade_fy", "blade_fz", "free_particles"})
      c.push_back(k);
    return c;
  }
  long long step() const override { return system_.step_count(); }
  double time() const override { return system_.time(); }
  bool finished() const override { return done_ != 0; }
  bool fixed_steps() const override { return false; }
  double end_time() const override {
    return s_.layers * (s_.supply_settle_time + travel() / s_.speed + s_.rest_time);
  }
  double dt() const override { return system_.dt(); }

  void start() override {
    begin_layer();
    system_.evaluate_forces();
  }
  void advance() override {
    system_.step();
    check_dem_state(system_);
    particle_steps_ += static_cast<double>(system_.particles().free_count);
    if (phase_ == spread) {
      const Vec3 f = system_.moving_wall_forces()[0];
      force_sum_ += f.x;
      force_sum_z_ += f.z;
      ++force_samples_;
      force_max_ = std::max(force_max_, norm(f));
    }
  }
  bool after_outputs() override;
  std::string progress_note() override {
    return fmt::format("layer {}/{} {}, {} particles, {} contacts", layer_ + 1, s_.layers, phase_name(phase_),
                       system_.particles().free_count, system_.statistics().contacts);
  }
  std::vector<double> row(double) override {
    auto r = dem_series_row(system_);
    const Vec3 f = system_.moving_wall_forces().empty() ? Vec3{} : system_.moving_wall_forces()[0];
    for (double v : {static_cast<double>(layer_ + 1), static_cast<double>(phase_), blade_front(), f.x, f.y,
                     f.z, static_cast<double>(system_.particles().free_count)})
      r.push_back(v);
    return r;
  }
  Frame frame() override { return {system_.particles().position, particle_fields(system_.particles())}; }
  void visit(StateVisitor& v) override {
    // The particle count changes from layer to layer: the system is rebuilt from the checkpoint.
    v.object(system_);
    v(layer_);
    v(phase_);
    v(phase_start_);
    v(phase_end_);
    v(next_id_);
    v(done_);
    v(force_sum_);
    v(force_sum_z_);
    v(force_max_);
    v(force_samples_);
    v.vector(layer_of_id_);
    v.vector(feed_);
    v.vector(records_);
    v.outputs();
  }
  std::string resumed_message() const override {
    return fmt::format("resumed at step {} (t = {:g} s), layer {} {}", system_.step_count(), system_.time(),
                       layer_ + 1, phase_name(phase_));
  }
  FailurePolicy on_failure(const Error&) override { return {true, true, false}; }
  io::Summary summary(const LoopOutputs& out, long long steps_done, double failure_time) override;

 private:
  double travel() const { return s_.plate_length + s_.overrun; }
  double blade_height(int layer) const { return s_.gap + layer * s_.layer_thickness; }
  double blade_front() const {
    if (system_.moving_walls().empty()) return 0.0;
    return system_.moving_walls()[0].offset.x;
  }
  void build_system();
  void begin_layer();
  void finish_layer();
  void start_phase(std::int32_t phase);
  std::int32_t layer_of(std::size_t i) const {
    return layer_of_id_[static_cast<std::size_t>(system_.particles().id[i])];
  }

  const SpreadingSettings& s_;
  const std::chrono::steady_clock::time_point wall_start_ = std::chrono::steady_clock::now();
  dem::System system_;
  std::int32_t layer_ = 0, phase_ = settle, next_id_ = 0, done_ = 0;
  double phase_start_ = 0.0, phase_end_ = 0.0;
  double force_sum_ = 0.0, force_sum_z_ = 0.0, force_max_ = 0.0;
  std::int64_t force_samples_ = 0;
  std::vector<std::int32_t> layer_of_id_;
  std::vector<double> feed_;          // the radii fed for the present layer
  std::vector<LayerRecord> records_;  // the finished layers' figures
  double particle_steps_ = 0.0;
};

void SpreadingStepper::build_system() {
  const material::Material& m = s_.material;
  const double E = m.youngs_modulus(m.reference_temperature) * s_.youngs_modulus_scale;
  const double nu = m.poisson_ratio;
  // Plate, side walls, and a back wall behind the blade's start.
  const double back = s_.blade_shape == "roller" ? -2.0 * s_.roller_radius : -s_.blade_thickness;
  std::vector<dem::PlaneWall> walls{{{0, 0, 0}, {0, 0, 1}},
                                    {{0, 0, 0}, {0, 1, 0}},
                                    {{0, s_.plate_width, 0}, {0, -1, 0}},
                                    {{back, 0, 0}, {1, 0, 0}}};
  system_ = dem::System(dem::Particles{}, dem::ContactModel(s_.contact), walls, (1.0 - nu * nu) / E,
                        s_.gravity, s_.dt, s_.skin * s_.radii.r_max);
  dem::MovingWall blade;
  if (s_.blade_shape == "roller") {
    blade.shape = dem::MovingWallShape::cylinder;
    blade.radius = s_.roller_radius;
    blade.point = {-s_.roller_radius, 0, s_.roller_radius};
  } else {
    blade.shape = dem::MovingWallShape::prism;
    const double t = s_.blade_thickness, c = s_.blade_shape == "chamfer" ? s_.chamfer : 0.0, top = 1.0;
    blade.polygon_x = {-t, -c, 0.0, 0.0, -t};
    blade.polygon_z = {0.0, 0.0, c, top, top};
    if (c == 0.0) {
      blade.polygon_x = {-t, 0.0, 0.0, -t};
      blade.polygon_z = {0.0, 0.0, top, top};
    }
  }
  blade.offset = {0, 0, blade_height(0)};
  system_.set_moving_walls({blade});
}

void SpreadingStepper::start_phase(std::int32_t phase) {
  phase_ = phase;
  const double t = system_.time();
  phase_start_ = t;
  dem::MovingWall& blade = system_.moving_wall(0);
  blade.velocity = {};
  blade.spin = 0.0;
  if (phase == settle) {
    phase_end_ = t + s_.supply_settle_time;
  } else if (phase == spread) {
    blade.velocity = {s_.speed, 0, 0};
    blade.spin = s_.roller_spin;
    phase_end_ = t + travel() / s_.speed;
    force_sum_ = force_sum_z_ = force_max_ = 0.0;
    force_samples_ = 0;
  } else {
    phase_end_ = t + s_.rest_time;
  }
  spdlog::info("layer {}/{}: {} at t = {:.4g} s", layer_ + 1, s_.layers, phase_name(phase), t);
}

// The heap of the layer: a jittered lattice over the supply, above the previous layer, rained down.
void SpreadingStepper::begin_layer() {
  const material::Material& m = s_.material;
  const double E = m.youngs_modulus(m.reference_temperature) * s_.youngs_modulus_scale;
  const double rho = m.density(m.reference_temperature);
  const std::uint64_t seed = sc_.seed + 1000003ULL * static_cast<std::uint64_t>(layer_);
  feed_ = dem::sample_radii(s_.radii, s_.count, seed);
  dem::LatticeFill fill;
  const double z0 = layer_ == 0 ? 0.0 : blade_height(layer_ - 1) + 0.5 * s_.radii.r_max;
  fill.lo = {0.5 * s_.radii.r_max, 0, z0};
  const double spacing = 2.0 * s_.radii.r_max * (1.0 + fill.gap);
  const double per_level =
      std::floor((s_.supply_length - fill.lo.x) / spacing) * std::floor(s_.plate_width / spacing);
  const double levels = std::ceil(static_cast<double>(s_.count) / std::max(per_level, 1.0)) + 1.0;
  fill.hi = {s_.supply_length, s_.plate_width, z0 + levels * spacing};
  const auto x = dem::lattice_positions(fill, s_.radii.r_max, s_.count, seed);
  dem::Particles& p = system_.particles();
  const std::size_t first = p.size();
  for (std::size_t k = 0; k < s_.count; ++k) {
    p.add(x[k], feed_[k], rho, E, m.poisson_ratio, 0, false, s_.initial_temperature);
    p.id.back() = next_id_++;
    p.acceleration.back() = s_.gravity;
    layer_of_id_.push_back(layer_);
  }
  for (std::size_t i = first; i < p.size(); ++i) {
    p.enthalpy[i] = m.enthalpy(p.temperature[i]);
    p.state[i] = static_cast<std::uint8_t>(m.phase_from_enthalpy(p.enthalpy[i]));
  }
  system_.invalidate_neighbours();  // the contact history is dropped with the list (docs/spreading.md)
  dem::MovingWall& blade = system_.moving_wall(0);
  blade.offset = {0, 0, blade_height(layer_)};
  start_phase(settle);
}

// Measure the layer at rest, then the overflow: powder beyond the plate end is removed.
void SpreadingStepper::finish_layer() {
  const dem::Particles& p = system_.particles();
  std::vector<Vec3> x(p.position.begin(), p.position.begin() + static_cast<long>(p.free_count));
  std::vector<double> r(p.radius.begin(), p.radius.begin() + static_cast<long>(p.free_count));
  std::vector<std::int32_t> of(p.free_count);
  for (std::size_t i = 0; i < p.free_count; ++i) of[i] = layer_of(i);
  const LayerRegion region = layer_region(s_, layer_);
  const LayerMetrics m = measure_layer(x, r, of, layer_, feed_, region);
  LayerRecord rec = record_of(m, layer_, region);
  rec.blade_force_mean_x = force_samples_ > 0 ? force_sum_ / static_cast<double>(force_samples_) : 0.0;
  rec.blade_force_mean_z = force_samples_ > 0 ? force_sum_z_ / static_cast<double>(force_samples_) : 0.0;
  rec.blade_force_max = force_max_;
  rec.time = system_.time();
  records_.push_back(rec);
  write_layer_maps(opt_.out_dir, sc_, m, region, layer_);
  spdlog::info(
      "layer {}: packing {:.3f} (cumulative {:.3f}), coverage {:.3f}, Sa {:.3g} µm, D50 {:.3g}/{:.3g} µm",
      layer_ + 1, m.packing, m.packing_cumulative, m.coverage, m.sa * 1e6, m.layer.d50 * 1e6,
      m.feed.d50 * 1e6);
  std::vector<std::uint8_t> remove(p.size(), 0);
  for (std::size_t i = 0; i < p.free_count; ++i) remove[i] = p.position[i].x > s_.plate_length ? 1 : 0;
  system_.particles().erase_if(remove);
  system_.invalidate_neighbours();
}

bool SpreadingStepper::after_outputs() {
  if (system_.time() + 0.5 * system_.dt() < phase_end_) return false;
  if (phase_ == settle) {
    // The heap has settled when the powder's rms speed √(2 E_kin / M) is below supply.settle_speed
    // (checked every 100 steps after supply.settle_time), or at 3 supply.settle_time at the latest.
    if (system_.step_count() % 100 != 0) return false;
    const dem::Particles& p = system_.particles();
    double mass = 0.0;
    for (std::size_t i = 0; i < p.free_count; ++i) mass += p.mass[i];
    const double speed = std::sqrt(2.0 * system_.diagnostics().kinetic_energy / std::max(mass, 1e-300));
    const bool late = system_.time() >= phase_start_ + 3.0 * s_.supply_settle_time;
    if (speed > s_.supply_settle_speed && !late) return false;
    if (late)
      spdlog::warn(
          "layer {}: the heap did not settle below an rms speed of {:g} m/s in {:g} s ({:.3g} m/s); the "
          "blade starts",
          layer_ + 1, s_.supply_settle_speed, 3.0 * s_.supply_settle_time, speed);
    start_phase(spread);
  } else if (phase_ == spread) {
    start_phase(rest);
  } else {
    finish_layer();
    if (layer_ + 1 >= s_.layers) {
      done_ = 1;
      return true;
    }
    ++layer_;
    begin_layer();
  }
  return false;
}

io::Summary SpreadingStepper::summary(const LoopOutputs& out, long long, double) {
  const dem::Particles& p = system_.particles();
  const auto records = particle_records(p);
  io::write_file_atomic(opt_.out_dir / "particles.csv", io::format_particle_file(records));
  const double top = blade_height(std::max(0, layer_)) + 2.0 * s_.radii.r_max;
  const io::LammpsBox box{{0, 0, 0}, {s_.plate_length, s_.plate_width, top}};
  io::write_file_atomic(
      opt_.out_dir / "particles.data",
      io::format_lammps_data(records, s_.material.density(s_.material.reference_temperature), box));
  io::write_file_atomic(opt_.out_dir / "particles.dump",
                        io::format_lammps_dump(records, box, system_.step_count()));
  io::Summary s;
  describe_run(s, sc_, opt_);
  const long long steps = system_.step_count() - out.first_step;
  s.set("result.layers_done", static_cast<std::int64_t>(records_.size()));
  s.set("result.simulated_time", system_.time());
  s.set("result.steps", static_cast<std::int64_t>(steps));
  s.set("result.free_particles", p.free_count);
  s.set("result.max_overlap_ratio", system_.statistics().max_overlap_ratio);
  describe_layers(s, records_);
  s.set("timing.loop_seconds", out.loop_seconds);
  s.set("timing.total_seconds",
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count());
  // Particle-steps per second of this process's loop (the count of each step summed: it changes
  // from layer to layer).
  s.set("timing.particle_steps_per_second", out.loop_seconds > 0 ? particle_steps_ / out.loop_seconds : 0.0);
  write_layers_table(opt_.out_dir, sc_, s, records_);
  s.set("output.particles", "particles.csv");
  s.set("output.lammps_data", "particles.data");
  s.set("output.lammps_dump", "particles.dump");
  describe_series_outputs(s, sc_, opt_, out.frames, "spreading: " + sc_.title);
  return s;
}

}  // namespace

io::Summary run_spreading(const io::Scenario& sc, const RunOptions& opt) {
  return run_stepper<SpreadingStepper>(sc, opt);
}

}  // namespace slmsim::scenarios
