#include "slmsim/dem/system.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/core/fpu.hpp"
#include "slmsim/dem/pair_pipeline.hpp"

namespace slmsim::dem {

namespace {
// Below this many particles a parallel region costs more than it saves (and oversubscribed
// machines suffer from spinning threads); results are identical either way.
constexpr std::size_t kParallelThreshold = 256;
// Number of fixed pair chunks (each with its own force accumulators).
constexpr std::size_t kPairChunks = 16;
using detail::kBatch;

// The contact candidates are the Verlet pairs whose gap is below this fraction of the skin;
// refiltered (O(pairs)) when some particle moved more than half of that since the last filtering.
constexpr double kCandidateSkinFraction = 0.125;

// Neighbour-list displacement test of free particles [i0, i1): bit 0 where some particle moved more
// than sqrt(limit2) from `reference`, bit 1 more than sqrt(candidate_limit2) from
// `candidate_reference`. A vectorised prefilter first takes the largest squared component
// displacement m of the block: a particle's computed |d|² = (dx² + dy²) + dz² is at most
// 3 m (1 + 2⁻⁵¹), so where 3.0001 m is within a limit no particle of the block exceeds it and the
// exact per-particle test (the same expression as before) is skipped: identical flags.
#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
int displacement_flags(const Vec3* __restrict x, const Vec3* __restrict reference,
                       const Vec3* __restrict candidate_reference, std::size_t i0, std::size_t i1, double limit2,
                       double candidate_limit2) {
  const double* __restrict xs = &x[i0].x;
  const double* __restrict rs = &reference[i0].x;
  const double* __restrict cs = &candidate_reference[i0].x;
  const std::size_t n = 3 * (i1 - i0);
  double m_list = 0.0, m_candidate = 0.0;
#pragma omp simd reduction(max : m_list, m_candidate)
  for (std::size_t d = 0; d < n; ++d) {
    const double a = xs[d] - rs[d], b = xs[d] - cs[d];
    const double a2 = a * a, b2 = b * b;
    m_list = a2 > m_list ? a2 : m_list;
    m_candidate = b2 > m_candidate ? b2 : m_candidate;
  }
  if (3.0001 * m_list <= limit2 && 3.0001 * m_candidate <= candidate_limit2) return 0;
  int flags = 0;
  for (std::size_t i = i0; i < i1; ++i)
    flags |= (norm2(x[i] - reference[i]) > limit2 ? 1 : 0) |
             (norm2(x[i] - candidate_reference[i]) > candidate_limit2 ? 2 : 0);
  return flags;
}
}  // namespace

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
  history_law_ = contact_.has_history();
}

void System::initialise_accelerations() {
  for (std::size_t i = 0; i < particles_.free_count; ++i) particles_.acceleration[i] = gravity_;
}

void System::set_moving_walls(std::vector<MovingWall> walls) {
  for (auto& w : walls) {
    if (w.shape == MovingWallShape::plane) w.normal = normalized(w.normal);
    require(w.shape != MovingWallShape::prism || w.polygon_x.size() >= 3,
            "DEM: a prism wall needs 3 vertices");
    require(w.polygon_x.size() == w.polygon_z.size(), "DEM: prism vertices need x and z");
  }
  moving_ = std::move(walls);
  moving_force_.assign(moving_.size(), Vec3{});
  moving_history_.clear();
}

void System::set_simd_variant(SimdVariant v) {
  require(simd_variant_available(v), "DEM: SIMD variant not available on this CPU");
  simd_ = v;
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
  filter_candidates();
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
  if (history_law_) {  // only a law with history writes (and reads) its slots
    w.put_vector(pair_history_);
    w.put_vector(wall_history_);
  }
  if (!moving_.empty()) {  // runs without moving walls keep the earlier layout
    serialize_motion(w, moving_);
    if (history_law_) w.put_vector(moving_history_);
  }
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
  if (history_law_) {
    auto pairs = r.get_vector<law::PairHistory>();
    auto walls = r.get_vector<law::PairHistory>();
    require(pairs.size() == pair_history_.size() && walls.size() == wall_history_.size(),
            "checkpoint: contact history does not match the neighbour list");
    pair_history_ = std::move(pairs);
    wall_history_ = std::move(walls);
  }
  if (!moving_.empty()) {
    restore_motion(r, moving_);
    if (history_law_) {
      auto slots = r.get_vector<law::PairHistory>();
      require(slots.size() == moving_history_.size(), "checkpoint: moving-wall history does not match");
      moving_history_ = std::move(slots);
    }
  }
}

void System::carry_history(const std::vector<std::int32_t>& old_first,
                           const std::vector<std::int32_t>& old_second,
                           const std::vector<law::PairHistory>& old_history) {
  const auto& first = list_.first();
  const auto& second = list_.second();
  pair_history_.assign(first.size(), law::PairHistory{});
  std::size_t o = 0;  // the old pairs of the current first particle start at o
  for (std::size_t k = 0; k < first.size(); ++k) {
    while (o < old_first.size() && old_first[o] < first[k]) ++o;
    for (std::size_t q = o; q < old_first.size() && old_first[q] == first[k]; ++q)
      if (old_second[q] == second[k]) {
        pair_history_[k] = old_history[q];
        break;
      }
  }
}

void System::prepare_neighbours(const std::vector<Vec3>* reference) {
  Particles& p = particles_;
  std::vector<std::int32_t> old_first, old_second;
  std::vector<law::PairHistory> old_history;
  if (history_law_ && pair_history_.size() == list_.pair_count()) {
    old_first = list_.first(), old_second = list_.second();
    old_history.swap(pair_history_);
  }
  list_.build(reference ? *reference : p.position, p.radius, p.free_count, skin_);
  if (history_law_) {
    carry_history(old_first, old_second, old_history);
    if (wall_history_.size() != p.free_count * walls_.size())
      wall_history_.assign(p.free_count * walls_.size(), law::PairHistory{});
    if (moving_history_.size() != p.free_count * moving_.size())
      moving_history_.assign(p.free_count * moving_.size(), law::PairHistory{});
  }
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
  chunk_window_.assign(chunks, 0);
  const auto nfree = static_cast<std::int32_t>(p.free_count);
  for (std::size_t c = 0; c < chunks; ++c) {
    // The window covers the chunk's free particles; pairs are sorted by their first (free) particle.
    const std::int32_t lo = first[chunk_begin_[c]];
    std::int32_t hi = first[chunk_begin_[c + 1] - 1];
    for (std::size_t k = chunk_begin_[c]; k < chunk_begin_[c + 1]; ++k)
      if (second[k] < nfree) hi = std::max(hi, second[k]);
    chunk_lo_[c] = lo;
    chunk_window_[c] = hi - lo + 1;
    chunk_offset_[c + 1] = chunk_offset_[c] + static_cast<std::size_t>(hi - lo + 2);  // + the static slot
  }
  accumulators_.assign(6 * chunk_offset_[chunks], 0.0);
  candidate_skin_ = kCandidateSkinFraction * skin_;
  filter_candidates();
}

void System::filter_candidates() {
  const Particles& p = particles_;
  const std::vector<Vec3>& x = p.position;
  candidate_reference_ = x;
  // A particle moves at most candidate_skin_/2 before the next filtering, so a pair (or a wall)
  // whose gap is at least candidate_skin_ now cannot touch until then (the Verlet list's argument).
  const double s = candidate_skin_;
  wall_offset_.assign(p.free_count + 1, 0);
  wall_candidates_.clear();
  wall_owner_.clear();
  wall_eeff_.clear();
  wall_meff_.clear();
  wall_range_.clear();
  for (std::size_t i = 0; i < p.free_count; ++i) {
    for (std::size_t w = 0; w < walls_.size(); ++w) {
      // A cohesive (JKR) contact lasts up to its range beyond touching; 0 for other laws.
      const double range =
          history_law_ ? contact_.wall_range(p.radius[i], 1.0 / (p.compliance[i] + wall_compliance_)) : 0.0;
      if (history_law_) require(range < skin_, "DEM: the JKR pull-off distance exceeds the neighbour skin");
      if (dot(x[i] - walls_[w].point, walls_[w].normal) < p.radius[i] + range + s) {
        wall_candidates_.push_back(static_cast<std::int32_t>(w));
        wall_owner_.push_back(static_cast<std::int32_t>(i));
        wall_eeff_.push_back(1.0 / (p.compliance[i] + wall_compliance_));  // as in sphere_plane
        wall_meff_.push_back(1.0 / p.inverse_mass[i]);
        if (history_law_) wall_range_.push_back(range);
      } else if (history_law_) {
        wall_history_[i * walls_.size() + w] = law::PairHistory{};  // not touching before the next filtering
      }
    }
    wall_offset_[i + 1] = static_cast<std::int32_t>(wall_candidates_.size());
  }
  const auto& first = list_.first();
  const auto& second = list_.second();
  const std::size_t chunks = chunk_lo_.size();
  candidate_first_.clear();
  candidate_second_.clear();
  candidate_constants_.clear();
  candidate_cut2_.clear();
  candidate_pair_.clear();
  candidate_range_.clear();
  candidate_begin_.assign(chunks + 1, 0);
  for (std::size_t c = 0; c < chunks; ++c) {
    candidate_begin_[c] = candidate_first_.size();
    for (std::size_t k = chunk_begin_[c]; k < chunk_begin_[c + 1]; ++k) {
      const auto i = static_cast<std::size_t>(first[k]), j = static_cast<std::size_t>(second[k]);
      const ContactModel::PairConstants& pc = pair_constants_[k];
      const double range = history_law_ ? contact_.pair_range(pc.reff, pc.eeff) : 0.0;
      const double cut = pc.radius_sum + range + s;
      if (norm2(x[i] - x[j]) < cut * cut) {
        candidate_first_.push_back(first[k]);
        candidate_second_.push_back(second[k]);
        candidate_constants_.push_back(pc);
        candidate_cut2_.push_back(pc.radius_sum * pc.radius_sum);
        if (history_law_) {
          require(range < skin_, "DEM: the JKR pull-off distance exceeds the neighbour skin");
          candidate_pair_.push_back(static_cast<std::int32_t>(k));
          candidate_range_.push_back(range);
        }
      } else if (history_law_) {
        pair_history_[k] = law::PairHistory{};  // not touching before the next filtering
      }
    }
  }
  candidate_begin_[chunks] = candidate_first_.size();
}

bool System::candidates_stale() const {
  const std::vector<Vec3>& x = particles_.position;
  if (candidate_reference_.size() != x.size()) return true;
  const double limit2 = 0.25 * candidate_skin_ * candidate_skin_;
  for (std::size_t i = 0; i < particles_.free_count; ++i)
    if (norm2(x[i] - candidate_reference_[i]) > limit2) return true;
  return false;
}

// Called by every thread of an enclosing parallel region (orphaned worksharing), or serially.
void System::force_loops(ForceStatistics& stats, bool commit_history) {
  Particles& p = particles_;
  const std::size_t n = p.size();
  const std::size_t nfree = p.free_count;
  std::size_t contacts = 0, wall_contacts = 0, moving_contacts = 0;
  double max_ratio = 0.0;
  const std::size_t nmoving = moving_.size();
  // 1. Pair forces. The pairs are cut into fixed chunks (of the Verlet list, so that the contact
  //    candidates change no sum); each chunk adds its touching pairs' forces, in pair order, into
  //    its own accumulators (a window of particle indices). No chunk shares memory with another.
  const std::size_t chunks = chunk_lo_.size();
#pragma omp for schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    double* acc = accumulators_.data() + 6 * chunk_offset_[c];
    // Loop 2 of the last evaluation cleared the particles' slots as it read them; the static slot
    // (never read) is cleared here.
    std::fill_n(acc + 6 * static_cast<std::size_t>(chunk_window_[c]), 6, 0.0);
    const detail::PairChunk chunk{candidate_first_.data(),
                                  candidate_second_.data(),
                                  candidate_constants_.data(),
                                  candidate_begin_[c],
                                  candidate_begin_[c + 1],
                                  p.position.data(),
                                  p.velocity.data(),
                                  p.angular_velocity.data(),
                                  static_cast<std::size_t>(chunk_lo_[c]),
                                  static_cast<std::size_t>(chunk_window_[c]),
                                  nfree,
                                  acc};
    if (history_law_)
      detail::process_pair_chunk_history(contact_, chunk, candidate_pair_.data(), candidate_range_.data(),
                                         dt_, pair_history_.data(), commit_history, contacts, max_ratio);
    else
      detail::process_pair_chunk(simd_, chunk, candidate_cut2_.data(), coefficients_, contacts, max_ratio);
  }
  // 2. Each particle sums gravity, its chunks' accumulators (in chunk order) and then its wall
  //    contacts (in wall order), in fixed blocks of particles; the wall contacts of a block are
  //    screened, packed and evaluated in batches by the vectorised kernel. The chunks are added one
  //    after the other over the block (the same order for every particle, no per-particle lists).
  const std::size_t blocks = (n + kBatch - 1) / kBatch;
#pragma omp for schedule(static)
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t i0 = b * kBatch, i1 = std::min(n, i0 + kBatch);
    const std::size_t f1 = std::min(i1, nfree);
    for (std::size_t i = i0; i < i1; ++i) {
      p.force[i] = i < nfree ? p.mass[i] * gravity_ : Vec3{};
      p.torque[i] = Vec3{};
    }
    for (std::size_t c = 0; c < chunks; ++c) {
      const auto lo = static_cast<std::size_t>(chunk_lo_[c]);
      const std::size_t first = std::max(i0, lo),
                        last = std::min(f1, lo + static_cast<std::size_t>(chunk_window_[c]));
      if (first >= last) continue;
      double* a = accumulators_.data() + 6 * (chunk_offset_[c] + first - lo);
      for (std::size_t i = first; i < last; ++i, a += 6) {
        p.force[i] += Vec3{a[0], a[1], a[2]};
        p.torque[i] += Vec3{a[3], a[4], a[5]};
      }
      // Ready for the next evaluation (each particle's slot is read once).
      std::fill(accumulators_.data() + 6 * (chunk_offset_[c] + first - lo), a, 0.0);
    }
    if (i0 < std::min(i1, nfree) && history_law_)
      wall_contacts += detail::add_wall_forces_history(contact_, wall_offset_.data(), wall_candidates_.data(),
                                                       wall_range_.data(), walls_.data(), walls_.size(),
                                                       wall_compliance_, i0, std::min(i1, nfree), p, dt_,
                                                       wall_history_.data(), commit_history, max_ratio);
    else if (i0 < std::min(i1, nfree))
      wall_contacts += detail::add_wall_forces(
          simd_, wall_offset_.data(), wall_candidates_.data(), wall_owner_.data(), wall_eeff_.data(),
          wall_meff_.data(), walls_.data(), i0, std::min(i1, nfree), p, coefficients_, max_ratio);
    if (nmoving > 0) {
      Vec3* block_force = moving_block_force_.data() + b * nmoving;
      std::fill_n(block_force, nmoving, Vec3{});
      if (i0 < std::min(i1, nfree))
        moving_contacts += detail::add_moving_wall_forces(
            contact_, moving_.data(), nmoving, wall_compliance_, i0, std::min(i1, nfree), p, dt_,
            history_law_ ? moving_history_.data() : nullptr, commit_history, block_force, max_ratio);
    }
  }
  // Integer sums and maxima are exact: the result does not depend on the thread count.
#pragma omp critical(slmsim_force_statistics)
  {
    stats.contacts += contacts;
    stats.wall_contacts += wall_contacts;
    stats.moving_wall_contacts += moving_contacts;
    stats.max_overlap_ratio = std::max(stats.max_overlap_ratio, max_ratio);
  }
  // No barrier: `stats` is read only after the enclosing parallel region has ended, and the
  // forces are complete after the implicit barrier of loop 2.
}

void System::prepare_moving_forces() {
  const std::size_t blocks = (particles_.size() + kBatch - 1) / kBatch;
  moving_block_force_.assign(blocks * moving_.size(), Vec3{});
}

void System::sum_moving_forces() {
  // Block after block (a fixed order): the same sum for any thread count.
  const std::size_t nmoving = moving_.size();
  moving_force_.assign(nmoving, Vec3{});
  for (std::size_t k = 0; k < moving_block_force_.size(); ++k)
    moving_force_[k % nmoving] += moving_block_force_[k];
}

void System::evaluate_forces() {
  if (list_.needs_rebuild(particles_.position))
    prepare_neighbours();
  else if (candidates_stale())
    filter_candidates();
  ForceStatistics stats;
  if (!moving_.empty()) prepare_moving_forces();
#pragma omp parallel if (particles_.size() > kParallelThreshold)
  {
    flush_subnormals_to_zero();
    force_loops(stats, false);  // forces at the current state: the history is not advanced
  }
  if (!moving_.empty()) sum_moving_forces();
  stats_ = stats;
}

void System::step() {
  Particles& p = particles_;
  const std::size_t nfree = p.free_count;
  const double limit2 = 0.25 * skin_ * skin_;
  const double candidate_limit2 = 0.25 * candidate_skin_ * candidate_skin_;
  const auto& reference = list_.reference();
  const auto& candidate_reference = candidate_reference_;
  bool must_build = !list_.built_for(p.size()) || candidate_reference_.size() != p.size();
  int moved = 0;
  ForceStatistics stats;
  if (!moving_.empty()) {
    for (auto& w : moving_) w.offset += dt_ * w.velocity;  // the walls at the step's end time
    prepare_moving_forces();
  }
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
      // Bit 0: some particle moved more than half the skin (rebuild the list); bit 1: more than
      // half the candidate skin (refilter the contact candidates).
      int local = 0;
      const std::size_t blocks = (nfree + kBatch - 1) / kBatch;
#pragma omp for schedule(static)
      for (std::size_t b = 0; b < blocks; ++b)
        local |= displacement_flags(p.position.data(), reference.data(), candidate_reference.data(),
                                    b * kBatch, std::min(nfree, (b + 1) * kBatch), limit2, candidate_limit2);
      if (local) {
#pragma omp atomic update
        moved |= local;
      }
#pragma omp barrier
    }
    // 2. Neighbour list, only when some particle moved more than half the skin; the contact
    //    candidates when some moved more than half the candidate skin.
#pragma omp single
    {
      if (must_build || (moved & 1))
        prepare_neighbours();
      else if (moved & 2)
        filter_candidates();
    }
    // 3. Forces at the predicted state (eq. 15–30).
    force_loops(stats, true);
    // 4. Corrector (eq. 31–34).
    if (n3 > 0) {
      correct_flat(&p.position[0].x, &p.velocity[0].x, &p.acceleration[0].x, &p.jerk[0].x, &p.snap[0].x,
                   &p.force[0].x, inverse_mass3_.data(), n3, dt_, gear_, false);
      correct_flat(&p.rotation[0].x, &p.angular_velocity[0].x, &p.angular_acceleration[0].x,
                   &p.angular_jerk[0].x, &p.angular_snap[0].x, &p.torque[0].x, inverse_inertia3_.data(), n3,
                   dt_, gear_);
    }
  }
  if (!moving_.empty()) sum_moving_forces();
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
