#pragma once
// Internal to System (system.cpp): the contact pipelines that turn contact candidates into
// forces. Pairs (pair_pipeline.cpp): screen a chunk's candidate pairs on positions, pack the
// touching ones into batches (ContactPack), evaluate each batch with the contact kernel and
// scatter its forces into the chunk's accumulators. Walls (walls.cpp): the same for sphere–plane
// candidates (WallPack). Each runs with a SimdVariant: AVX2 screening, packing and scattering plus
// the AVX2 kernel, or the baseline loops and kernel; both give bit-identical forces (no FMA).
#include <cstddef>
#include <cstdint>

#include "slmsim/dem/contact.hpp"
#include "slmsim/dem/contact_kernel.hpp"
#include "slmsim/dem/particles.hpp"
#include "slmsim/dem/system.hpp"

namespace slmsim::dem::detail {

// Contacts per packed batch: 27 fields x 128 x 8 B = 27 KB, so a batch stays in L1.
constexpr std::size_t kBatch = 128;
static_assert(kBatch % 4 == 0, "batches are padded to whole AVX2 vectors");

/// One chunk of contact candidates and where their forces go: candidate pairs [begin, end)
/// (first/second particle, constants), the particles' positions, velocities and angular
/// velocities, and the chunk's accumulators `acc` (6 doubles, (F, T), per particle of [lo, lo +
/// window); slot `window` takes the side of static particles, those ≥ nfree).
struct PairChunk {
  const std::int32_t* first;
  const std::int32_t* second;
  const ContactModel::PairConstants* constants;
  std::size_t begin, end;
  const Vec3* x;
  const Vec3* v;
  const Vec3* w;
  std::size_t lo, window, nfree;
  double* acc;
};

/// a[0..2] += v (one accumulator's force or torque).
inline void add_to(double* a, const Vec3& v) {
  a[0] += v.x;
  a[1] += v.y;
  a[2] += v.z;
}

/// Screens the chunk's candidates on positions (squared touching distance cut2 per candidate),
/// evaluates the touching ones and adds their forces and torques, in pair order, into the chunk's
/// accumulators. Adds the number of contacts to `contacts` and raises `max_ratio` to the largest
/// overlap / min radius.
void process_pair_chunk(SimdVariant simd, const PairChunk& chunk, const double* cut2,
                        const ContactModel::Coefficients& coefficients, std::size_t& contacts,
                        double& max_ratio);

/// Adds the wall contacts of free particles [i0, i1) to their forces and torques, particle after
/// particle, each in wall order (wall candidates in CSR form: offset per particle, wall index,
/// owning particle, E* and m* per candidate); returns their number and raises `max_ratio`.
std::size_t add_wall_forces(SimdVariant simd, const std::int32_t* offset, const std::int32_t* candidates,
                            const std::int32_t* owners, const double* eeff, const double* meff,
                            const PlaneWall* walls, std::size_t i0, std::size_t i1, Particles& p,
                            const ContactModel::Coefficients& coefficients, double& max_ratio);

}  // namespace slmsim::dem::detail

namespace slmsim::dem::detail {

/// The scalar path for a law with history (ContactModel::has_history()): the chunk's candidate
/// pairs one after the other, each with its Verlet pair's history slot history[pair[q]] (advanced by
/// dt where `commit`, else left as it was), their forces added in pair order into `acc` as
/// process_pair_chunk does; range[q]: the candidate's pair_range(). Deterministic for any thread count (a
/// slot belongs to one chunk).
void process_pair_chunk_history(const ContactModel& model, const PairChunk& chunk, const std::int32_t* pair,
                                const double* range, double dt, law::PairHistory* history, bool commit,
                                std::size_t& contacts, double& max_ratio);

/// The same for the wall contacts of free particles [i0, i1): slot history[i * wall_count + wall],
/// range[e] the candidate's wall_range().
std::size_t add_wall_forces_history(const ContactModel& model, const std::int32_t* offset,
                                    const std::int32_t* candidates, const double* range,
                                    const PlaneWall* walls, std::size_t wall_count, double wall_compliance,
                                    std::size_t i0, std::size_t i1, Particles& p, double dt,
                                    law::PairHistory* history, bool commit, double& max_ratio);

}  // namespace slmsim::dem::detail

namespace slmsim::dem::detail {

/// The moving walls' contacts of free particles [i0, i1), particle after particle, each in wall
/// order (scalar path; with `history` the law with history, slot history[i * walls + wall]).
/// Adds to `wall_force[m]` the force wall m exerts on these particles; returns the contacts.
std::size_t add_moving_wall_forces(const ContactModel& model, const MovingWall* walls, std::size_t wall_count,
                                   double wall_compliance, std::size_t i0, std::size_t i1, Particles& p,
                                   double dt, law::PairHistory* history, bool commit, Vec3* wall_force,
                                   double& max_ratio);

}  // namespace slmsim::dem::detail
