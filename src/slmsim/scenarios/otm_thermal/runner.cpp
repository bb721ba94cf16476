// Meshfree OTM thermal solver heated by a laser (thesis §4.1–4.4, Table 1).
//
// Stages: 1. discretise the body (lattice nodes, material points with exact volumes) and build
// the LME shape functions, 2. the heat source (laser/heat_source.hpp): rays absorbed in the material
// points' detection spheres (eq. 55–57; with rays.surface = "indicator" only the surface points of
// the LME indicator, reflecting at the plane of their normal; optionally the §5 spreading) or the
// volumetric Beer–Lambert source on the points (eq. 5–10),
// 3. the time loop (time_loop.hpp): laser power per point -> implicit thermal step (Newton, CG),
// 4. outputs: VTU of the material points, CSV energy ledger, summary.json (Table 1 quantities).
// Checkpoints (issue 7): nodal/point temperatures, the solver ledger, rays in flight, the
// runner's counters and the output series; the discretisation is rebuilt from the scenario.
// A failed Newton solve stops the run (status 3) after writing a series row, diagnostic.vtu and
// a checkpoint of the failing state.
#include "slmsim/scenarios/otm_thermal/runner.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <numbers>

#include "slmsim/io/solver_settings.hpp"
#include "slmsim/laser/heat_source.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/lme.hpp"
#include "slmsim/otm/surface_indicator.hpp"
#include "slmsim/otm/thermal_solver.hpp"
#include "slmsim/scenarios/otm_summary.hpp"
#include "slmsim/scenarios/otm_thermal/settings.hpp"
#include "slmsim/scenarios/time_loop.hpp"

namespace slmsim::scenarios {

namespace {

class ThermalStepper final : public FixedStepper {
 public:
  ThermalStepper(const io::Scenario& sc, const RunOptions& opt);

  std::vector<std::string> columns() const override {
    return {"time",         "emitted",         "absorbed",         "stored_change",   "dirichlet",
            "imbalance",    "max_temperature", "mean_temperature", "min_temperature", "newton_iterations",
            "cg_iterations"};
  }

  void advance() override;
  std::vector<double> row(double t) override {
    // After a failed step its iterations count in the row (not in the checkpointed counters).
    const int newton = newton_row_ + (failed_ ? failed_rep_.newton_iterations : 0);
    const int cg = cg_row_ + (failed_ ? failed_rep_.linear_iterations : 0);
    const auto st = stats();
    max_temperature_ever_ = std::max(max_temperature_ever_, st[0]);
    const auto& L = solver_.ledger();
    if (!failed_) newton_row_ = cg_row_ = 0;
    return {t,
            source_.ledger().emitted,
            L.absorbed,
            L.stored,
            L.dirichlet,
            L.imbalance(),
            st[0],
            st[1],
            st[2],
            static_cast<double>(newton),
            static_cast<double>(cg)};
  }
  Frame frame() override;
  Frame diagnostic_frame() override {
    Frame f{d_.points.positions, {}};
    f.values("temperature", d_.points.temperature);
    f.values("absorbed_energy", absorbed_per_point_);
    return f;
  }
  void visit(StateVisitor& v) override {
    v.check(np_, "material points");
    v.object(solver_);
    v.object(source_);
    v(uncorrected_power_max_, correction_max_, max_temperature_ever_, last_above_solidus_, equilibrium_time_,
      beam_end_, newton_total_, cg_total_, newton_max_, newton_row_, cg_row_);
    v.vector(absorbed_per_point_, np_);
    v.vector(source_.spreading().pending(), source_.spreading().pending().size());
    v.outputs();
  }
  std::string resumed_message() const override {
    return fmt::format("resumed at step {} (t = {:g} s), {} rays in flight", step_, time(),
                       source_.live_rays());
  }
  std::string progress_note() override { return fmt::format("T_max {:.0f} K", max_temperature_ever_); }
  FailurePolicy on_failure(const Error&) override { return {true, true, false}; }
  std::string failure_message(const Error&, const std::filesystem::path& diagnostic,
                              const std::filesystem::path& checkpoint) override {
    const auto& rep = failed_rep_;
    return fmt::format(
        "otm_thermal: step {} (t = {:g} s … {:g} s): Newton did not converge in {} iterations: temperature "
        "correction max |ΔΘ| = {:g} K (tolerance {:g} K), energy residual max |R| = {:g} W at node {} (Θ = "
        "{:g} "
        "K); the failing state is in {} and {}",
        step_ + 1, time(), time() + o_.dt, rep.newton_iterations, rep.max_temperature_change,
        o_.solver.temperature_tolerance, rep.residual, rep.worst_node, d_.nodes.temperature[rep.worst_node],
        diagnostic.string(), checkpoint.string());
  }
  io::Summary summary(const LoopOutputs& out, long long steps_done, double failure_time) override;

 private:
  void set_up_source();
  std::array<double, 3> stats() const {
    double tmax = -1e300, tmin = 1e300, tm = 0.0;
    for (std::size_t p = 0; p < np_; ++p) {
      tmax = std::max(tmax, d_.points.temperature[p]);
      tmin = std::min(tmin, d_.points.temperature[p]);
      tm += d_.points.mass[p] * d_.points.temperature[p];
    }
    return {tmax, tm / total_mass_, tmin};
  }

  const io::OtmThermalSettings& o_;
  const RunClock clock_;
  otm::Discretisation d_;
  otm::ShapeFunctions sf_;
  otm::ThermalSolver solver_;
  std::size_t np_, fixed_ = 0;
  double total_mass_ = 0.0, initial_stored_ = 0.0;
  laser::HeatSource source_;
  // Consolidation (thesis §4.3): the last time a material point was at or above the solidus.
  double solidus_;
  // rays.surface = "indicator": the absorbers are the surface points only (ids in point order),
  // with the indicator normals; the tracer's energies are scattered back to the points.
  otm::IndicatorSurface indicator_;
  std::vector<std::uint32_t> surface_ids_;
  std::vector<Vec3> surface_centres_, surface_normals_;
  std::vector<double> radii_, equivalent_, surface_radii_, surface_volumes_, power_, absorbed_per_point_;
  // Statistics (checkpointed).
  double uncorrected_power_max_ = 0.0, correction_max_ = 1.0, max_temperature_ever_ = 0.0;
  double last_above_solidus_ = -1.0;
  // Equilibrium (Fig. 18): the first time after the beam's last energy at which max − min Θ_p ≤ tol.
  double equilibrium_time_ = -1.0;
  double beam_end_ = 0.0;  // time of the last step with beam energy
  int newton_total_ = 0, cg_total_ = 0, newton_max_ = 0, newton_row_ = 0, cg_row_ = 0;
  double seconds_laser_ = 0, seconds_thermal_ = 0;
  bool failed_ = false;
  otm::StepReport failed_rep_;
};

ThermalStepper::ThermalStepper(const io::Scenario& sc, const RunOptions& opt)
    : FixedStepper(sc, opt, "points", sc.settings<io::OtmThermalSettings>().dt,
                   sc.settings<io::OtmThermalSettings>().end_time),
      o_(sc.settings<io::OtmThermalSettings>()),
      d_(otm::generate(o_.body, o_.generator)),
      sf_(otm::build_shape_functions(d_.points.positions, d_.nodes.positions, d_.spacing, o_.lme)),
      solver_(d_, sf_, o_.material, o_.solver),
      np_(d_.points.size()),
      source_(o_.source, o_.rays, o_.volumetric),
      solidus_(o_.material.melting_temperature - 0.5 * o_.material.melting_interval) {
  if (o_.dirichlet)
    for (std::size_t a = 0; a < d_.nodes.size(); ++a)
      if (d_.nodes.positions[a].z <= o_.dirichlet_below_z) {
        solver_.fix_node(a, o_.dirichlet_temperature);
        ++fixed_;
      }
  total_mass_ = d_.points.total_mass();
  initial_stored_ = solver_.stored_energy();
  set_up_source();
  power_.resize(np_);
  absorbed_per_point_.assign(np_, 0.0);
  solver_.set_throw_on_failure(false);
}

void ThermalStepper::set_up_source() {
  radii_.assign(np_, o_.detection_radius);
  equivalent_.resize(np_);
  for (std::size_t p = 0; p < np_; ++p)
    equivalent_[p] = std::cbrt(3.0 * d_.points.volume[p] / (4.0 * std::numbers::pi));
  if (!source_.rays()) {
    source_.set_absorbers({d_.points.positions, equivalent_, d_.points.volume});
    return;
  }
  if (o_.ray_surface == "indicator") {
    indicator_ = otm::indicator_surface(sf_, d_.points.volume, d_.nodes.size(), {o_.surface_threshold});
    for (std::size_t p = 0; p < np_; ++p)
      if (indicator_.surface[p]) {
        surface_ids_.push_back(static_cast<std::uint32_t>(p));
        surface_centres_.push_back(d_.points.positions[p]);
        surface_normals_.push_back(indicator_.normal[p]);
        surface_radii_.push_back(o_.detection_radius);
        surface_volumes_.push_back(d_.points.volume[p]);
      }
    if (surface_ids_.empty())
      throw Error(fmt::format(
          "otm_thermal: no surface point has |∇c| h > rays.surface_threshold = {:g} (largest {:g}); lower "
          "the "
          "threshold",
          o_.surface_threshold, *std::max_element(indicator_.strength.begin(), indicator_.strength.end())));
    spdlog::info("ray surface: {} of {} material points (|∇c| h > {:g})", surface_ids_.size(), np_,
                 o_.surface_threshold);
    source_.set_absorbers({surface_centres_, surface_radii_, surface_volumes_, surface_normals_},
                          surface_ids_, np_);
  } else {
    source_.set_absorbers({d_.points.positions, radii_, d_.points.volume});
  }
  // §5 smoothing of the ray source (off by default): spatial spread over the points within
  // spread_radius, then temporal spread over spread_steps steps.
  source_.set_spreading(laser::SourceSpreading(d_.points.positions, d_.points.volume, o_.spread_radius,
                                               static_cast<std::size_t>(o_.spread_steps)));
}

void ThermalStepper::advance() {
  const double t = time();
  auto t0 = std::chrono::steady_clock::now();
  const auto since = [](auto start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const laser::DepositReport dep = source_.deposit(o_.beam, step_, t, o_.dt, power_);
  if (dep.evaluated) {
    uncorrected_power_max_ = std::max(uncorrected_power_max_, dep.uncorrected_power);
    correction_max_ = std::max(correction_max_, dep.correction_factor);
  }
  for (std::size_t p = 0; p < np_; ++p) absorbed_per_point_[p] += power_[p] * o_.dt;
  seconds_laser_ += since(t0);
  t0 = std::chrono::steady_clock::now();
  const auto rep = solver_.step(o_.dt, power_);
  seconds_thermal_ += since(t0);
  if (!rep.converged) {
    failed_ = true;
    failed_rep_ = rep;
    throw Error("otm_thermal: Newton did not converge", ErrorKind::physics);
  }
  newton_total_ += rep.newton_iterations;
  newton_max_ = std::max(newton_max_, rep.newton_iterations);
  cg_total_ += rep.linear_iterations;
  newton_row_ += rep.newton_iterations;
  cg_row_ += rep.linear_iterations;
  ++step_;
  const double t1 = time();
  const double tmax_now = stats()[0];
  max_temperature_ever_ = std::max(max_temperature_ever_, tmax_now);
  if (tmax_now >= solidus_) last_above_solidus_ = t1;
  if (o_.beam.energy(t, t + o_.dt) > 0.0) {
    beam_end_ = t1;
    equilibrium_time_ = -1.0;
  } else if (equilibrium_time_ < 0.0) {
    const auto st_now = stats();
    if (st_now[0] - st_now[2] <= o_.equilibrium_tolerance) equilibrium_time_ = t1;
  }
}

// Every field is a getter into the state: the frame is streamed, not copied.
Frame ThermalStepper::frame() {
  Frame f{d_.points.positions, {}};
  const auto& T = d_.points.temperature;
  f.values("temperature", T);
  f.values("volume", d_.points.volume);
  f.values("absorbed_energy", absorbed_per_point_);
  f.scalar(
      "phase",
      [this, &T](std::size_t p) {
        return static_cast<double>(o_.material.phase_from_enthalpy(o_.material.enthalpy(T[p])));
      },
      true);
  f.scalar("liquid_fraction",
           [this, &T](std::size_t p) { return o_.material.liquid_fraction(o_.material.enthalpy(T[p])); });
  if (!surface_ids_.empty()) {
    f.scalar(
        "surface", [this](std::size_t p) { return static_cast<double>(indicator_.surface[p]); }, true);
    f.vector("surface_normal", [this](std::size_t p) { return indicator_.normal[p]; });
  }
  return f;
}

// The summary: Table 1 quantities and the energy ledger.
io::Summary ThermalStepper::summary(const LoopOutputs& out, long long steps_done, double) {
  const auto& L = solver_.ledger();
  const laser::HeatSourceLedger H = source_.ledger();
  const auto st = stats();
  const double h0 = initial_stored_ / total_mass_;  // mean specific enthalpy at the start
  const double analytical =
      o_.material.temperature_from_enthalpy(h0 + (L.absorbed + L.dirichlet) / total_mass_);
  const bool rays = source_.rays();
  io::Summary s;
  describe_run(s, sc_, opt_);
  s.set("discretisation.nodes", d_.nodes.size());
  s.set("discretisation.material_points", np_);
  s.set("discretisation.spacing", d_.spacing);
  s.set("discretisation.body_volume", d_.body_volume);
  s.set("discretisation.volume_sum", d_.points.total_volume());
  s.set("discretisation.mass", total_mass_);
  s.set("discretisation.support_radius", sf_.support_radius);
  s.set("discretisation.mean_neighbours", static_cast<double>(sf_.nodes.size()) / static_cast<double>(np_));
  s.set("discretisation.dirichlet_nodes", fixed_);
  s.set("energy.emitted", H.emitted);
  s.set("energy.absorbed", L.absorbed);
  s.set("energy.reflected_out", H.escaped + H.cut_off);
  s.set("energy.in_flight", H.in_flight);
  s.set("energy.spread_pending", source_.spreading().pending_energy());  // detected, not yet deposited
  if (rays) {
    s.set("result.ray_surface", o_.ray_surface);
    s.set("result.ray_absorbers",
          static_cast<std::int64_t>(surface_ids_.empty() ? np_ : surface_ids_.size()));
    if (!surface_ids_.empty()) s.set("result.surface_threshold", o_.surface_threshold);
    s.set("result.spread_steps", static_cast<std::int64_t>(o_.spread_steps));
    s.set("result.spread_radius", o_.spread_radius);
  }
  s.set("energy.stored_change", L.stored);
  s.set("energy.dirichlet", L.dirichlet);
  s.set("energy.balance_error", L.imbalance());
  s.set("energy.balance_error_relative", L.absorbed > 0 ? L.imbalance() / L.absorbed : 0.0);
  if (rays) s.set("energy.laser_ledger_relative_imbalance", source_.relative_imbalance());
  if (!rays) {
    s.set("energy.volumetric_uncorrected_power", uncorrected_power_max_);
    s.set("energy.volumetric_correction_factor", correction_max_);
  }
  s.set("result.source", o_.source);
  s.set("result.analytical_end_temperature", analytical);
  s.set("result.end_temperature", st[1]);
  s.set("result.end_temperature_min", st[2]);
  s.set("result.end_temperature_max", st[0]);
  s.set("result.end_temperature_relative_error", (st[1] - analytical) / analytical);
  s.set("result.max_temperature", max_temperature_ever_);
  // Consolidation time: until the last material point is below the solidus (Θ_m − ΔΘ/2) for good;
  // 0 if nothing melted; −1 if a point is still at or above it at the end.
  const bool consolidated = st[0] < solidus_;
  s.set("result.melted", last_above_solidus_ >= 0.0);
  s.set("result.consolidated", consolidated);
  s.set("result.consolidation_time", !consolidated ? -1.0 : std::max(last_above_solidus_, 0.0));
  s.set("result.beam_end_time", beam_end_);
  // Time to equilibrium after the beam's end (Fig. 18); −1 if not reached.
  s.set("result.equilibrium_time", equilibrium_time_ < 0.0 ? -1.0 : equilibrium_time_ - beam_end_);
  s.set("result.end_temperature_spread", st[0] - st[2]);
  if (rays) {
    s.set("result.rays_per_set", static_cast<std::int64_t>(o_.rays.rays_per_set));
    s.set("result.rays_per_second", static_cast<double>(o_.rays.rays_per_set) / o_.rays.set_interval);
    s.set("result.set_interval_over_dt", o_.rays.set_interval / o_.dt);
    s.set("result.rays_emitted", static_cast<std::int64_t>(source_.rays_emitted()));
  }
  s.set("result.steps", static_cast<std::int64_t>(steps_done));
  s.set("result.newton_iterations", newton_total_);
  s.set("result.max_newton_iterations", newton_max_);
  s.set("result.cg_iterations", cg_total_);
  finish_otm_summary(
      s, sc_, opt_, out.frames, steps_done, o_.solver.linear, solver_, clock_,
      {{"laser_seconds", seconds_laser_},
       {"thermal_seconds", seconds_thermal_},
       {"per_step_thermal", seconds_thermal_ / static_cast<double>(std::max(steps_done, 1LL))}});
  return s;
}

}  // namespace

io::Summary run_otm_thermal(const io::Scenario& sc, const RunOptions& opt) {
  return run_stepper<ThermalStepper>(sc, opt);
}

}  // namespace slmsim::scenarios
