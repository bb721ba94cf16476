#pragma once
// Cell lists building a half Verlet list with a skin (Allen & Tildesley §5.3).
// Cost O(N) per build; rebuilt only when some particle has moved more than half the skin
// since the last build. The pair order is deterministic (particle index, then cell order),
// and an incident-pair table (CSR) lets each particle gather its own contact forces in a
// fixed order, so sums are bit-identical for any thread count.
#include <cstdint>
#include <vector>

#include "slmsim/core/vec3.hpp"

namespace slmsim::spatial {

class VerletList {
 public:
  /// skin: absolute skin distance (m). Pairs (i, j), i < j, with |x_i − x_j| < r_i + r_j + skin,
  /// excluding pairs where both are static (i, j ≥ free_count).
  void build(const std::vector<Vec3>& x, const std::vector<double>& r, std::size_t free_count, double skin);
  /// True if some particle moved more than skin/2 since the last build (or never built,
  /// or the particle count changed).
  bool needs_rebuild(const std::vector<Vec3>& x) const;

  std::size_t pair_count() const { return first_.size(); }
  const std::vector<std::int32_t>& first() const { return first_; }
  const std::vector<std::int32_t>& second() const { return second_; }
  /// Incident pairs of particle i: entries [offset[i], offset[i+1]) of `incident`, each
  /// (pair index << 1) | role, role 0 if i is the pair's first particle, 1 if second; sorted by pair.
  const std::vector<std::int32_t>& incident_offset() const { return incident_offset_; }
  const std::vector<std::int32_t>& incident() const { return incident_; }
  std::size_t builds() const { return builds_; }
  void set_builds(std::size_t b) { builds_ = b; }
  /// Positions at the last build (for the half-skin displacement test).
  const std::vector<Vec3>& reference() const { return reference_; }
  bool built_for(std::size_t n) const { return builds_ > 0 && reference_.size() == n; }
  double skin() const { return skin_; }

 private:
  std::vector<std::int32_t> first_, second_, incident_offset_, incident_;
  std::vector<Vec3> reference_;
  std::vector<std::int32_t> cell_start_, cell_items_, pair_offset_;
  double skin_ = 0.0;
  std::size_t builds_ = 0;
};

}  // namespace slmsim::spatial
