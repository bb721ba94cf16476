// Constants shared by the ray tracer's translation units (ray_tracer.cpp, ray_set.cpp,
// ray_propagate.cpp); internal to src/slmsim/laser/.
#pragma once

#include <cstddef>
#include <limits>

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

}  // namespace slmsim::laser::detail
