#pragma once
// Uniform grid over spheres with 3D-DDA traversal (Amanatides & Woo 1987) and exact
// ray–sphere intersection: the acceleration structure of the ray tracer.
//
// Each sphere is listed in every cell its bounding box overlaps; the sphere data of a cell
// are stored contiguously (structure of arrays), so a cell's candidates are tested in one
// tight loop. A query walks the cells along the ray segment in order and stops at the first
// cell whose exit distance is beyond the nearest hit found so far, so the cost grows with
// the number of cells crossed, not with the number of spheres. Exact intersection along the
// whole segment means no tunnelling, whatever the step length.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "slmsim/core/vec3.hpp"
#include "slmsim/laser/geometry.hpp"

namespace slmsim::laser {

/// Entry distance t ≥ 0 of the ray p + t d (|d| = 1) into the sphere (c, r): the smaller
/// root of |p + t d − c|² = r². Returns false when the ray misses, when it starts inside
/// the sphere, or when the sphere lies behind.
inline bool intersect_sphere(const Vec3& p, const Vec3& d, const Vec3& c, double r, double& t) {
  const Vec3 oc = c - p;
  const double b = dot(oc, d);
  const double c2 = dot(oc, oc) - r * r;
  const double disc = b * b - c2;
  if (c2 <= 0.0 || disc < 0.0 || b <= 0.0) return false;
  t = c2 / (b + std::sqrt(disc));  // = b − sqrt(disc) without cancellation
  return true;
}

/// Specular reflection of direction d at unit normal n (thesis eq. 44–47: mirror at the tangent plane).
constexpr Vec3 reflect(const Vec3& d, const Vec3& n) { return d - n * (2.0 * dot(d, n)); }

/// Slab test with precomputed inverse direction inv_d = 1/d (components may be ±inf).
inline bool clip_to_box_inv(const Box& box, const Vec3& p, const Vec3& inv_d, double& t_enter,
                            double& t_exit) {
  double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double o = p[a], inv = inv_d[a];
    if (std::isinf(inv)) {  // parallel to the slab
      if (o < box.lo[a] || o > box.hi[a]) return false;
      continue;
    }
    double ta = (box.lo[a] - o) * inv, tb = (box.hi[a] - o) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  t_enter = t0;
  t_exit = t1;
  return t0 <= t1;
}

/// Distances [t_enter, t_exit] of the line p + t d inside `box`; false if it misses.
inline bool clip_to_box(const Box& box, const Vec3& p, const Vec3& d, double& t_enter, double& t_exit) {
  // 1/±0 = ±inf marks the axes the line is parallel to, as clip_to_box_inv expects.
  return clip_to_box_inv(box, p, {1.0 / d.x, 1.0 / d.y, 1.0 / d.z}, t_enter, t_exit);
}

class SphereGrid {
 public:
  SphereGrid() = default;
  /// cell_size 0: 2 × the mean radius.
  void build(const AbsorberView& absorbers, double cell_size = 0.0);

  /// Nearest sphere entered by p + t d, 0 < t ≤ t_max (|d| = 1), ignoring sphere `skip`
  /// (the one the ray just left); returns its index and sets t_hit, or −1.
  std::int64_t first_hit(const Vec3& p, const Vec3& d, double t_max, std::int64_t skip, double& t_hit) const {
    Vec3 centre;
    return first_hit(p, d, t_max, skip, t_hit, centre);
  }
  /// Same, also returning the hit sphere's centre (read from the cell's packed copy, which is
  /// already in cache: no second lookup into the absorber arrays).
  std::int64_t first_hit(const Vec3& p, const Vec3& d, double t_max, std::int64_t skip, double& t_hit,
                         Vec3& centre) const {
    return first_hit(p, d, Vec3{1.0 / d.x, 1.0 / d.y, 1.0 / d.z}, t_max, skip, t_hit, centre);
  }
  /// Same with the inverse direction 1/d precomputed by the caller.
  std::int64_t first_hit(const Vec3& p, const Vec3& d, const Vec3& inv_d, double t_max, std::int64_t skip,
                         double& t_hit, Vec3& centre) const;

  const Box& bounds() const { return bounds_; }
  std::size_t sphere_count() const { return centres_.size(); }
  double cell_size() const { return cell_; }
  std::size_t cell_count() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }
  std::size_t item_count() const { return item_id_.size(); }
  const Vec3& centre(std::size_t i) const { return centres_[i]; }
  double radius(std::size_t i) const { return radii_[i]; }

 private:
  Box bounds_;
  Vec3 origin_;
  double cell_ = 1.0, inv_cell_ = 1.0;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint32_t> cell_start_;
  std::vector<double> item_x_, item_y_, item_z_, item_r2_;
  std::vector<std::uint32_t> item_id_;
  std::vector<Vec3> centres_;
  std::vector<double> radii_;
};

}  // namespace slmsim::laser
