#pragma once
// Ray-tracing laser source (thesis §2.2, §3.4, §4.2; docs/reference.md §1.2).
//
// Every Δt_ray a ray set of n parallel rays is created at times t_k = k·Δt_ray. Start points
// lie in the beam's circular cross-section (radius R, centred on the focal point at t_k),
// moved back along the beam axis to where the beam enters the domain box. Set k is keyed once,
// key = stream_key(seed, ray_position, k), and ray i takes its start point from the 64-bit
// counter hashes counter_hash(key, i + c·2^32), c = 0, 1, … (rejection tries; two 32-bit
// uniforms per hash), so a ray set does not depend on thread count or on how the time steps
// are cut. The set carries the energy
// E_k = ∫_{t_k}^{t_k+Δt_ray} P dt (= P·Δt_ray for constant power), split as
//   * uniform_positions_weighted:  uniform points in the disc, E_i ∝ e^{-2ρ²/R²} (Gaussian; eq. 9)
//   * sampled_positions_equal:     points drawn from the truncated Gaussian, E_i = E_k/n
// (top-hat beams: uniform points, equal energies). Σ_i E_i = E_k to rounding. Within a set the
// rays are stored in a coherent order (serpentine 2D bins of the start point) for speed.
//
// Rays move at the reduced speed c/k_reduce (eq. 11), so a ray travels c/k_reduce·Δt per
// step; speed_reduction = 0 selects instantaneous mode (each ray is traced to its end in the
// step it is created, docs/reference.md §1.2). Collisions are exact along the segment travelled
// (analytic ray–sphere intersection in a uniform grid with 3D-DDA), so there is no
// tunnelling, and a ray may reflect several times in one step. At a hit (eq. 42–48) the ray
// is mirrored at the tangent plane, the absorber receives (1 − R)E (eq. 37) and the ray
// continues with R·E. With per-absorber normals (AbsorberView::normals) the plane is the one
// through the entry point with the absorber's normal, R is taken at the angle to that normal, and
// a ray entering from the inside of the plane (d·n ≥ 0) passes through (no hit, energy unchanged). A ray ends
// when its energy drops below min_energy_fraction × its initial energy (the rest is booked as cut off) or
// when it leaves the domain box (escaped).
//
// Energy ledger (J): emitted = absorbed + escaped + in flight + cut off, to rounding; the
// totals are compensated (Neumaier) sums taken in ray order.
//
// Determinism: rays are processed in blocks of fixed size (independent of thread count); each
// block records its hits (absorber, energy) in ray order and its partial ledger; the deposits
// are then added in ray order by threads that each own a range of absorbers, and the block
// partials are combined in block order. Results are bitwise identical for any thread count.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/vec3.hpp"
#include "slmsim/laser/beam.hpp"
#include "slmsim/laser/geometry.hpp"
#include "slmsim/laser/reflectance.hpp"
#include "slmsim/laser/sphere_grid.hpp"

namespace slmsim::laser {

enum class RayEnergyMode {
  uniform_positions_weighted,  ///< uniform start points, Gaussian energy weights
  sampled_positions_equal,     ///< Gaussian-sampled start points, equal energies
};

struct RayTracerSettings {
  std::size_t rays_per_set = 1000;  // n
  double set_interval = 1.0e-7;     // Δt_ray (s)
  std::uint64_t seed = 1;
  RayEnergyMode energy_mode = RayEnergyMode::uniform_positions_weighted;
  double speed_reduction = 0.0;         // k_reduce (eq. 11); 0 = instantaneous mode
  double min_energy_fraction = 1.0e-6;  // a ray ends below this fraction of its initial energy
  ReflectanceModel reflectance = ZohdiReflectance{};
  /// Thesis §3.4 shortcut: deposit (1 − R)E at the first hit and drop the reflected part
  /// (booked as cut off). With StaticReflectance{1 − α} this is "absorptivity α, no reflection".
  bool absorb_first_hit_only = false;
  Box domain;                             // rays leaving it escape; empty: absorber bounds + margin
  double domain_margin = 0.0;             // margin for the automatic domain (0: 2 × max radius)
  double cell_size = 0.0;                 // grid cell (m); 0: 2 × mean radius
  std::size_t max_hits_per_ray = 100000;  // safety stop; remaining energy booked as cut off
  /// The grid's down map (first queries of rays along −z) is built once this many such rays per
  /// absorber have been traced since set_absorbers(): 0 builds it for the first vertical set
  /// (absorbers that stay put under many sets), +inf never. Results are the same either way.
  double down_map_rays_per_absorber = 8.0;
};

/// Cumulative energies (J) since construction; in_flight is the energy of the rays alive now.
struct EnergyLedger {
  double emitted = 0.0, absorbed = 0.0, escaped = 0.0, cut_off = 0.0, in_flight = 0.0;
  std::uint64_t rays_emitted = 0, hits = 0, rays_escaped = 0, rays_cut_off = 0;
  double imbalance() const { return emitted - (absorbed + escaped + cut_off + in_flight); }
  double relative_imbalance() const { return emitted > 0.0 ? imbalance() / emitted : 0.0; }
};

struct Ray {
  Vec3 position;
  Vec3 direction;           // unit
  double energy = 0.0;      // J
  double min_energy = 0.0;  // J, end threshold
  std::int64_t last_hit = -1;
  std::int64_t path = -1;  // index into recorded paths, or −1
};

/// Allocator whose default construction leaves the memory as it is: resizing the ray store
/// then costs no writes (emit_set fills every field). Other constructions are the usual ones.
template <class T>
struct UninitializedAllocator : std::allocator<T> {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <class U>
  UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* /*p*/) noexcept {}
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

namespace detail {
// Internal types of RayTracer, declared here (not nested) so that the trace loop's free
// functions in ray_propagate.cpp can take them.

/// One deposit: absorber index and energy (J).
struct TraceHit {
  std::uint32_t absorber;
  double energy;
};
/// Neumaier's compensated sum.
struct CompensatedSum {
  double sum = 0.0, comp = 0.0;
  /// One summation step. Both branches are computed and one is selected (no data-dependent
  /// branch in the hot loops). Inline: the trace loop calls it per hit.
  void add(double x) {
    const double t = sum + x;
    const double a = (sum - t) + x, b = (x - t) + sum;
    comp += std::fabs(sum) >= std::fabs(x) ? a : b;
    sum = t;
  }
  void add(const CompensatedSum& other) {
    add(other.sum);
    add(other.comp);
  }
  double value() const { return sum + comp; }
};
/// One work block of block_size consecutive rays: its hits in ray order and its partial
/// ledger (compensated, in ray order); alive rays are compacted to the block's front.
struct TraceBlock {
  std::vector<TraceHit> hits;
  CompensatedSum absorbed, escaped, cut_off;
  std::uint64_t rays_escaped = 0, rays_cut_off = 0;
  std::size_t alive = 0;
};
/// The set emitted last, not yet written as rays: ray j (in stored order) of the set starts at
/// focal + e1·u + e2·v (u, v, energy from the sorted start points), moved back to where it enters
/// the domain. Logically it follows the stored rays; propagate() traces it directly.
struct PendingSet {
  std::size_t count = 0;
  Vec3 focal, e1, e2, d, inv_d;
  double min_fraction = 0.0;
};
/// A start point of the pending set in the beam plane and its ray's energy.
struct StartPoint {
  double u, v, energy;
};
/// What one propagate call decides before tracing (defined in ray_propagate.cpp).
struct TracePlan;
}  // namespace detail

class RayTracer {
 public:
  explicit RayTracer(const RayTracerSettings& settings);
  const RayTracerSettings& settings() const { return settings_; }

  /// (Re)builds the acceleration structure from the absorbers (and their normals, if the view
  /// has them). Call again whenever the absorbers moved or changed; the view is copied, it need
  /// not outlive the call.
  void set_absorbers(const AbsorberView& absorbers);
  /// Builds the grid's down map now (instead of when down_map_rays_per_absorber says), for a
  /// caller that knows the absorbers stay put under a vertical beam; the next set_absorbers()
  /// discards it. Changes no result, only the cost of the first queries of vertical rays.
  void build_down_map() { grid_.build_down_map(); }

  /// Advances the rays over [t, t + dt): creates the sets with t_k in that interval, moves
  /// every ray, and writes the energy deposited in each absorber during the step (J) into
  /// `energy_out` (overwritten; size = absorber count). Divide by dt for a power (eq. 57).
  void advance(const Beam& beam, double t, double dt, std::span<double> energy_out);

  /// Emits one set of rays for `state` carrying `set_energy` (J), with set index `set_index`
  /// (RNG key), appended to the live rays. Used by advance(); public for tests and tools.
  void emit_set(const BeamState& state, double set_energy, std::uint64_t set_index);
  /// Moves every live ray by `distance` (infinity: to its end), depositing into energy_out
  /// (added, not overwritten).
  void propagate(double distance, std::span<double> energy_out);

  /// The ledger, current after every call (a reference to the tracer's live ledger).
  /// Rays in flight, the ledger sums and the ray-set counter (checkpoints). The absorbers and
  /// settings are not included: restore() on a tracer built with the same settings and absorbers.
  void serialize(BinaryWriter& w) const;
  void restore(BinaryReader& r);
  const EnergyLedger& ledger() const { return ledger_; }
  std::size_t live_rays() const { return rays_.size() + pending_.count; }
  /// The live rays. A set just emitted is kept in compact form (start points in the beam plane
  /// and energies) and turned into rays inside the trace loop; this call writes it out first
  /// (not thread-safe against other calls on the same tracer).
  std::span<const Ray> rays() const {
    materialize();
    return {rays_.data(), rays_.size()};
  }
  const Box& domain() const { return domain_; }
  const SphereGrid& grid() const { return grid_; }

  /// Record the polyline of every ray of set `set_index` (start, each hit, end point).
  void record_ray_set(std::uint64_t set_index) { record_set_ = static_cast<std::int64_t>(set_index); }
  const std::vector<std::vector<Vec3>>& recorded_paths() const { return paths_; }

 private:
  using Hit = detail::TraceHit;
  using CompensatedSum = detail::CompensatedSum;
  using Block = detail::TraceBlock;
  template <class Reflectance>
  void propagate_impl(const Reflectance& reflectance, double distance, std::size_t begin,
                      std::span<double> energy_out);
  /// The trace's set-up (counts, domain and down-map choices, the pending set's start plane).
  detail::TracePlan plan_trace(double distance, std::size_t begin);
  /// Deposits the blocks' hits into energy_out in ray order (threads own absorber ranges).
  void deposit_hits(std::size_t nb, std::span<double> energy_out) const;
  /// Books the blocks' partial ledgers in block order and moves their live rays together.
  void gather_blocks(std::size_t begin, std::size_t nb);
  void propagate_from(double distance, std::size_t begin, std::span<double> energy_out);
  using PendingSet = detail::PendingSet;
  /// Step 1 of emit_set: start points in the beam plane, bin keys in the serpentine nb1i × nb1i
  /// bins of width 1/inv_h, Gaussian weights and their block sums (emit_u_, emit_v_, emit_w_,
  /// emit_key_, emit_partial_).
  void draw_start_points(std::size_t n, double R, bool sampled, bool weighted, std::uint64_t set_index,
                         int nb1i, double inv_h);
  Ray pending_ray(std::size_t j) const;
  /// Appends the pending set to rays_ (for rays(), checkpoints and a second emit_set).
  void materialize() const;
  /// Recounts the in-flight energy over the live rays (blocked, deterministic).
  void recount_in_flight();
  void publish_ledger();

  RayTracerSettings settings_;
  SphereGrid grid_;
  std::vector<Vec3> slot_normal_;  // unit absorber normals in grid-slot order; empty: sphere normals
  Box domain_;
  bool domain_given_ = false;
  bool domain_holds_grid_ = false;  // domain ⊇ grid bounds: hits need no domain test
  mutable std::vector<Ray, UninitializedAllocator<Ray>> rays_;
  mutable PendingSet pending_;
  std::vector<Block> blocks_;
  EnergyLedger ledger_;
  std::vector<CompensatedSum> ledger_partial_;
  CompensatedSum emitted_, absorbed_, escaped_, cut_off_;
  CompensatedSum in_flight_;  // Σ energy of the live rays (recounted after propagation)
  std::int64_t record_set_ = -1;
  std::vector<std::vector<Vec3>> paths_;
  std::uint64_t next_set_ = 0;
  std::uint64_t down_rays_ = 0;  // rays along −z traced since set_absorbers (builds the down map)
  std::vector<double> emit_u_, emit_v_, emit_w_;  // emission scratch
  std::vector<std::uint32_t> emit_key_;
  using StartPoint = detail::StartPoint;
  std::vector<StartPoint> emit_sorted_;  // the emitted set in stored (coherent) order
  std::vector<std::size_t> emit_bin_;
  std::vector<CompensatedSum> emit_partial_;
  bool started_ = false;
};

}  // namespace slmsim::laser
