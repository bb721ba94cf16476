// One laser track over a powder layer on a plate (kind = "track"; issue 19; docs/track.md).
//
// Stages: 1. the body: the powder layer cut out of a DEM bed (layer.hpp, done by the reader) and the
// plate box, one lattice of node spacing h (otm::generate with the union's volume), each material
// point tagged with the particle it came from (−1: the plate); particles that touch (or lie within
// about h of each other or of the plate) share nodes and are joined from the start; 2. the
// thermo-mechanical OTM of otm_fusion (otm/tm_solver.hpp: Miehe solid blended into a viscous
// liquid, Nanson surface tension on the detected surface points, latent heats, gravity, vaporised
// points removed), Θ and u fixed at the plate's bottom, the plate below mechanics.rigid_below_z
// rigid; 3. the ray-traced beam (laser/heat_source.hpp) on the current points each step, along the
// straight track or the scan path of [beam]; 4. the time loop (time_loop.hpp) with the melt pool
// in series.csv, and at the end the solidified track in cross-sections (analysis.hpp):
// cross_sections.csv, track_points.csv, summary.json, and section.png / top_view.png made by
// tools/plot_track.py.
#include "slmsim/scenarios/track/runner.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <memory>
#include <numbers>
#include <utility>

#include "slmsim/io/solver_settings.hpp"
#include "slmsim/laser/heat_source.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/surface.hpp"
#include "slmsim/otm/tm_solver.hpp"
#include "slmsim/scenarios/otm_fusion/fusion_step.hpp"
#include "slmsim/scenarios/otm_summary.hpp"
#include "slmsim/scenarios/time_loop.hpp"
#include "slmsim/scenarios/track/analysis.hpp"
#include "slmsim/scenarios/track/layer.hpp"
#include "slmsim/scenarios/track/settings.hpp"

namespace slmsim::scenarios {

namespace {

// Resident and peak resident memory of this process (MiB), from /proc/self/status (0 if unknown).
void memory_mib(double& rss, double& peak) {
  rss = peak = 0.0;
  std::ifstream f("/proc/self/status");
  std::string key;
  while (f >> key) {
    double kb = 0;
    if (key == "VmRSS:" && f >> kb) rss = kb / 1024.0;
    if (key == "VmHWM:" && f >> kb) peak = kb / 1024.0;
  }
}

class TrackStepper final : public FixedStepper {
 public:
  TrackStepper(const io::Scenario& sc, const RunOptions& opt);

  // The columns of series.csv (one row per output.series_interval).
  std::vector<std::string> columns() const override {
    std::vector<std::string> c{"time", "beam_x", "beam_y"};
    FusionStep::append_ledger_columns(c);
    c.insert(c.end(), {"max_temperature", "liquid_points", "melted_points", "removed_points",
                       "kinetic_energy", "surface_energy", "pool_length", "pool_width", "pool_depth",
                       "pool_height", "newton_iterations", "substeps", "enlarge"});
    return c;
  }

  // One step: the rays on the points, then the implicit step (FusionStep); the series row with the
  // melt pool; the frame of the points still in the body.
  void advance() override;
  Frame frame() override;
  std::vector<double> row(double t) override;
  void visit(StateVisitor& v) override;  // the checkpoint
  std::string resumed_message() const override {
    return fmt::format("resumed at step {} (t = {:g} s), {} points removed", step_, solver_.time(),
                       solver_.removed_count());
  }
  std::string progress_note() override {
    double rss = 0, peak = 0;
    memory_mib(rss, peak);
    const Vec3 b = o_.beam.focal_point_at(time());
    return fmt::format("beam x {:.1f} um, T_max {:.0f} K, {} Newton/step, {:.0f} MiB", b.x * 1e6, tmax_step_,
                       core_.total.newton / std::max(1LL, step_), rss);
  }
  FailurePolicy on_failure(const Error& e) override { return core_.on_failure(e); }
  std::string failure_message(const Error& e, const std::filesystem::path& diagnostic,
                              const std::filesystem::path&) override {
    return core_.failure_message(step_, time(), e, diagnostic);
  }
  io::Summary summary(const LoopOutputs& out, long long steps_done, double failure_time) override;
  // A step takes seconds: the progress line may fall due after any step.
  void configure_progress(Progress& progress) override { progress.set_check_stride_log2(0); }

 private:
  bool gone(std::size_t p) const { return core_.gone(p); }
  double liquid_fraction(std::size_t p) const {
    return otm::liquid_fraction(f_.mechanics, d_.points.temperature[p]);
  }
  void analyse(io::Summary& s);

  const io::TrackSettings& k_;
  const io::OtmFusionSettings& f_;
  const io::OtmThermalSettings& o_;
  FusionStep core_;  // the body, solver, heat source, step and counters (otm_fusion/fusion_step.hpp)
  otm::Discretisation& d_ = core_.d;
  const std::size_t np_ = core_.np;
  otm::ThermoMechanicalSolver& solver_ = core_.solver;
  laser::HeatSource& source_ = core_.source;
  std::vector<std::int32_t> owner_;  // per point: index into k_.particles, −1 the plate
  std::vector<double> particle_id_;  // per point: the particle's id in the file, −1 the plate
  std::size_t surface_points_ = 0, plate_points_ = 0;
  double total_mass_ = 0.0;
  // Checkpointed statistics.
  std::vector<std::uint8_t> melted_;  // reached the solidus at some step
  std::vector<double> peak_;          // highest temperature of each point
  double max_temperature_ever_ = 0.0, tmax_step_ = 0.0;
};

void TrackStepper::visit(StateVisitor& v) {
  core_.visit_state(v);
  v.vector(melted_, np_);
  v.vector(peak_, np_);
  v(max_temperature_ever_);
  core_.visit_counters(v);
  v.outputs();
}

TrackStepper::TrackStepper(const io::Scenario& sc, const RunOptions& opt)
    : FixedStepper(sc, opt, "points", sc.settings<io::TrackSettings>().fusion.base.dt,
                   sc.settings<io::TrackSettings>().fusion.base.end_time),
      k_(sc.settings<io::TrackSettings>()),
      f_(k_.fusion),
      o_(f_.base),
      core_(f_, "track") {
  // Raw surface areas V_p/h: the union of many spheres and the plate has no closed-form area.
  if (f_.surface_tension) {
    solver_.detect_surface(f_.surface, 0.0, d_.spacing);
    for (const auto s : solver_.point_mechanics().surface) surface_points_ += s;
  }
  owner_ = track::point_owners(d_.points.positions, o_.body);
  particle_id_.resize(np_);
  for (std::size_t p = 0; p < np_; ++p) {
    particle_id_[p] = owner_[p] < 0 ? -1.0 : static_cast<double>(k_.particles[owner_[p]].id);
    plate_points_ += owner_[p] < 0 ? 1 : 0;
  }
  total_mass_ = d_.points.total_mass();
  melted_.assign(np_, 0);
  peak_ = d_.points.temperature;
  spdlog::info(
      "track: {} particles of the layer (D50 {:.1f} um), h = {:.2f} um: {} points ({} in the plate), "
      "{} nodes, {} unknowns",
      k_.particles.size(), k_.d50 * 1e6, d_.spacing * 1e6, np_, plate_points_, core_.nn, solver_.dof_count());
}

void TrackStepper::advance() {
  core_.heat(step_, time());
  core_.solve();
  ++step_;
  const double tmax = core_.mark_melted(melted_);
  for (std::size_t p = 0; p < np_; ++p) peak_[p] = std::max(peak_[p], d_.points.temperature[p]);
  tmax_step_ = tmax;
  max_temperature_ever_ = std::max(max_temperature_ever_, tmax);
}

std::vector<double> TrackStepper::row(double t) {
  double tmax = -1e300;
  std::size_t liquid = 0, nm = 0;
  std::vector<std::uint8_t> is_liquid(np_, 0);
  for (std::size_t p = 0; p < np_; ++p) {
    nm += melted_[p];
    if (gone(p)) continue;
    tmax = std::max(tmax, d_.points.temperature[p]);
    is_liquid[p] = liquid_fraction(p) > 0.0 ? 1 : 0;
    liquid += is_liquid[p];
  }
  const auto pool = track::measure_pool(d_.points.positions, is_liquid, solver_.removed(), d_.spacing);
  const Vec3 b = o_.beam.focal_point_at(t);
  std::vector<double> r{t, b.x, b.y};
  core_.append_ledger(r);
  r.insert(r.end(),
           {tmax, static_cast<double>(liquid), static_cast<double>(nm),
            static_cast<double>(solver_.removed_count()), solver_.kinetic_energy(), solver_.surface_energy(),
            pool.length, pool.width, pool.depth, pool.height, static_cast<double>(core_.row.newton),
            static_cast<double>(core_.row.substeps), solver_.enlarge()});
  core_.row = {};
  return r;
}

// Frames show the points still in the body; particle_id says where a point came from (−1: the plate).
Frame TrackStepper::frame() {  // views of the state (FusionStep::frame): streamed, not copied
  Frame f = core_.frame();
  f.vector("velocity", [this](std::size_t p) {  // interpolated from the nodes
    Vec3 u{0.0, 0.0, 0.0};
    const auto& sf = solver_.shape();
    const auto& v = solver_.velocities();
    if (p < sf.size())
      for (std::size_t k = sf.offsets[p]; k < sf.offsets[p + 1]; ++k)
        for (int c = 0; c < 3; ++c) u[c] += sf.values[k] * v[sf.nodes[k]][c];
    return u;
  });
  f.values("particle_id", particle_id_, true);
  f.scalar(
      "melted", [this](std::size_t p) { return static_cast<double>(melted_[p]); }, true);
  f.values("peak_temperature", peak_);
  core_.add_surface(f);
  core_.add_displacement(f);
  f.values("absorbed_energy", core_.absorbed_per_point);
  return f;
}

// The final measures of the solidified track (analysis.hpp) and its files.
void TrackStepper::analyse(io::Summary& s) {
  const double h = d_.spacing;
  const auto m = track::measure_track(d_.points.positions, melted_, solver_.removed(), h, k_.track_start,
                                      k_.track_end, k_.section_interval, 0.5 * k_.plate_width);
  s.set("result.track.sections", m.sections.size());
  s.set("result.track.section_interval", k_.section_interval);
  s.set("result.track.width_mean", m.width_mean);
  s.set("result.track.width_std", m.width_std);
  s.set("result.track.height_mean", m.height_mean);
  s.set("result.track.height_std", m.height_std);
  s.set("result.track.penetration_mean", m.penetration_mean);
  s.set("result.track.penetration_std", m.penetration_std);
  s.set("result.track.contact_angle_mean_deg", m.contact_angle_mean);
  s.set("result.track.contact_angle_std_deg", m.contact_angle_std);
  s.set("result.track.contact_angle_sections", m.contact_angle_sections);
  s.set("result.track.bead_fraction", m.bead_fraction);
  s.set("result.track.bead_segments", m.bead_segments);
  // Continuity along x: the connected bodies of solidified track above the plate (analysis.hpp).
  const auto& c = m.continuity;
  s.set("result.track.continuity", c.verdict);
  s.set("result.track.beads", c.beads.size());
  s.set("result.track.gaps", c.gaps.size());
  s.set("result.track.gap_length", c.gap_length);
  s.set("result.track.satellites", c.satellites);
  double longest = 0.0;
  for (const auto& b : c.beads) longest = std::max(longest, b.x_max - b.x_min);
  s.set("result.track.longest_bead", longest);
  std::string beads = "kind,x_min,x_max,points\n";
  for (const auto& b : c.beads) beads += fmt::format("bead,{:.9g},{:.9g},{}\n", b.x_min, b.x_max, b.points);
  for (const auto& [a, b] : c.gaps) beads += fmt::format("gap,{:.9g},{:.9g},0\n", a, b);
  io::write_file_atomic(opt_.out_dir / "beads.csv", beads);
  s.set("output.beads", "beads.csv");
  const auto fused = track::count_fused(owner_, k_.particles.size(), melted_, d_.points.mass);
  s.set("result.particles.total", k_.particles.size());
  s.set("result.particles.fully_fused", fused.fully);
  s.set("result.particles.partly_fused", fused.partly);
  s.set("result.particles.not_fused", fused.none);
  io::write_file_atomic(opt_.out_dir / "cross_sections.csv", track::sections_csv(m));
  // The points at the end (for the top view): position, where they came from, whether they melted.
  std::string pts = "x,y,z,particle_id,melted,peak_temperature\n";
  for (std::size_t p = 0; p < np_; ++p)
    if (!gone(p))
      pts += fmt::format("{:.9g},{:.9g},{:.9g},{:g},{:d},{:.6g}\n", d_.points.positions[p].x,
                         d_.points.positions[p].y, d_.points.positions[p].z, particle_id_[p], melted_[p],
                         peak_[p]);
  io::write_file_atomic(opt_.out_dir / "track_points.csv", pts);
  s.set("output.cross_sections", "cross_sections.csv");
  s.set("output.track_points", "track_points.csv");
  if (sc_.output.plot && run_plot_tool("plot_track.py", opt_.out_dir / "cross_sections.csv",
                                       opt_.out_dir / "section.png", "track: " + sc_.title)) {
    s.set("output.section_plot", "section.png");
    s.set("output.top_view_plot", "top_view.png");
  }
}

io::Summary TrackStepper::summary(const LoopOutputs& out, long long steps_done, double failure_time) {
  const auto& L = solver_.ledger();
  const laser::HeatSourceLedger H = source_.ledger();
  io::Summary s;
  core_.summarise(s, sc_, opt_, steps_done, failure_time);  // ledgers, counts, Newton (fusion_step.hpp)
  s.set("layer.particles_in_file", k_.counts.in_file);
  s.set("layer.wall_particles", k_.counts.walls);
  s.set("layer.removed_above_layer", k_.counts.above_layer);
  s.set("layer.left_out_outside_box", k_.counts.outside_box);
  s.set("layer.particles", k_.counts.kept);
  s.set("layer.d50", k_.d50);
  s.set("layer.thickness", k_.layer_thickness);
  s.set("discretisation.points_per_d50", k_.d50 > 0 ? k_.d50 / d_.spacing : 0.0);
  s.set("discretisation.plate_points", plate_points_);
  s.set("discretisation.particle_points", np_ - plate_points_);
  s.set("discretisation.surface_points", surface_points_);
  s.set("discretisation.plate_length", k_.plate_length);
  s.set("discretisation.plate_width", k_.plate_width);
  s.set("discretisation.plate_depth", k_.plate_depth);
  // Mass ledger: what left the body is booked as evaporated (the Hertz-Knudsen-Langmuir flux that
  // shrinks the surface points' masses), vaporised (the rest of a removed point) or ejected; the nodal
  // masses (Σ_a M_a = Σ_p m_p Σ_a N_a) check the partition of unity after removals.
  double alive_mass = 0.0, nodal_mass = 0.0;
  for (std::size_t p = 0; p < np_; ++p)
    if (!gone(p)) alive_mass += d_.points.mass[p];
  for (double m : solver_.nodal_mass()) nodal_mass += m;
  const double left = L.evaporated_mass + L.vaporised_mass + L.ejected_mass;
  const std::pair<const char*, double> mass_ledger[] = {
      {"mass.initial", total_mass_},
      {"mass.in_body", alive_mass},
      {"mass.nodal", nodal_mass},
      {"mass.vaporised", L.vaporised_mass},
      {"mass.ejected", L.ejected_mass},
      {"mass.evaporated", L.evaporated_mass},
      {"mass.balance_error_relative", (alive_mass + left - total_mass_) / total_mass_},
      {"mass.nodal_error_relative", (nodal_mass - alive_mass) / total_mass_}};
  for (const auto& [key, value] : mass_ledger) s.set(key, value);
  // The rays' ledger against the solver's: what the laser emitted = what the solver booked absorbed +
  // what left the domain or is still in flight.
  s.set("energy.laser_balance_error", H.emitted - (L.absorbed + H.escaped + H.cut_off + H.in_flight));
  s.set("energy.absorptivity", H.emitted > 0 ? L.absorbed / H.emitted : 0.0);
  s.set("result.max_temperature", max_temperature_ever_);
  std::size_t nm = 0;
  for (auto v : melted_) nm += v;
  s.set("result.melted_points", nm);
  s.set("result.vaporised_mass", L.vaporised_mass);
  s.set("result.ejected_mass", L.ejected_mass);
  analyse(s);
  double rss = 0, peak = 0;
  memory_mib(rss, peak);
  core_.finish_summary(s, sc_, opt_, out.frames, steps_done,
                       {{"memory_mib", rss}, {"peak_memory_mib", peak}});
  return s;
}

}  // namespace

io::Summary run_track(const io::Scenario& sc, const RunOptions& opt) {
  return run_stepper<TrackStepper>(sc, opt);
}

}  // namespace slmsim::scenarios
