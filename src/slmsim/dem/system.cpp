#include "slmsim/dem/system.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/core/fpu.hpp"
#include "slmsim/dem/contact_kernel.hpp"

namespace slmsim::dem {

namespace {
// Below this many particles a parallel region costs more than it saves (and oversubscribed
// machines suffer from spinning threads); results are identical either way.
constexpr std::size_t kParallelThreshold = 256;
// Number of fixed pair chunks (each with its own force accumulators).
constexpr std::size_t kPairChunks = 16;
// Contacts per packed batch: 27 fields x 128 x 8 B = 27 KB, so a batch stays in L1.
constexpr std::size_t kBatch = 128;

// Screens pairs [k, end) and packs the touching ones (ContactPack layout, stride kBatch) until
// kBatch are packed or the range ends; advances k past the screened pairs. Raw pointers keep
// every address in a register. Branch-free compaction: every pair is written at slot `count`,
// which only advances for touching pairs (about 40 % of the listed pairs do not touch, in no
// predictable pattern); only the touching pairs' velocities and constants are then packed.
std::size_t pack_touching_pairs(const std::int32_t* __restrict first, const std::int32_t* __restrict second,
                                const ContactModel::PairConstants* __restrict constants,
                                const Vec3* __restrict x, const Vec3* __restrict v, const Vec3* __restrict w,
                                std::size_t& k, std::size_t end, double* __restrict pack,
                                std::int32_t* __restrict list) {
  using P = ContactPack;
  std::size_t count = 0, q = k;
  // Pass 1: screen (positions only), keep the separation of every touching pair.
  for (; q < end && count < kBatch; ++q) {
    const std::size_t i = static_cast<std::size_t>(first[q]), j = static_cast<std::size_t>(second[q]);
    const Vec3 d = x[i] - x[j];
    const double cut = constants[q].radius_sum;
    double* s = pack + count;
    s[P::dx * kBatch] = d.x;
    s[P::dy * kBatch] = d.y;
    s[P::dz * kBatch] = d.z;
    list[count] = static_cast<std::int32_t>(q);
    count += norm2(d) < cut * cut ? 1 : 0;
  }
  // Pass 2: pack the rest of the touching pairs' data.
  for (std::size_t m = 0; m < count; ++m) {
    const std::size_t pq = static_cast<std::size_t>(list[m]);
    const ContactModel::PairConstants& pc = constants[pq];
    const std::size_t i = static_cast<std::size_t>(first[pq]), j = static_cast<std::size_t>(second[pq]);
    const Vec3 dv = v[i] - v[j];
    const Vec3& wi = w[i];
    const Vec3& wj = w[j];
    double* s = pack + m;
    s[P::vx * kBatch] = dv.x;
    s[P::vy * kBatch] = dv.y;
    s[P::vz * kBatch] = dv.z;
    s[P::wix * kBatch] = wi.x;
    s[P::wiy * kBatch] = wi.y;
    s[P::wiz * kBatch] = wi.z;
    s[P::wjx * kBatch] = wj.x;
    s[P::wjy * kBatch] = wj.y;
    s[P::wjz * kBatch] = wj.z;
    s[P::radius_sum * kBatch] = pc.radius_sum;
    s[P::reff * kBatch] = pc.reff;
    s[P::eeff * kBatch] = pc.eeff;
    s[P::meff * kBatch] = pc.meff;
    s[P::radius_sq_diff * kBatch] = pc.radius_sq_diff;
    s[P::inv_min_radius * kBatch] = pc.inv_min_radius;
  }
  k = q;
  return count;
}
}  // namespace

std::vector<PlaneWall> open_box_walls(const Vec3& lo, const Vec3& hi) {
  return {{lo, {0, 0, 1}}, {lo, {1, 0, 0}}, {hi, {-1, 0, 0}}, {lo, {0, 1, 0}}, {hi, {0, -1, 0}}};
}

System::System(Particles particles, const ContactModel& contact, std::vector<PlaneWall> walls,
               double wall_compliance, const Vec3& gravity, double dt, double skin,
               const GearCoefficients& gear)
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

void System::set_dt(double dt) {
  require(dt > 0.0, "time step must be positive");
  dt_ = dt;
}

void System::scale_stiffness(double factor) {
  require(factor > 0.0, "stiffness factor must be positive");
  for (double& c : particles_.compliance) c /= factor;
  wall_compliance_ /= factor;
  refresh_pair_constants();
}

void System::refresh_pair_constants() {
  if (!list_.built_for(particles_.size())) return;
  const Particles& p = particles_;
  const auto& first = list_.first();
  const auto& second = list_.second();
  for (std::size_t k = 0; k < list_.pair_count(); ++k) {
    const auto i = static_cast<std::size_t>(first[k]), j = static_cast<std::size_t>(second[k]);
    pair_constants_[k] = ContactModel::pair_constants(p.radius[i], p.radius[j], p.inverse_mass[i],
                                                      p.inverse_mass[j], p.compliance[i], p.compliance[j]);
  }
}

void System::serialize(BinaryWriter& w) const {
  particles_.serialize(w);
  w.put(dt_);
  w.put(wall_compliance_);
  w.put(time_);
  w.put<std::int64_t>(steps_);
  w.put<std::uint8_t>(list_.built_for(particles_.size()) ? 1 : 0);
  w.put_vector(list_.reference());
  w.put<std::uint64_t>(list_.builds());
}

void System::restore(BinaryReader& r) {
  particles_ = Particles::deserialize(r);
  dt_ = r.get<double>();
  wall_compliance_ = r.get<double>();
  require(dt_ > 0.0 && wall_compliance_ >= 0.0, "checkpoint: invalid time step or wall stiffness");
  time_ = r.get<double>();
  steps_ = r.get<std::int64_t>();
  const bool built = r.get<std::uint8_t>() != 0;
  const auto reference = r.get_vector<Vec3>();
  const auto builds = r.get<std::uint64_t>();
  list_ = spatial::VerletList{};
  if (built) {
    require(reference.size() == particles_.size(),
            "checkpoint: neighbour-list reference does not match the particles");
    prepare_neighbours(&reference);
    list_.set_builds(builds);
  }
}

void System::prepare_neighbours(const std::vector<Vec3>* reference) {
  Particles& p = particles_;
  list_.build(reference ? *reference : p.position, p.radius, p.free_count, skin_);
  inverse_mass3_.resize(3 * p.size());
  inverse_inertia3_.resize(3 * p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int d = 0; d < 3; ++d) {
      inverse_mass3_[3 * i + static_cast<std::size_t>(d)] = p.inverse_mass[i];
      inverse_inertia3_[3 * i + static_cast<std::size_t>(d)] = p.inverse_inertia[i];
    }
  const std::size_t pairs = list_.pair_count();
  coefficients_ = contact_.coefficients();
  pair_constants_.resize(pairs);
  // Wall candidates: a particle moves less than skin/2 before the next rebuild, so a wall whose
  // plane is at least r + skin away from the reference position cannot be touched until then.
  wall_offset_.assign(p.free_count + 1, 0);
  wall_candidates_.clear();
  for (std::size_t i = 0; i < p.free_count; ++i) {
    const Vec3& x = reference ? (*reference)[i] : p.position[i];
    for (std::size_t w = 0; w < walls_.size(); ++w)
      if (dot(x - walls_[w].point, walls_[w].normal) < p.radius[i] + skin_)
        wall_candidates_.push_back(static_cast<std::int32_t>(w));
    wall_offset_[i + 1] = static_cast<std::int32_t>(wall_candidates_.size());
  }
  const auto& first = list_.first();
  const auto& second = list_.second();
  for (std::size_t k = 0; k < pairs; ++k) {
    const auto i = static_cast<std::size_t>(first[k]), j = static_cast<std::size_t>(second[k]);
    pair_constants_[k] = ContactModel::pair_constants(p.radius[i], p.radius[j], p.inverse_mass[i],
                                                      p.inverse_mass[j], p.compliance[i], p.compliance[j]);
  }
  // Fixed pair chunks (their number depends on the pair count only, never on the thread count).
  const std::size_t chunks = pairs == 0 ? 0 : std::min<std::size_t>(kPairChunks, (pairs + 255) / 256);
  chunk_begin_.assign(chunks + 1, 0);
  chunk_lo_.assign(chunks, 0);
  chunk_offset_.assign(chunks + 1, 0);
  for (std::size_t c = 0; c <= chunks; ++c) chunk_begin_[c] = chunks ? pairs * c / chunks : 0;
  for (std::size_t c = 0; c < chunks; ++c) {
    std::int32_t lo = first[chunk_begin_[c]], hi = lo;
    for (std::size_t k = chunk_begin_[c]; k < chunk_begin_[c + 1]; ++k) hi = std::max(hi, second[k]);
    chunk_lo_[c] = lo;
    chunk_offset_[c + 1] = chunk_offset_[c] + static_cast<std::size_t>(hi - lo + 1);
  }
  accumulators_.assign(6 * chunk_offset_[chunks], 0.0);
  // Per particle, the chunks whose range covers it (in chunk order).
  particle_chunk_offset_.assign(p.size() + 1, 0);
  for (std::size_t c = 0; c < chunks; ++c)
    for (std::size_t i = static_cast<std::size_t>(chunk_lo_[c]);
         i < static_cast<std::size_t>(chunk_lo_[c]) + (chunk_offset_[c + 1] - chunk_offset_[c]); ++i)
      ++particle_chunk_offset_[i + 1];
  for (std::size_t i = 0; i < p.size(); ++i) particle_chunk_offset_[i + 1] += particle_chunk_offset_[i];
  particle_chunks_.assign(particle_chunk_offset_[p.size()], 0);
  {
    std::vector<std::size_t> fill(particle_chunk_offset_.begin(), particle_chunk_offset_.end() - 1);
    for (std::size_t c = 0; c < chunks; ++c)
      for (std::size_t i = static_cast<std::size_t>(chunk_lo_[c]);
           i < static_cast<std::size_t>(chunk_lo_[c]) + (chunk_offset_[c + 1] - chunk_offset_[c]); ++i)
        particle_chunks_[fill[i]++] = static_cast<std::int32_t>(c);
  }
}

// Called by every thread of an enclosing parallel region (orphaned worksharing), or serially.
void System::force_loops(ForceStatistics& stats) {
  Particles& p = particles_;
  const auto& first = list_.first();
  const auto& second = list_.second();
  const std::size_t n = p.size();
  const std::size_t nfree = p.free_count;
  const ContactModel& model = contact_;
  std::size_t contacts = 0, wall_contacts = 0;
  double max_ratio = 0.0;
  // 1. Pair forces. The pairs are cut into fixed chunks; each chunk screens its pairs, packs the
  //    touching ones into a small batch (kBatch contacts, 27 fields: about 27 KB, so it stays in
  //    L1), evaluates the batch with the vectorised kernel and adds the forces, in pair order,
  //    into its own accumulators (a window of particle indices). No chunk shares memory with another.
  using P = ContactPack;
  alignas(64) double pack[static_cast<std::size_t>(P::field_count) * kBatch];
  std::int32_t list[kBatch];
  const std::size_t chunks = chunk_lo_.size();
#pragma omp for schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    const std::size_t begin = chunk_begin_[c], end = chunk_begin_[c + 1];
    const std::size_t lo = static_cast<std::size_t>(chunk_lo_[c]);
    double* acc = accumulators_.data() + 6 * chunk_offset_[c];
    std::fill(acc, acc + 6 * (chunk_offset_[c + 1] - chunk_offset_[c]), 0.0);
    const auto field = [&](int f) { return pack + static_cast<std::size_t>(f) * kBatch; };
    const auto flush = [&](std::size_t count) {
      max_ratio = std::max(max_ratio, evaluate_contact_pack(pack, kBatch, count, coefficients_));
      const double* FX = field(P::fx);
      const double* FY = field(P::fy);
      const double* FZ = field(P::fz);
      const double* TIX = field(P::tix);
      const double* TIY = field(P::tiy);
      const double* TIZ = field(P::tiz);
      const double* TJX = field(P::tjx);
      const double* TJY = field(P::tjy);
      const double* TJZ = field(P::tjz);
      for (std::size_t m = 0; m < count; ++m) {
        const std::size_t k = static_cast<std::size_t>(list[m]);
        double* ai = acc + 6 * (static_cast<std::size_t>(first[k]) - lo);
        double* aj = acc + 6 * (static_cast<std::size_t>(second[k]) - lo);
        ai[0] += FX[m];
        ai[1] += FY[m];
        ai[2] += FZ[m];
        aj[0] -= FX[m];
        aj[1] -= FY[m];
        aj[2] -= FZ[m];
        ai[3] += TIX[m];
        ai[4] += TIY[m];
        ai[5] += TIZ[m];
        aj[3] += TJX[m];
        aj[4] += TJY[m];
        aj[5] += TJZ[m];
      }
      contacts += count;
    };
    for (std::size_t k = begin; k < end;) {
      const std::size_t count =
          pack_touching_pairs(first.data(), second.data(), pair_constants_.data(), p.position.data(),
                              p.velocity.data(), p.angular_velocity.data(), k, end, pack, list);
      if (count > 0) flush(count);
    }
  }
  // 2. Each particle sums gravity, its chunks' accumulators (in chunk order) and the walls.
#pragma omp for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (i >= nfree) {
      p.force[i] = Vec3{};
      p.torque[i] = Vec3{};
      continue;
    }
    Vec3 force = p.mass[i] * gravity_;
    Vec3 torque{};
    for (std::size_t e = particle_chunk_offset_[i]; e < particle_chunk_offset_[i + 1]; ++e) {
      const std::size_t c = static_cast<std::size_t>(particle_chunks_[e]);
      const double* a =
          accumulators_.data() + 6 * (chunk_offset_[c] + i - static_cast<std::size_t>(chunk_lo_[c]));
      force += Vec3{a[0], a[1], a[2]};
      torque += Vec3{a[3], a[4], a[5]};
    }
    for (std::int32_t e = wall_offset_[i]; e < wall_offset_[i + 1]; ++e) {
      const PlaneWall& w = walls_[static_cast<std::size_t>(wall_candidates_[static_cast<std::size_t>(e)])];
      PairForce f;
      if (model.sphere_plane(p.position[i], p.radius[i], p.velocity[i], p.angular_velocity[i],
                             p.inverse_mass[i], p.compliance[i], wall_compliance_, w.point, w.normal, f)) {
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
  // No barrier: `stats` is read only after the enclosing parallel region has ended, and the
  // forces are complete after the implicit barrier of loop 2.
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
      // Translation and rotation are independent arrays: no barrier between them.
      predict_flat(&p.position[0].x, &p.velocity[0].x, &p.acceleration[0].x, &p.jerk[0].x, &p.snap[0].x, n3,
                   dt_, false);
      predict_flat(&p.rotation[0].x, &p.angular_velocity[0].x, &p.angular_acceleration[0].x,
                   &p.angular_jerk[0].x, &p.angular_snap[0].x, n3, dt_);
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
                   &p.force[0].x, inverse_mass3_.data(), n3, dt_, gear_, false);
      correct_flat(&p.rotation[0].x, &p.angular_velocity[0].x, &p.angular_acceleration[0].x,
                   &p.angular_jerk[0].x, &p.angular_snap[0].x, &p.torque[0].x, inverse_inertia3_.data(), n3,
                   dt_, gear_);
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
