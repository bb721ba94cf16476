#include "slmsim/scenarios/otm_fusion/fusion_step.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <utility>

#include "slmsim/scenarios/otm_summary.hpp"
#include "slmsim/scenarios/runner.hpp"

namespace slmsim::scenarios {

FusionStep::FusionStep(const io::OtmFusionSettings& f, std::string kind)
    : d(otm::generate(f.base.body, f.base.generator)),
      np(d.points.size()),
      nn(d.nodes.size()),
      solver(d, f.base.material, f.mechanics, f.tm),
      source(f.base.source, f.base.rays, f.base.volumetric),
      f_(f),
      o_(f.base),
      kind_(std::move(kind)),
      point_spacing_(d.spacing / f.base.generator.points_per_edge) {
  if (o_.dirichlet)
    for (std::size_t a = 0; a < nn; ++a)
      if (d.nodes.positions[a].z <= o_.dirichlet_below_z) {
        solver.fix_temperature(a, o_.dirichlet_temperature);
        if (f_.fix_bottom_displacement) solver.fix_displacement(a);
        ++fixed;
      }
  for (std::size_t a = 0; a < nn; ++a)
    if (d.nodes.positions[a].z <= f_.rigid_below_z) {
      solver.fix_displacement(a);
      ++rigid;
    }
  initial_positions = d.points.positions;
  radii_.assign(np, o_.detection_radius);
  equivalent_.resize(np);
  power_.resize(np);
  absorbed_per_point.assign(np, 0.0);
}

// On the points where they are now (the surface moves, thesis Fig. 15); removed points are gone (not
// absorbers).
void FusionStep::heat(long long step, double t) {
  const auto t0 = std::chrono::steady_clock::now();
  if (source.rays()) {
    if (o_.detection_scaling) {
      const double cell = point_spacing_ * point_spacing_ * point_spacing_;
      for (std::size_t p = 0; p < np; ++p)
        radii_[p] = o_.detection_radius * std::cbrt(d.points.volume[p] / cell);
    }
    if (solver.removed_count() == 0) {
      source.set_absorbers({d.points.positions, radii_, d.points.volume});
    } else {
      alive_.clear();
      alive_x_.clear();
      alive_r_.clear();
      alive_v_.clear();
      for (std::size_t p = 0; p < np; ++p)
        if (!gone(p)) {
          alive_.push_back(static_cast<std::uint32_t>(p));
          alive_x_.push_back(d.points.positions[p]);
          alive_r_.push_back(radii_[p]);
          alive_v_.push_back(d.points.volume[p]);
        }
      source.set_absorbers({alive_x_, alive_r_, alive_v_}, alive_, np);
    }
  } else {
    // The volumetric source on the points' equivalent spheres (removed points: radius 0, no power).
    for (std::size_t p = 0; p < np; ++p)
      equivalent_[p] = gone(p) ? 0.0 : std::cbrt(3.0 * d.points.volume[p] / (4.0 * std::numbers::pi));
    source.set_absorbers({d.points.positions, equivalent_, d.points.volume});
  }
  source.deposit(o_.beam, step, t, o_.dt, power_);
  for (std::size_t p = 0; p < np; ++p) absorbed_per_point[p] += power_[p] * o_.dt;
  seconds_laser += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void FusionStep::solve() {
  step_with_halving<otm::TmStateError>(
      o_.dt, 0, f_.max_halvings,
      [&](double dt, int depth) {
        // After a failure, the secant capacity (robust across the latent windows' edges).
        solver.settings().secant_capacity = f_.secant_on_retry && depth > 0;
        const auto rep = solver.step(dt, power_);
        total.newton += rep.newton_iterations;
        row.newton += rep.newton_iterations;
        ++total.substeps;
        ++row.substeps;
        total.cuts += rep.line_search_cuts;
        newton_max = std::max(newton_max, rep.newton_iterations);
        halvings_max = std::max(halvings_max, depth);
        solve_seconds.add(rep);
      },
      [&](const Error& e, double dt) {
        spdlog::debug("{}: t = {:g} s: {}; splitting the step of {:g} s", kind_, solver.time(), e.what(), dt);
      },
      [&](const Error& e, double dt) {
        const double next = solver.enlarge() + f_.enlarge_increment;
        if (f_.enlarge_increment <= 0.0 || next > f_.max_enlarge * (1.0 + 1e-12)) return false;
        spdlog::info("{}: t = {:g} s: the smallest substep ({:g} s) failed ({}); enlarge factor {:g} -> {:g}",
                     kind_, solver.time(), dt, e.what(), solver.enlarge(), next);
        solver.set_enlarge(next);
        ++enlarge_changes;
        return true;
      });
}

double FusionStep::mark_melted(std::vector<std::uint8_t>& melted) const {
  double tmax = -1e300;
  for (std::size_t p = 0; p < np; ++p) {
    const double th = d.points.temperature[p];
    if (th >= f_.mechanics.solidus) melted[p] = 1;
    if (!gone(p)) tmax = std::max(tmax, th);
  }
  return tmax;
}

void FusionStep::append_ledger(std::vector<double>& row) const {
  const auto& L = solver.ledger();
  row.insert(row.end(), {source.ledger().emitted, L.absorbed, L.stored, L.dirichlet, L.structural,
                         L.vaporised, L.ejected, L.imbalance()});
}

void FusionStep::append_ledger_columns(std::vector<std::string>& columns) {
  columns.insert(columns.end(), {"emitted", "absorbed", "stored_change", "dirichlet", "structural",
                                 "vaporised", "ejected", "imbalance"});
}

void FusionStep::visit_state(StateVisitor& v) {
  v.check(np, "material points");
  v.object(solver);
  v.object(source);
}

void FusionStep::visit_counters(StateVisitor& v) {
  v(total);
  v(row);
  v(newton_max);
  v(halvings_max);
  v(enlarge_changes);
  v.vector(absorbed_per_point, np);
}

FailurePolicy FusionStep::on_failure(const Error& e) {
  state_consistent = dynamic_cast<const otm::TmStateError*>(&e) == nullptr;
  return {false, false, true};
}

std::string FusionStep::failure_message(long long step, double t, const Error& e,
                                        const std::filesystem::path& diagnostic) const {
  return fmt::format(
      "{}: step {} (t = {:g} s … {:g} s) failed with {} halvings and enlarge factor {:g} "
      "(newton.max_enlarge {:g}): {}; the state at the start of the failing substep is in {}",
      kind_, step + 1, t, t + o_.dt, f_.max_halvings, solver.enlarge(), f_.max_enlarge, e.what(),
      diagnostic.string());
}

// Getters into the state through the list of points not removed: the frame is streamed, not copied
// (the index list, 8 bytes a point, is all it holds).
Frame FusionStep::frame() const {
  Frame f{d.points.positions, {}};
  if (solver.removed_count() != 0) {
    auto alive = std::make_shared<std::vector<std::size_t>>();
    alive->reserve(np - solver.removed_count());
    for (std::size_t p = 0; p < np; ++p)
      if (!gone(p)) alive->push_back(p);
    f.points = io::PointView(d.points.positions, std::move(alive));
  }
  f.values("temperature", d.points.temperature);
  f.scalar("liquid_fraction",
           [this](std::size_t p) { return otm::liquid_fraction(f_.mechanics, d.points.temperature[p]); });
  return f;
}

void FusionStep::add_surface(Frame& f) const {
  f.scalar(
      "surface",
      [this](std::size_t p) {
        const auto& s = solver.point_mechanics().surface;
        return s.empty() ? 0.0 : static_cast<double>(s[p]);
      },
      true);
}

void FusionStep::add_displacement(Frame& f) const {
  f.vector("displacement", [this](std::size_t p) { return d.points.positions[p] - initial_positions[p]; });
}

void FusionStep::summarise(io::Summary& s, const io::Scenario& sc, const RunOptions& opt,
                           long long steps_done, double failure_time) const {
  const auto& L = solver.ledger();
  const laser::HeatSourceLedger H = source.ledger();
  s.set("result.failed", failure_time >= 0.0);
  s.set("result.failure_time", failure_time);
  s.set("result.state_consistent", state_consistent);
  describe_run(s, sc, opt);
  s.set("discretisation.nodes", nn);
  s.set("discretisation.material_points", np);
  s.set("discretisation.spacing", d.spacing);
  s.set("discretisation.body_volume", d.body_volume);
  s.set("discretisation.unknowns", solver.dof_count());
  s.set("discretisation.dirichlet_nodes", fixed);
  s.set("discretisation.rigid_nodes", rigid);
  s.set("energy.emitted", H.emitted);
  s.set("energy.absorbed", L.absorbed);
  s.set("energy.reflected_out", H.escaped + H.cut_off);
  s.set("energy.in_flight", H.in_flight);
  s.set("energy.stored_change", L.stored);
  s.set("energy.dirichlet", L.dirichlet);
  s.set("energy.newton_residual", L.residual);
  s.set("energy.structural", L.structural);
  s.set("energy.vaporised", L.vaporised);
  s.set("energy.ejected", L.ejected);
  s.set("energy.evaporated", L.evaporated);      // L_v ṁ a (surface_physics.evaporation)
  s.set("energy.surface_loss", L.surface_loss);  // radiation + convection (surface_physics)
  s.set("energy.balance_error", L.imbalance());
  s.set("energy.balance_error_relative", L.absorbed > 0 ? L.imbalance() / L.absorbed : 0.0);
  s.set("energy.kinetic_end", solver.kinetic_energy());
  s.set("energy.surface_end", solver.surface_energy());
  if (source.rays()) s.set("energy.laser_ledger_relative_imbalance", source.relative_imbalance());
  s.set("result.source", o_.source);
  s.set("result.power", o_.beam.power.peak_power());
  s.set("result.vaporised_points", solver.vaporised_count());
  s.set("result.ejected_points", solver.ejected_count());
  s.set("result.enlarge_factor", solver.enlarge());
  s.set("result.enlarge_changes", enlarge_changes);
  summarise_newton(s, {steps_done, total.substeps, total.newton, newton_max, total.cuts},
                   "newton_per_substep");
  s.set("result.max_halvings", halvings_max);
  if (source.rays()) s.set("result.rays_emitted", static_cast<std::int64_t>(source.rays_emitted()));
}

void FusionStep::finish_summary(io::Summary& s, const io::Scenario& sc, const RunOptions& opt,
                                const io::PvdSeries& frames, long long steps_done,
                                std::initializer_list<std::pair<const char*, double>> extra) const {
  for (const auto& [name, seconds] : extra) s.set(std::string("timing.") + name, seconds);
  solve_seconds.summarise(s);
  finish_otm_summary(s, sc, opt, frames, steps_done, f_.tm.linear, solver, clock,
                     {{"laser_seconds", seconds_laser}});
}

}  // namespace slmsim::scenarios
