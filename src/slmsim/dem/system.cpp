#include "slmsim/dem/system.hpp"

#include <algorithm>
#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/core/fpu.hpp"
#include "slmsim/dem/contact_kernel.hpp"

#include <omp.h>

namespace slmsim::dem {

namespace {
// Below this many particles a parallel region costs more than it saves (and oversubscribed
// machines suffer from spinning threads); results are identical either way.
constexpr std::size_t kParallelThreshold = 256;
}  // namespace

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
  inverse_mass3_.resize(3 * p.size());
  inverse_inertia3_.resize(3 * p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int d = 0; d < 3; ++d) {
      inverse_mass3_[3 * i + static_cast<std::size_t>(d)] = p.inverse_mass[i];
      inverse_inertia3_[3 * i + static_cast<std::size_t>(d)] = p.inverse_inertia[i];
    }
  const std::size_t pairs = list_.pair_count();
  if (slots_.size() < pairs) slots_.resize(pairs);
  if (contact_buffer_.size() < pairs) contact_buffer_.resize(pairs);
  pack_.resize(static_cast<std::size_t>(ContactPack::field_count) * pairs);
  coefficients_ = contact_.coefficients();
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
  (void)second;
  std::size_t contacts = 0, wall_contacts = 0;
  double max_ratio = 0.0;
  {
    // Each thread takes a contiguous block of pairs, lists the touching ones (zeroing the
    // slots of the others) and evaluates them as one vectorised batch.
    const std::size_t threads = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t tid = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t begin = pairs * tid / threads, end = pairs * (tid + 1) / threads;
    std::int32_t* list = contact_buffer_.data() + begin;
    using P = ContactPack;
    double* pack = pack_.data() + begin;
    const std::size_t stride = pairs;
    const auto field = [&](int f) { return pack + static_cast<std::size_t>(f) * stride; };
    std::size_t count = 0;
    for (std::size_t k = begin; k < end; ++k) {
      const ContactModel::PairConstants& pc = pair_constants_[k];
      const std::size_t i = static_cast<std::size_t>(first[k]), j = static_cast<std::size_t>(second[k]);
      const Vec3 d = p.position[i] - p.position[j];
      if (norm2(d) >= pc.radius_sum * pc.radius_sum) {
        slots_[k] = PairSlot{};  // zero: the gather below adds without branching
        continue;
      }
      const Vec3 dv = p.velocity[i] - p.velocity[j];
      const Vec3& wi = p.angular_velocity[i];
      const Vec3& wj = p.angular_velocity[j];
      const double values[P::input_count] = {d.x, d.y, d.z, dv.x, dv.y, dv.z, wi.x, wi.y, wi.z, wj.x, wj.y, wj.z,
                                             pc.radius_sum, pc.reff, pc.eeff, pc.meff, pc.radius_sq_diff,
                                             pc.inv_min_radius};
      for (int f = 0; f < P::input_count; ++f) field(f)[count] = values[f];
      list[count++] = static_cast<std::int32_t>(k);
    }
    if (count > 0) max_ratio = evaluate_contact_pack(pack, stride, count, coefficients_);
    for (std::size_t m = 0; m < count; ++m) {
      PairSlot& slot = slots_[static_cast<std::size_t>(list[m])];
      slot.force = {field(P::fx)[m], field(P::fy)[m], field(P::fz)[m]};
      slot.torque_i = {field(P::tix)[m], field(P::tiy)[m], field(P::tiz)[m]};
      slot.torque_j = {field(P::tjx)[m], field(P::tjy)[m], field(P::tjz)[m]};
    }
    contacts = count;
  }
#pragma omp barrier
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
#pragma omp parallel if (particles_.size() > kParallelThreshold)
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
#pragma omp parallel if (particles_.size() > kParallelThreshold)
  {
    flush_subnormals_to_zero();
    // 1. Predictor (eq. 12–14).
    const std::size_t n3 = 3 * nfree;
    if (n3 > 0) {
      predict_flat(&p.position[0].x, &p.velocity[0].x, &p.acceleration[0].x, &p.jerk[0].x, &p.snap[0].x, n3, dt_);
      predict_flat(&p.rotation[0].x, &p.angular_velocity[0].x, &p.angular_acceleration[0].x, &p.angular_jerk[0].x,
                   &p.angular_snap[0].x, n3, dt_);
    }
    if (!must_build) {
      int local = 0;
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < nfree; ++i) local |= norm2(p.position[i] - reference[i]) > limit2;
      if (local) {
#pragma omp atomic write
        moved = 1;
      }
#pragma omp barrier
    }
    // 2. Neighbour list, only when some particle moved more than half the skin.
#pragma omp single
    {
      if (must_build || moved) prepare_neighbours();
    }
    // 3. Forces at the predicted state (eq. 15–30).
    force_loops(stats);
    // 4. Corrector (eq. 31–34).
    if (n3 > 0) {
      correct_flat(&p.position[0].x, &p.velocity[0].x, &p.acceleration[0].x, &p.jerk[0].x, &p.snap[0].x,
                   &p.force[0].x, inverse_mass3_.data(), n3, dt_, gear_);
      correct_flat(&p.rotation[0].x, &p.angular_velocity[0].x, &p.angular_acceleration[0].x, &p.angular_jerk[0].x,
                   &p.angular_snap[0].x, &p.torque[0].x, inverse_inertia3_.data(), n3, dt_, gear_);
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
