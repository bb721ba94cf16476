// Constants shared by the ray tracer's translation units (ray_tracer.cpp, ray_set.cpp,
// ray_propagate.cpp); internal to src/slmsim/laser/.
#pragma once

#include <cstddef>
#include <limits>

#include "slmsim/laser/ray_tracer.hpp"
#include "slmsim/laser/sphere_grid.hpp"

namespace slmsim::laser::detail {

inline constexpr double inf = std::numeric_limits<double>::infinity();
// Rays per work block (fixed: keeps results thread-count independent).
inline constexpr std::size_t block_size = 256;
// Values per partial sum in the deterministic blocked sums.
inline constexpr std::size_t sum_block = 4096;
// New vertical rays: the down-map block of the ray this many rays on is prefetched (at 10⁵ spheres
// the block is not in cache, and its load held ~45 % of the query's time).
inline constexpr std::size_t down_prefetch = 8;
inline constexpr std::size_t down_prefetch_bytes = std::size_t{1} << 20;  // maps larger than this

/// The ray of start point sp of the pending set ps, the beam plane through `focal`: no hit yet,
/// no recorded path. With `clip` it is moved back along the axis to where the beam enters
/// `domain`; a ray that never enters keeps its start point (propagate() books it as escaped).
[[gnu::always_inline]] inline Ray start_ray(const PendingSet& ps, const Vec3& focal, const StartPoint& sp,
                                            const Box& domain, bool clip) {
  Ray ray;
  ray.position = focal + ps.e1 * sp.u + ps.e2 * sp.v;
  ray.direction = ps.d;
  ray.energy = sp.energy;
  ray.min_energy = ps.min_fraction * ray.energy;
  ray.last_hit = -1;
  ray.path = -1;
  double s0, s1;
  if (clip && clip_to_box_inv(domain, ray.position, ps.inv_d, s0, s1) && s1 >= 0.0)
    ray.position = ray.position + ps.d * s0;
  return ray;
}

}  // namespace slmsim::laser::detail
