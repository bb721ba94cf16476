#include "slmsim/dem/system.hpp"

#include <algorithm>
#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/core/fpu.hpp"

namespace slmsim::dem {

std::vector<PlaneWall> open_box_walls(const Vec3& lo, const Vec3& hi) {
  return {{lo, {0, 0, 1}}, {lo, {1, 0, 0}}, {hi, {-1, 0, 0}}, {lo, {0, 1, 0}}, {hi, {0, -1, 0}}};
}

System::System(Particles particles, ContactModel contact, std::vector<PlaneWall> walls, double wall_compliance,
               Vec3 gravity, double dt, double skin, GearCoefficients gear)
    : particles_(std::move(particles)),
      contact_(contact),
      walls_(std::move(walls)),
      wall_compliance_(wall_compliance),
      gravity_(gravity),
      dt_(dt),
      skin_(skin),
      gear_(gear) {
  require(dt > 0.0, "time step must be positive");
  for (auto& w : walls_) w.normal = normalized(w.normal);
}

void System::initialise_accelerations() {
  for (std::size_t i = 0; i < particles_.free_count; ++i) particles_.acceleration[i] = gravity_;
}

void System::prepare_neighbours() {
  Particles& p = particles_;
  list_.build(p.position, p.radius, p.free_count, skin_);
  const std::size_t pairs = list_.pair_count();
  if (slots_.size() < pairs) slots_.resize(pairs);
  pair_constants_.resize(pairs);
  const auto& first = list_.first();
  const auto& second = list_.second();
  for (std::size_t k = 0; k < pairs; ++k) {
    const auto i = static_cast<std::size_t>(first[k]), j = static_cast<std::size_t>(second[k]);
    pair_constants_[k] = ContactModel::pair_constants(p.radius[i], p.radius[j], p.inverse_mass[i], p.inverse_mass[j],
                                                      p.compliance[i], p.compliance[j]);
  }
}

// Called by every thread of an enclosing parallel region (orphaned worksharing), or serially.
void System::force_loops(ForceStatistics& stats) {
  Particles& p = particles_;
  const std::size_t pairs = list_.pair_count();
  const auto& first = list_.first();
  const auto& second = list_.second();
  const auto& offset = list_.incident_offset();
  const auto& incident = list_.incident();
  const std::size_t n = p.size();
  const std::size_t nfree = p.free_count;
  const ContactModel& model = contact_;
  std::size_t contacts = 0, wall_contacts = 0;
  double max_ratio = 0.0;
#pragma omp for schedule(static)
  for (std::size_t k = 0; k < pairs; ++k) {
    const std::size_t i = static_cast<std::size_t>(first[k]);
    const std::size_t j = static_cast<std::size_t>(second[k]);
    PairForce f;
    if (model.sphere_sphere(pair_constants_[k], p.position[i], p.position[j], p.velocity[i], p.velocity[j],
                            p.angular_velocity[i], p.angular_velocity[j], f)) {
      slots_[k] = {f.force, f.torque_i, f.torque_j};
      ++contacts;
      max_ratio = std::max(max_ratio, f.overlap / std::min(p.radius[i], p.radius[j]));
    } else {
      slots_[k] = PairSlot{};  // zero: the gather below adds without branching
    }
  }
#pragma omp for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (i >= nfree) {
      p.force[i] = Vec3{};
      p.torque[i] = Vec3{};
      continue;
    }
    Vec3 force = p.mass[i] * gravity_;
    Vec3 torque{};
    for (std::int32_t e = offset[i]; e < offset[i + 1]; ++e) {
      const std::int32_t entry = incident[static_cast<std::size_t>(e)];
      const std::size_t k = static_cast<std::size_t>(entry >> 1);
      if ((entry & 1) == 0) {
        force += slots_[k].force;
        torque += slots_[k].torque_i;
      } else {
        force -= slots_[k].force;
        torque += slots_[k].torque_j;
      }
    }
    for (const PlaneWall& w : walls_) {
      PairForce f;
      if (model.sphere_plane(p.position[i], p.radius[i], p.velocity[i], p.angular_velocity[i], p.inverse_mass[i],
                             p.compliance[i], wall_compliance_, w.point, w.normal, f)) {
        force += f.force;
        torque += f.torque_i;
        ++wall_contacts;
        max_ratio = std::max(max_ratio, f.overlap / p.radius[i]);
      }
    }
    p.force[i] = force;
    p.torque[i] = torque;
  }
  // Integer sums and maxima are exact: the result does not depend on the thread count.
#pragma omp critical(slmsim_force_statistics)
  {
    stats.contacts += contacts;
    stats.wall_contacts += wall_contacts;
    stats.max_overlap_ratio = std::max(stats.max_overlap_ratio, max_ratio);
  }
#pragma omp barrier
}

void System::evaluate_forces() {
  if (list_.needs_rebuild(particles_.position)) prepare_neighbours();
  ForceStatistics stats;
#pragma omp parallel
  {
    flush_subnormals_to_zero();
    force_loops(stats);
  }
  stats_ = stats;
}

void System::step() {
  Particles& p = particles_;
  const std::size_t nfree = p.free_count;
  const double limit2 = 0.25 * skin_ * skin_;
  const auto& reference = list_.reference();
  bool must_build = !list_.built_for(p.size());
  int moved = 0;
  ForceStatistics stats;
#pragma omp parallel
  {
    flush_subnormals_to_zero();
    // 1. Predictor (eq. 12–14).
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < nfree; ++i) {
      gear_predict(p.position[i], p.velocity[i], p.acceleration[i], p.jerk[i], p.snap[i], dt_);
      gear_predict(p.rotation[i], p.angular_velocity[i], p.angular_acceleration[i], p.angular_jerk[i],
                   p.angular_snap[i], dt_);
      if (!must_build && norm2(p.position[i] - reference[i]) > limit2) {
#pragma omp atomic write
        moved = 1;
      }
    }
    // 2. Neighbour list, only when some particle moved more than half the skin.
#pragma omp single
    {
      if (must_build || moved) prepare_neighbours();
    }
    // 3. Forces at the predicted state (eq. 15–30).
    force_loops(stats);
    // 4. Corrector (eq. 31–34).
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < nfree; ++i) {
      gear_correct(p.position[i], p.velocity[i], p.acceleration[i], p.jerk[i], p.snap[i], p.force[i] * p.inverse_mass[i],
                   dt_, gear_);
      gear_correct(p.rotation[i], p.angular_velocity[i], p.angular_acceleration[i], p.angular_jerk[i],
                   p.angular_snap[i], p.torque[i] * p.inverse_inertia[i], dt_, gear_);
    }
  }
  stats_ = stats;
  time_ += dt_;
  ++steps_;
}

Diagnostics System::diagnostics() const {
  const Particles& p = particles_;
  Diagnostics d;
  double ke = 0.0, vmax2 = 0.0, pe = 0.0;
  const std::size_t n = p.free_count;
  // Serial on purpose: a fixed summation order keeps the output identical for any thread count.
  for (std::size_t i = 0; i < n; ++i) {
    const double v2 = norm2(p.velocity[i]);
    const double inertia = 0.4 * p.mass[i] * p.radius[i] * p.radius[i];
    ke += 0.5 * p.mass[i] * v2 + 0.5 * inertia * norm2(p.angular_velocity[i]);
    pe -= p.mass[i] * dot(gravity_, p.position[i]);
    vmax2 = std::max(vmax2, v2);
  }
  d.kinetic_energy = ke;
  d.potential_energy = pe;
  d.max_speed = std::sqrt(vmax2);
  return d;
}

}  // namespace slmsim::dem
