// Free liquid drops under surface tension with the implicit thermo-mechanical OTM solver, isothermal
// above the liquidus (issue 6; docs/otm_mechanics.md "Surface tension", docs/scenarios.md).
//
// Stages: 1. discretise one sphere (optionally started with the l = 2 potential flow
// v = ε (x, y, −2z)/t_c), a cube, or two overlapping/touching spheres; Nanson surface energy on the
// detected surface points, areas calibrated to the exact body area; 2. implicit steps (halved on a
// Newton failure) in the time loop (time_loop.hpp); 3. outputs: VTU/PVD of the points, series.csv
// (energies, volume, principal second moments, equivalent radii, the l = 2 shape measure),
// summary.json with the oracle figures (Laplace pressure vs 2γ/R, l = 2 period vs Rayleigh's, final
// equivalent radius vs the merged sphere's, volume change).
#include "slmsim/scenarios/otm_droplet/runner.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <numbers>

#include "slmsim/io/solver_settings.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/surface.hpp"
#include "slmsim/otm/tm_solver.hpp"
#include "slmsim/scenarios/otm_droplet/settings.hpp"
#include "slmsim/scenarios/otm_summary.hpp"
#include "slmsim/scenarios/time_loop.hpp"

namespace slmsim::scenarios {

namespace {

constexpr double pi = std::numbers::pi;

struct Shape {
  Vec3 centroid{0, 0, 0};
  Eigen::Vector3d moments = Eigen::Vector3d::Zero();  // principal second moments per unit mass, ascending
  double l2 = 0.0;  // ⟨r_ax² − r_⊥²/2⟩ about the centroid along the body's axis (z; x for two drops)
};

Shape shape_of(const otm::MaterialPoints& p, int axis) {
  Shape s;
  double m = 0.0;
  for (std::size_t q = 0; q < p.size(); ++q) {
    s.centroid += p.mass[q] * p.positions[q];
    m += p.mass[q];
  }
  s.centroid = s.centroid / m;
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (std::size_t q = 0; q < p.size(); ++q) {
    const Vec3 r = p.positions[q] - s.centroid;
    const Eigen::Vector3d v(r.x, r.y, r.z);
    I += p.mass[q] * v * v.transpose();
  }
  I /= m;
  s.l2 = I(axis, axis) - 0.5 * (I.trace() - I(axis, axis));
  s.moments = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
  return s;
}

double radius_of_moments(const Shape& s) { return std::sqrt(5.0 / 3.0 * s.moments.sum()); }

class DropletStepper final : public FixedStepper {
 public:
  DropletStepper(const io::Scenario& sc, const RunOptions& opt)
      : FixedStepper(sc, opt, "points", sc.settings<io::OtmDropletSettings>().dt,
                     sc.settings<io::OtmDropletSettings>().end_time, true),
        o_(sc.settings<io::OtmDropletSettings>()),
        d_(otm::generate(o_.body, o_.generator)),
        np_(d_.points.size()),
        nn_(d_.nodes.size()),
        solver_(d_, o_.material, o_.mechanics, o_.tm) {
    // Surface, initial velocity.
    exact_area_ = otm::body_surface_area(o_.body);
    solver_.detect_surface(o_.surface, exact_area_, d_.spacing / o_.generator.points_per_edge);
    for (const auto s : solver_.point_mechanics().surface) surface_points_ += s;
    if (o_.l2_velocity != 0.0) {
      const double rate = o_.l2_velocity / o_.capillary_time;
      for (std::size_t a = 0; a < nn_; ++a) {
        const Vec3 x = d_.nodes.positions[a];
        solver_.velocities()[a] = rate * Vec3{x.x, x.y, -2.0 * x.z};
      }
    }
    axis_ = o_.shape == "two_spheres" ? 0 : 2;
    gamma_ = otm::surface_tension(o_.mechanics, o_.temperature);
    v0_ = d_.points.total_volume();
    m0_ = d_.points.total_mass();
    // The sphere of the body's (initial) volume: the end state of any of the shapes.
    r_final_ = std::cbrt(3.0 * v0_ / (4.0 * pi));
    initial_positions_ = d_.points.positions;
    e_surface0_ = solver_.surface_energy();
    l2_start_ = shape_of(d_.points, axis_).l2;
  }

  std::vector<std::string> columns() const override {
    return {"time",       "kinetic_energy", "surface_energy",    "total_energy",   "volume",
            "moment_1",   "moment_2",       "moment_3",          "radius_moments", "radius_volume",
            "l2_measure", "mean_pressure",  "newton_iterations", "reseeds"};
  }

  // One step; a Newton failure leaves the state untouched, so the step is split in two
  // (recursively, time.max_halvings deep); a failure of the update after a converged step is final.
  void advance() override {
    step_with_halving<otm::TmStateError>(
        o_.dt, 0, o_.max_halvings,
        [&](double dt, int) {
          const auto rep = solver_.step(dt);
          newton_total_ += rep.newton_iterations;
          newton_row_ += rep.newton_iterations;
          newton_max_ = std::max(newton_max_, rep.newton_iterations);
          cuts_ += rep.line_search_cuts;
          solve_seconds_.add(rep);
          ++substeps_;
        },
        [&](const Error& e, double dt) {
          spdlog::debug("otm_droplet: t = {:g} s: {}; splitting the step of {:g} s", solver_.time(), e.what(),
                        dt);
          ++halvings_;
        },
        [](const Error&, double) { return false; });
    const long long s = step_++;
    // l = 2 period from the zero crossings of the shape measure (the sphere starts at ≈ 0 and
    // crosses it at T/2 and T); its first extremum is the largest deformation.
    const double t1 = time();
    const double l2 = shape_of(d_.points, axis_).l2 - l2_start_;
    if (s > 0 && (l2 > 0) != (l2_prev_ > 0)) crossings_.push_back(t1 - o_.dt * l2 / (l2 - l2_prev_));
    if (crossings_.empty() && std::abs(l2) > std::abs(l2_extreme_)) l2_extreme_ = l2;
    l2_prev_ = l2;
  }

  std::vector<double> row(double t) override {
    const Shape s = shape_of(d_.points, axis_);
    std::vector<double> r{t,
                          solver_.kinetic_energy(),
                          solver_.surface_energy(),
                          solver_.kinetic_energy() + solver_.surface_energy(),
                          d_.points.total_volume(),
                          s.moments(0),
                          s.moments(1),
                          s.moments(2),
                          radius_of_moments(s),
                          radius_of_volume(),
                          s.l2,
                          solver_.mean_pressure(),
                          static_cast<double>(newton_row_),
                          static_cast<double>(solver_.reseed_count())};
    newton_row_ = 0;
    return r;
  }

  Frame frame() override {
    // Getters into the state: the frame is streamed, not copied.
    Frame f{d_.points.positions, {}};
    f.scalar("pressure",
             [this](std::size_t p) { return -solver_.point_mechanics().cauchy[p].trace() / 3.0; });
    f.scalar(
        "surface",
        [this](std::size_t p) { return static_cast<double>(solver_.point_mechanics().surface[p]); }, true);
    f.vector("displacement",
             [this](std::size_t p) { return d_.points.positions[p] - initial_positions_[p]; });
    f.vector("velocity", [this](std::size_t p) {
      const auto& sf = solver_.shape();
      Vec3 v{0, 0, 0};
      for (std::size_t k = sf.offsets[p]; k < sf.offsets[p + 1]; ++k)
        v += sf.values[k] * solver_.velocities()[sf.nodes[k]];
      return v;
    });
    f.values("volume", d_.points.volume);
    return f;
  }

  // Checkpoints at step boundaries (a resumed run continues bit-identically).
  void visit(StateVisitor& v) override {
    v.check(np_, "material points");
    v.object(solver_);
    v.vector(crossings_);
    v(l2_prev_, l2_extreme_, newton_total_, newton_max_, cuts_, newton_row_, substeps_, halvings_);
    v.outputs();
  }
  std::string resumed_message() const override {
    return fmt::format("resumed at step {} (t = {:g} s), {} re-seedings so far", step_, solver_.time(),
                       solver_.reseed_count());
  }
  std::string progress_note() override {
    return fmt::format("E_s/E_s0 {:.4f}, {} Newton/step", solver_.surface_energy() / e_surface0_,
                       newton_total_ / std::max(1LL, step_));
  }
  FailurePolicy on_failure(const Error&) override { return {false, false, true}; }
  std::string failure_message(const Error& e, const std::filesystem::path& diagnostic,
                              const std::filesystem::path&) override {
    return fmt::format("otm_droplet: step {} (t = {:g} s) failed: {}; the state at its start is in {}",
                       step_ + 1, time(), e.what(), diagnostic.string());
  }
  io::Summary summary(const LoopOutputs& out, long long steps_done, double failure_time) override;

 private:
  double radius_of_volume() const { return std::cbrt(3.0 * d_.points.total_volume() / (4.0 * pi)); }

  const io::OtmDropletSettings& o_;
  const RunClock clock_;
  otm::Discretisation d_;
  std::size_t np_, nn_;
  otm::ThermoMechanicalSolver solver_;
  double exact_area_ = 0.0;
  std::size_t surface_points_ = 0;
  int axis_ = 2;
  double gamma_ = 0.0, v0_ = 0.0, m0_ = 0.0, r_final_ = 0.0, e_surface0_ = 0.0, l2_start_ = 0.0;
  std::vector<Vec3> initial_positions_;
  // State carried by checkpoints.
  std::vector<double> crossings_;
  double l2_prev_ = 0.0, l2_extreme_ = 0.0;
  int newton_total_ = 0, newton_max_ = 0, cuts_ = 0, newton_row_ = 0;
  long long substeps_ = 0, halvings_ = 0;
  TmSolveSeconds solve_seconds_;
};

io::Summary DropletStepper::summary(const LoopOutputs& out, long long steps_done, double failure_time) {
  const Shape s = shape_of(d_.points, axis_);
  const double a = o_.radius;
  io::Summary sum;
  sum.set("result.failed", failure_time >= 0.0);
  sum.set("result.failure_time", failure_time);
  describe_run(sum, sc_, opt_);
  sum.set("discretisation.nodes", nn_);
  sum.set("discretisation.material_points", np_);
  sum.set("discretisation.surface_points", surface_points_);
  sum.set("discretisation.spacing", d_.spacing);
  sum.set("discretisation.points_per_edge", o_.generator.points_per_edge);
  sum.set("discretisation.unknowns", solver_.dof_count());
  sum.set("discretisation.nodes_end", d_.nodes.size());  // differs from nodes after a re-seeding
  sum.set("result.reseeds", solver_.reseed_count());
  sum.set("discretisation.mass", m0_);
  sum.set("discretisation.body_volume", o_.body.volume());
  sum.set("discretisation.exact_area", exact_area_);
  sum.set("result.shape", o_.shape);
  sum.set("result.radius", a);
  sum.set("result.surface_tension", gamma_);
  sum.set("result.density", o_.density);
  sum.set("result.capillary_time", o_.capillary_time);
  sum.set("result.ohnesorge", o_.mechanics.viscosity / std::sqrt(o_.density * gamma_ * a));
  sum.set("result.compressibility_number", o_.mechanics.liquid_bulk_modulus * a / gamma_);
  // Laplace pressure of the end state (meaningful once the drop is a sphere at rest).
  const double rv = radius_of_volume();
  const double p_expected = 2.0 * gamma_ / rv;
  sum.set("result.mean_pressure", solver_.mean_pressure());
  sum.set("result.laplace_pressure", p_expected);
  sum.set("result.laplace_pressure_error", solver_.mean_pressure() / p_expected - 1.0);
  // Rayleigh l = 2 (inviscid; the viscous shift of ω is (5 Oh)²/16 relative, < 0.1 % for Oh < 0.05).
  sum.set("result.rayleigh_period", o_.rayleigh_period);
  const double period = crossings_.size() >= 2 ? crossings_[1] : -1.0;
  sum.set("result.l2_zero_crossings", crossings_.size());
  sum.set("result.l2_period", period);
  sum.set("result.l2_period_error", period > 0 ? period / o_.rayleigh_period - 1.0 : -1.0);
  sum.set("result.l2_amplitude", l2_extreme_ / (a * a));  // first extremum of the measure / a²
  sum.set("result.l2_measure_end", s.l2);
  // Final shape vs the sphere of the same volume (two drops: 2^{1/3} a if they only touch).
  sum.set("result.two_drop_radius", std::cbrt(2.0) * a);
  sum.set("result.merged_radius", r_final_);
  sum.set("result.radius_moments", radius_of_moments(s));
  sum.set("result.radius_volume", rv);
  sum.set("result.radius_moments_error", radius_of_moments(s) / r_final_ - 1.0);
  sum.set("result.moment_min", s.moments(0));
  sum.set("result.moment_max", s.moments(2));
  sum.set("result.sphere_moment", r_final_ * r_final_ / 5.0);
  sum.set("result.axis_ratio", std::sqrt(s.moments(2) / s.moments(0)));
  sum.set("result.volume_change", d_.points.total_volume() / v0_ - 1.0);
  sum.set("energy.surface_start", e_surface0_);
  sum.set("energy.surface_end", solver_.surface_energy());
  sum.set("energy.surface_sphere", gamma_ * 4.0 * pi * r_final_ * r_final_);
  sum.set("energy.kinetic_end", solver_.kinetic_energy());
  summarise_newton(sum, {steps_done, substeps_, newton_total_, newton_max_, cuts_}, "newton_per_step");
  sum.set("result.halvings", static_cast<std::int64_t>(halvings_));
  solve_seconds_.summarise(sum);
  finish_otm_summary(sum, sc_, opt_, out.frames, steps_done, o_.tm.linear, solver_, clock_);
  return sum;
}

}  // namespace

io::Summary run_otm_droplet(const io::Scenario& sc, const RunOptions& opt) {
  return run_stepper<DropletStepper>(sc, opt);
}

}  // namespace slmsim::scenarios
