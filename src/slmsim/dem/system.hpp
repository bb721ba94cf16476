#pragma once
// One DEM system: particles, contact law, walls, neighbour list and the Gear loop.
//
// A step (thesis §3.1–3.3): predict all free particles; rebuild the Verlet list if some
// particle moved more than half the skin; evaluate pair forces at the predicted state
// (each Verlet pair writes its own slot, in parallel); every particle gathers its forces in
// pair order (fixed, hence bit-identical for any thread count) and adds gravity (eq. 15)
// and the planar walls; correct.
#include <cstdint>
#include <vector>

#include "slmsim/dem/contact.hpp"
#include "slmsim/dem/contact_kernel.hpp"
#include "slmsim/dem/gear.hpp"
#include "slmsim/dem/moving_wall.hpp"
#include "slmsim/dem/particles.hpp"
#include "slmsim/spatial/verlet_list.hpp"

namespace slmsim::dem {

/// Static planar wall: points x with dot(x − point, normal) ≥ 0 are inside.
struct PlaneWall {
  Vec3 point;
  Vec3 normal;
};

/// Walls of an open-top box [lo, hi] (floor and four sides).
std::vector<PlaneWall> open_box_walls(const Vec3& lo, const Vec3& hi);

struct ForceStatistics {
  std::size_t contacts = 0;              // particle-particle contacts
  std::size_t wall_contacts = 0;         // particle-plane contacts
  std::size_t moving_wall_contacts = 0;  // particle-moving-wall contacts
  double max_overlap_ratio = 0.0;        // max δ / min(r_i, r_j)
};

struct Diagnostics {
  double kinetic_energy = 0.0;    // translational + rotational, J
  double max_speed = 0.0;         // m/s
  double potential_energy = 0.0;  // gravitational, relative to z = 0, J
};

class System {
 public:
  System() = default;
  System(Particles particles, const ContactModel& contact, std::vector<PlaneWall> walls,
         double wall_compliance, const Vec3& gravity, double dt, double skin,
         const GearCoefficients& gear = {});

  /// One Gear step of Δt.
  void step();
  /// Forces at the current state (no integration); also fills statistics.
  void evaluate_forces();
  Diagnostics diagnostics() const;

  Particles& particles() { return particles_; }
  const Particles& particles() const { return particles_; }
  const ContactModel& contact() const { return contact_; }
  const std::vector<PlaneWall>& walls() const { return walls_; }
  /// Moving walls (moving_wall.hpp): evaluated after the static walls, their offsets advanced by
  /// velocity · Δt at the start of each step (so the forces see them at the step's end time).
  /// None by default, and then nothing of a step changes (same results, same checkpoints).
  void set_moving_walls(std::vector<MovingWall> walls);
  const std::vector<MovingWall>& moving_walls() const { return moving_; }
  /// A wall's velocity, spin or offset (between steps; a jump of the offset is a teleport).
  MovingWall& moving_wall(std::size_t m) { return moving_[m]; }
  /// The force each moving wall exerted on the powder at the last evaluation (N; the reaction on
  /// the wall is its negative). Summed in a fixed order: identical for any thread count.
  const std::vector<Vec3>& moving_wall_forces() const { return moving_force_; }
  const ForceStatistics& statistics() const { return stats_; }
  const spatial::VerletList& neighbours() const { return list_; }
  double time() const { return time_; }
  void set_time(double t) { time_ = t; }
  long long step_count() const { return steps_; }
  void set_step_count(long long s) { steps_ = s; }
  double dt() const { return dt_; }
  Vec3 gravity() const { return gravity_; }
  double wall_compliance() const { return wall_compliance_; }
  /// Changes the time step (the Gear state holds unscaled derivatives, so it stays valid).
  void set_dt(double dt);
  /// Multiplies every particle's and the walls' Young's modulus by `factor` (compliance / factor).
  void scale_stiffness(double factor);
  /// Initialises the Gear accelerations to gravity (r₂ consistent with the forces at t = 0).
  void initialise_accelerations();
  /// State for checkpoints: particles, time, step count and the neighbour list's reference
  /// positions (the list is rebuilt from them, so a resumed run continues bit for bit).
  void serialize(BinaryWriter& w) const;
  void restore(BinaryReader& r);
  /// Recomputes the per-pair and per-wall-candidate contact constants (E*, m*, ...) after particle properties
  /// changed (e.g. a temperature-dependent Young's modulus), without rebuilding the neighbour list.
  void refresh_pair_constants();
  /// Call after particles were added or removed (the contact history is dropped with the list).
  void invalidate_neighbours() {
    list_ = spatial::VerletList{};
    pair_history_.clear();
    wall_history_.clear();
    moving_history_.clear();
  }
  /// The contact history (laws with history only, else empty): one slot per Verlet pair (in the
  /// list's order) and one per (free particle, wall), index i · walls + w.
  const std::vector<law::PairHistory>& pair_history() const { return pair_history_; }
  const std::vector<law::PairHistory>& wall_history() const { return wall_history_; }
  /// The instruction-set variant of the contact pipelines (pair screening, packing, kernel,
  /// scattering; walls): the best one the CPU runs by default. Every variant gives bit-identical
  /// results; the baseline is the plain-loop path the tests compare the AVX2 fast path with.
  SimdVariant simd_variant() const { return simd_; }
  void set_simd_variant(SimdVariant v);

 private:
  void prepare_neighbours(const std::vector<Vec3>* reference = nullptr);
  /// Refilters the contact candidates (and wall candidates) from the current positions.
  void filter_candidates();
  bool candidates_stale() const;
  void prepare_moving_forces();
  void sum_moving_forces();
  void force_loops(ForceStatistics& stats, bool commit_history);
  /// After a list build: each new pair takes the history slot of the same (first, second) pair of
  /// the old list (both sorted by their first particle), a new pair starts at zero.
  void carry_history(const std::vector<std::int32_t>& old_first, const std::vector<std::int32_t>& old_second,
                     const std::vector<law::PairHistory>& old_history);
  Particles particles_;
  ContactModel contact_;
  std::vector<PlaneWall> walls_;
  double wall_compliance_ = 0.0;
  Vec3 gravity_{0, 0, -9.81};
  double dt_ = 1e-8;
  double skin_ = 0.0;
  GearCoefficients gear_;
  spatial::VerletList list_;
  // Fixed pair chunks with private force/torque accumulators (6 doubles per covered free particle,
  // and one discarded slot for the static particles' side).
  std::vector<std::size_t> chunk_begin_, chunk_offset_;
  // Loop 2 of force_loops reads and clears each particle's slots, so the accumulators are zero
  // (but for the static slots) when an evaluation starts.
  std::vector<std::int32_t> chunk_lo_, chunk_window_;
  // Contact candidates: the Verlet pairs whose gap was below candidate_skin_ at the last filtering
  // (positions candidate_reference_), in list order, with their constants; candidate_begin_[c] is
  // chunk c's first candidate. They stay a superset of the touching pairs while no particle has
  // moved more than candidate_skin_/2, so the forces are exactly those of the whole list.
  std::vector<std::int32_t> candidate_first_, candidate_second_;
  std::vector<ContactModel::PairConstants> candidate_constants_;
  std::vector<double> candidate_cut2_;  // radius_sum², the touching test |d|² < radius_sum²
  std::vector<std::size_t> candidate_begin_;
  std::vector<Vec3> candidate_reference_;
  double candidate_skin_ = 0.0;
  std::vector<double> accumulators_;
  std::vector<ContactModel::PairConstants> pair_constants_;
  std::vector<double> inverse_mass3_, inverse_inertia3_;  // per component, for the flat corrector
  // Per free particle, the walls it may touch before the next filtering (CSR, wall order).
  std::vector<std::int32_t> wall_offset_, wall_candidates_, wall_owner_;  // owner: the candidate's particle
  // Per wall candidate, E* = 1/(compliance + wall compliance) and m* = 1/inverse mass (like the pair
  // constants, refreshed by refresh_pair_constants() after the particles' properties changed).
  std::vector<double> wall_eeff_, wall_meff_;
  ContactModel::Coefficients coefficients_{};
  // Laws with history (ContactModel::has_history()): the scalar contact path, the history slots
  // and each candidate's Verlet pair index.
  bool history_law_ = false;
  std::vector<law::PairHistory> pair_history_, wall_history_;
  std::vector<MovingWall> moving_;
  std::vector<law::PairHistory> moving_history_;         // i · moving walls + m (laws with history)
  std::vector<Vec3> moving_block_force_, moving_force_;  // per (particle block, wall), per wall
  std::vector<std::int32_t> candidate_pair_;
  // Per pair and per wall candidate (laws with history): the cohesion range (JKR pull-off distance,
  // else 0), computed once per filtering instead of a cube root per candidate and step.
  std::vector<double> candidate_range_, wall_range_;
  SimdVariant simd_ = best_simd_variant();
  ForceStatistics stats_;
  double time_ = 0.0;
  long long steps_ = 0;
};

}  // namespace slmsim::dem
