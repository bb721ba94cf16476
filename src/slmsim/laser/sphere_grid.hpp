#pragma once
// Uniform grid over spheres with 3D-DDA traversal (Amanatides & Woo 1987) and exact
// ray–sphere intersection: the acceleration structure of the ray tracer.
//
// The spheres are sorted by the cell of their centre (counting sort) and copied into one
// array of 32-byte records (x, y, z, r²) in that order; each cell lists (CSR) the records of
// every sphere whose bounding box overlaps it, so a cell's candidates lie close together in
// memory and the structure is 32 + 4·(cells per sphere) bytes per sphere. A query walks the cells along the
// ray segment in order and stops at the first cell whose exit distance is beyond the nearest hit found so
// far, so the cost grows with the number of cells crossed, not with the number of spheres. Exact intersection
// along the whole segment means no tunnelling, whatever the step length.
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

namespace detail {
/// One slab of the box test; false when the line is parallel to the slab and outside it.
inline bool clip_slab(double lo, double hi, double o, double inv, double& t0, double& t1) {
  if (std::isinf(inv)) return !(o < lo || o > hi);  // parallel to the slab
  double ta = (lo - o) * inv, tb = (hi - o) * inv;
  if (ta > tb) std::swap(ta, tb);
  t0 = std::max(t0, ta);
  t1 = std::min(t1, tb);
  return true;
}
}  // namespace detail

/// Slab test with precomputed inverse direction inv_d = 1/d (components may be ±inf).
inline bool clip_to_box_inv(const Box& box, const Vec3& p, const Vec3& inv_d, double& t_enter,
                            double& t_exit) {
  double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
  // Axis by axis with named members (Vec3::operator[] is a select chain the compiler does not
  // always fold in this hot path).
  if (!detail::clip_slab(box.lo.x, box.hi.x, p.x, inv_d.x, t0, t1) ||
      !detail::clip_slab(box.lo.y, box.hi.y, p.y, inv_d.y, t0, t1) ||
      !detail::clip_slab(box.lo.z, box.hi.z, p.z, inv_d.z, t0, t1))
    return false;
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
  /// Same, also returning the hit sphere's centre (read from the packed copy, which is
  /// already in cache: no second lookup into the absorber arrays).
  std::int64_t first_hit(const Vec3& p, const Vec3& d, double t_max, std::int64_t skip, double& t_hit,
                         Vec3& centre) const {
    return first_hit(p, d, Vec3{1.0 / d.x, 1.0 / d.y, 1.0 / d.z}, t_max, skip, t_hit, centre);
  }
  /// Same with the inverse direction 1/d precomputed by the caller.
  std::int64_t first_hit(const Vec3& p, const Vec3& d, const Vec3& inv_d, double t_max, std::int64_t skip,
                         double& t_hit, Vec3& centre) const {
    const std::int64_t s =
        first_hit_slot(p, d, inv_d, t_max, skip >= 0 ? slot_of(static_cast<std::size_t>(skip)) : -1, t_hit);
    if (s < 0) return -1;
    centre = slot_centre(static_cast<std::size_t>(s));
    return id_of(static_cast<std::size_t>(s));
  }

  /// The query in terms of slots (the grid's own numbering of the spheres, in cell order):
  /// returns the slot of the nearest sphere entered, or −1; `skip_slot` is a slot (or −1).
  /// The tracer works with slots and converts with id_of / slot_of at the boundaries.
  /// `on_sphere`: p lies on a sphere of the grid (a ray just reflected), so it is inside the
  /// grid's bounds up to rounding and needs no clipping.
  std::int64_t first_hit_slot(const Vec3& p, const Vec3& d, const Vec3& inv_d, double t_max,
                              std::int64_t skip_slot, double& t_hit, bool on_sphere = false) const;

  /// Top-down map for rays along −z (the usual beam): the bounds' (x, y) footprint cut into square
  /// pixels, each listing the spheres whose bounding box overlaps it and whose top lies above the
  /// lowest height L at which a sphere covering the whole pixel is entered (no first hit of a ray
  /// through that pixel from above lies below L). Built on demand (build() discards it).
  void build_down_map();
  bool has_down_map() const { return !pix_.empty(); }
  /// first_hit_slot for d = (0, 0, −1) exactly, through the down map (has_down_map()): the same
  /// candidates' entry distances computed with the same operations, so the same result (the same
  /// slot and t); when the nearest listed hit lies below L + margin (a ray that starts inside or
  /// below the covering sphere, or skips it), it defers to first_hit_slot.
  std::int64_t first_hit_down(const Vec3& p, const Vec3& d, const Vec3& inv_d, double t_max,
                              std::int64_t skip_slot, double& t_hit, bool on_sphere = false) const;
  /// The down map is built and the CPU has AVX2: first_hit_down_vertical may be called.
  bool has_vertical_kernel() const { return down_avx2_ && has_down_map(); }
  /// first_hit_down for a ray along −z (d = (0, 0, −1), signed zeros allowed) that skips no sphere
  /// and does not start on one (a new ray of a vertical beam), four candidates at a time with AVX2
  /// (has_vertical_kernel()). The same slot and t as first_hit_slot.
  std::int64_t first_hit_down_vertical(const Vec3& p, const Vec3& d, const Vec3& inv_d, double t_max,
                                       double& t_hit) const;
  /// The address of the down-map block a vertical ray starting at p reads (has_down_map()), for
  /// the tracer to prefetch a few rays ahead (__builtin_prefetch at the call site: in a function
  /// of its own GCC takes the prefetch for a call without effect and drops it).
  const void* down_block(const Vec3& p) const { return &pixel_at(p); }
  /// Mean number of candidates per pixel of the down map (diagnostics).
  double down_map_mean_list() const {
    return pix_.empty() ? 0.0 : static_cast<double>(pix_listed_) / static_cast<double>(pix_.size());
  }

  /// Absorber index of a slot and slot of an absorber index.
  std::int64_t id_of(std::size_t slot) const { return slot_id_[slot]; }
  std::int64_t slot_of(std::size_t id) const { return id_slot_[id]; }
  Vec3 slot_centre(std::size_t slot) const { return {rec_[slot].x, rec_[slot].y, rec_[slot].z}; }

  const Box& bounds() const { return bounds_; }
  std::size_t sphere_count() const { return rec_.size(); }
  double cell_size() const { return cell_; }
  std::size_t cell_count() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }
  std::size_t item_count() const { return item_.size(); }
  Vec3 centre(std::size_t i) const { return slot_centre(static_cast<std::size_t>(id_slot_[i])); }
  double radius(std::size_t i) const { return radii_[i]; }

 private:
  /// One sphere, 32 bytes (one half cache line): centre and squared radius.
  struct alignas(32) Record {
    double x, y, z, r2;
  };
  Box bounds_;
  Vec3 origin_;
  double cell_ = 1.0, inv_cell_ = 1.0;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint32_t> cell_start_;  // CSR: entries of cell c are item_[cell_start_[c] .. [c+1])
  std::vector<std::uint32_t> item_;        // slots of the spheres overlapping each cell, ascending
  std::vector<Record> rec_;                // sphere records in slot order (sorted by centre cell)
  std::vector<std::uint32_t> slot_id_, id_slot_;
  std::vector<double> radii_;
  // Down map (build_down_map): pixel k = i + npx_·j has one 64-byte block (one cache line): L − margin
  // and its list, in the order a top-down DDA meets them (top cell descending, then slot), padded
  // to a multiple of 4 entries with copies of its first entry (a copy never wins: ties go to the
  // earlier entry); up to 12 entries lie in the block itself, a longer list in pix_item_.
  static constexpr std::uint32_t inline_items = 12;
  struct alignas(64) PixelBlock {
    double floor;
    std::uint32_t count;  // entries, padded
    std::uint32_t begin;  // the list in pix_item_ when count > inline_items
    std::uint32_t item[inline_items];
  };
  const std::uint32_t* pixel_list(const PixelBlock& b) const {
    return b.count <= inline_items ? b.item : pix_item_.data() + b.begin;
  }
  /// The down-map block of the pixel under p (clamped to the map).
  const PixelBlock& pixel_at(const Vec3& p) const {
    const int i = std::clamp(static_cast<int>((p.x - origin_.x) * inv_pix_), 0, npx_ - 1);
    const int j = std::clamp(static_cast<int>((p.y - origin_.y) * inv_pix_), 0, npy_ - 1);
    return pix_[static_cast<std::size_t>(i) + static_cast<std::size_t>(npx_) * static_cast<std::size_t>(j)];
  }
  /// The two ends first_hit_down shares between its kernels: the segment's end t1 as first_hit_slot
  /// clips it for a start outside the bounds (false: the segment misses them), and the result from
  /// the nearest listed candidate (best, best_slot) of pixel h.
  [[gnu::always_inline]] bool clip_down(const Vec3& p, const Vec3& inv_d, double t_max, bool on_sphere,
                                        double& t1) const;
  [[gnu::always_inline]] std::int64_t resolve_down(const PixelBlock& h, double best, std::int64_t best_slot,
                                                   double t1, const Vec3& p, const Vec3& d, const Vec3& inv_d,
                                                   double t_max, std::int64_t skip, double& t_hit,
                                                   bool on_sphere) const;
  // The stages of build_down_map: pixel size, each sphere's pixel range, the spheres in column
  // order and in top-down DDA order (with their tops), the floors L per pixel, the lists.
  struct PixelRange {
    std::int32_t i0, i1, j0, j1;
  };
  void size_down_pixels();
  std::vector<PixelRange> down_pixel_ranges() const;
  std::vector<std::uint32_t> down_column_order() const;
  std::vector<std::uint32_t> down_top_order(std::vector<double>& top) const;
  std::vector<double> down_floors(const std::vector<PixelRange>& range,
                                  const std::vector<std::uint32_t>& order) const;
  void fill_down_lists(const std::vector<PixelRange>& range, const std::vector<std::uint32_t>& order,
                       const std::vector<double>& L, double margin);
  double pix_size_ = 1.0, inv_pix_ = 1.0;
  int npx_ = 0, npy_ = 0;
  std::vector<PixelBlock> pix_;
  std::vector<std::uint32_t> pix_item_;  // lists longer than inline_items
  std::size_t pix_listed_ = 0;           // entries before padding
  bool down_avx2_ = false;               // the CPU has AVX2: four candidates per instruction
};

}  // namespace slmsim::laser
