// Ray propagation: the trace loop (parallel over fixed blocks of rays), the deposits in ray order
// and the ledger. Split from ray_tracer.cpp; the arithmetic and its order are unchanged.
#include <omp.h>

#include <algorithm>
#include <cmath>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "slmsim/core/error.hpp"
#include "slmsim/laser/ray_tracer.hpp"
#include "slmsim/laser/ray_tracer_internal.hpp"

namespace slmsim::laser {

using detail::block_size;
using detail::down_prefetch;
using detail::down_prefetch_bytes;
using detail::inf;

namespace detail {
struct TracePlan {
  std::size_t begin = 0, stored = 0, nr = 0, nb = 0;  // first ray, stored rays, all rays, blocks
  double distance = 0.0;
  bool first_only = false;
  std::size_t max_hits = 0;
  Box domain;
  bool fast_domain = false;    // every hit lies in the domain: test it only on a miss
  bool use_down = false;       // new rays of a set along −z query the grid's down map
  bool use_vertical = false;   // ... with its vertical kernel
  bool prefetch_down = false;  // prefetch the down-map block of a ray a few rays on
  bool split = false;          // first hit only, no paths, no normals: hits deferred per block
  bool common_start = false;   // the pending set starts on one common plane
  Vec3 start_focal;
  PendingSet ps;
  const StartPoint* start_points = nullptr;
  const Vec3* slot_normal = nullptr;
};
}  // namespace detail

namespace {

using detail::PendingSet;
using detail::StartPoint;
using detail::TraceBlock;
using detail::TracePlan;

/// A ray set along −z exactly (the usual beam), which the grid's down map serves.
template <class PendingSet>
bool ps_is_down(const PendingSet& ps) {
  return ps.count > 0 && ps.d.x == 0.0 && ps.d.y == 0.0 && ps.d.z == -1.0;
}

/// A first hit waiting for its physics: ray start p, direction d, energy e, distance t, grid slot.
struct DeferredHit {
  Vec3 p, d;
  double e, t;
  std::int64_t slot;
};

/// Cosine of incidence at a deferred hit (eq. 45 normal, eq. 48), as the trace loop computes it.
inline double deferred_cos(const SphereGrid& grid, const DeferredHit& h) {
  const Vec3 centre = grid.slot_centre(static_cast<std::size_t>(h.slot));
  const Vec3 p = h.p + h.d * h.t;
  const Vec3 pc = p - centre;
  const Vec3 n = pc * (1.0 / std::sqrt(norm2(pc)));  // eq. 45 (normalised: |p − c| = r only to rounding)
  return -dot(h.d, n);                               // eq. 48
}

/// Reflectance R of each deferred hit (any model, one at a time).
template <class Reflectance>
void deferred_reflectance(const Reflectance& reflectance, const SphereGrid& grid, const DeferredHit* hits,
                          std::size_t n, double* out) {
  for (std::size_t k = 0; k < n; ++k) out[k] = reflectance(deferred_cos(grid, hits[k]));
}

#if defined(__SSE2__)
/// Zohdi's model two hits at a time (SSE2): the operations of deferred_cos and
/// zohdi_reflectance in the same order, lane by lane, so R is the same number; std::clamp and
/// std::max become maxpd/minpd with the operand order that keeps their NaN and −0 results.
template <>
void deferred_reflectance(const ZohdiReflectance& reflectance, const SphereGrid& grid,
                          const DeferredHit* hits, std::size_t n, double* out) {
  const ZohdiReflectance& z = reflectance;
  const __m128d zero = _mm_setzero_pd(), one = _mm_set1_pd(1.0), two = _mm_set1_pd(2.0);
  const __m128d sign = _mm_set1_pd(-0.0);
  const __m128d n2 = _mm_set1_pd(z.n_ratio * z.n_ratio), mu = _mm_set1_pd(z.mu_ratio);
  const __m128d n2mu = _mm_set1_pd(z.n_ratio * z.n_ratio / z.mu_ratio);
  auto pair = [](double a, double b) { return _mm_set_pd(b, a); };
  std::size_t k = 0;
  for (; k + 1 < n; k += 2) {
    const DeferredHit& h0 = hits[k];
    const DeferredHit& h1 = hits[k + 1];
    const Vec3 c0 = grid.slot_centre(static_cast<std::size_t>(h0.slot));
    const Vec3 c1 = grid.slot_centre(static_cast<std::size_t>(h1.slot));
    const __m128d t = pair(h0.t, h1.t);
    const __m128d dx = pair(h0.d.x, h1.d.x), dy = pair(h0.d.y, h1.d.y), dz = pair(h0.d.z, h1.d.z);
    const __m128d px = _mm_add_pd(pair(h0.p.x, h1.p.x), _mm_mul_pd(dx, t));
    const __m128d py = _mm_add_pd(pair(h0.p.y, h1.p.y), _mm_mul_pd(dy, t));
    const __m128d pz = _mm_add_pd(pair(h0.p.z, h1.p.z), _mm_mul_pd(dz, t));
    const __m128d qx = _mm_sub_pd(px, pair(c0.x, c1.x));
    const __m128d qy = _mm_sub_pd(py, pair(c0.y, c1.y));
    const __m128d qz = _mm_sub_pd(pz, pair(c0.z, c1.z));
    const __m128d len2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(qx, qx), _mm_mul_pd(qy, qy)), _mm_mul_pd(qz, qz));
    const __m128d inv = _mm_div_pd(one, _mm_sqrt_pd(len2));
    const __m128d nx = _mm_mul_pd(qx, inv), ny = _mm_mul_pd(qy, inv), nz = _mm_mul_pd(qz, inv);
    const __m128d dn = _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, nx), _mm_mul_pd(dy, ny)), _mm_mul_pd(dz, nz));
    const __m128d cos_i = _mm_xor_pd(dn, sign);  // −dot(d, n)
    // zohdi_reflectance(cos_i, n̂, μ̂)
    const __m128d c = _mm_min_pd(one, _mm_max_pd(zero, _mm_andnot_pd(sign, cos_i)));  // clamp(|cos|, 0, 1)
    const __m128d s2 = _mm_max_pd(_mm_sub_pd(one, _mm_mul_pd(c, c)), zero);           // max(0, 1 − c²)
    const __m128d q2 = _mm_sub_pd(n2, s2);
    const __m128d tir = _mm_cmple_pd(q2, zero);
    const __m128d q = _mm_sqrt_pd(q2);
    const __m128d qm = _mm_div_pd(q, mu);
    const __m128d A = _mm_sub_pd(c, qm), B = _mm_add_pd(c, qm);
    const __m128d a = _mm_mul_pd(n2mu, c);
    const __m128d C = _mm_sub_pd(a, q), D = _mm_add_pd(a, q);
    const __m128d AD = _mm_mul_pd(A, D), CB = _mm_mul_pd(C, B), BD = _mm_mul_pd(B, D);
    const __m128d r =
        _mm_div_pd(_mm_add_pd(_mm_mul_pd(AD, AD), _mm_mul_pd(CB, CB)), _mm_mul_pd(_mm_mul_pd(two, BD), BD));
    const __m128d rc = _mm_min_pd(one, _mm_max_pd(zero, r));
    const __m128d R = _mm_or_pd(_mm_and_pd(tir, one), _mm_andnot_pd(tir, rc));
    _mm_storel_pd(out + k, R);
    _mm_storeh_pd(out + k + 1, R);
  }
  for (; k < n; ++k) out[k] = z(deferred_cos(grid, hits[k]));
}
#endif
/// The state of one ray while it is traced.
struct RayState {
  Vec3 p, d, inv_d;
  double e = 0.0, e_min = 0.0, remaining = 0.0;
  std::int64_t last = -1, path = -1;
  std::size_t nhits = 0;
  bool alive = true;
};

/// Ray r of the block: a stored ray, or a new ray of the pending set built here (the beam's 1/d
/// is shared).
[[gnu::always_inline]] inline void load_ray(const TracePlan& plan, const SphereGrid& grid, const Ray* rays,
                                            std::size_t r, RayState& s) {
  s.alive = true;
  s.remaining = plan.distance;
  s.nhits = 0;
  const bool stored = r < plan.stored;
  Ray ray;
  if (stored) {
    ray = rays[r];
  } else {
    const PendingSet& ps = plan.ps;
    if (plan.prefetch_down && r + down_prefetch < plan.nr) {  // the down-map block of a ray a few rays on
      const StartPoint& sq = plan.start_points[r + down_prefetch - plan.stored];
      __builtin_prefetch(grid.down_block(plan.start_focal + ps.e1 * sq.u + ps.e2 * sq.v));
    }
    ray =
        start_ray(ps, plan.start_focal, plan.start_points[r - plan.stored], plan.domain, !plan.common_start);
  }
  s.p = ray.position;
  s.d = ray.direction;
  s.inv_d = stored ? Vec3{1.0 / s.d.x, 1.0 / s.d.y, 1.0 / s.d.z} : plan.ps.inv_d;
  s.e = ray.energy;
  s.e_min = ray.min_energy;
  s.last = ray.last_hit >= 0 ? grid.slot_of(static_cast<std::size_t>(ray.last_hit)) : -1;
  s.path = ray.path;
}

/// Traces ray r from s until it ends, leaves the domain or has travelled s.remaining; books its
/// hits into blk (or defers the first hit in split mode).
template <class Reflectance>
[[gnu::always_inline]] inline void trace_ray(const Reflectance& reflectance, const TracePlan& plan,
                                             const SphereGrid& grid, std::vector<std::vector<Vec3>>& paths,
                                             std::size_t r, RayState& s, TraceBlock& blk,
                                             DeferredHit* deferred, std::size_t& ndeferred) {
  bool on_sphere = false;  // p lies on a sphere (after a hit or a pass-through)
  for (;;) {
    double te0 = 0.0, te1 = inf;
    double t_max = s.remaining;
    if (!plan.fast_domain) {
      if (!clip_to_box_inv(plan.domain, s.p, s.inv_d, te0, te1) || te1 < 0.0) {
        s.alive = false;
        break;
      }
      t_max = std::min(s.remaining, te1);
    }
    double t;
    // A new ray of the pending set (no sphere to skip, not on a sphere): the down map.
    const bool first_down = plan.use_down && r >= plan.stored && s.nhits == 0 && !on_sphere;
    const std::int64_t slot =
        first_down && plan.use_vertical ? grid.first_hit_down_vertical(s.p, s.d, s.inv_d, t_max, t)
        : first_down                    ? grid.first_hit_down(s.p, s.d, s.inv_d, t_max, s.last, t, on_sphere)
                                        : grid.first_hit_slot(s.p, s.d, s.inv_d, t_max, s.last, t, on_sphere);
    if (slot < 0) {
      // No absorber within reach: leave the domain or travel the rest of the step.
      if (plan.fast_domain && !(clip_to_box_inv(plan.domain, s.p, s.inv_d, te0, te1) && te1 >= 0.0)) {
        s.alive = false;
      } else if (te1 <= s.remaining) {
        s.p = s.p + s.d * te1;
        s.alive = false;
      } else {
        s.p = s.p + s.d * s.remaining;
      }
      break;
    }
    if (plan.split) {  // first hit only: the hit's physics is done below, for the whole block
      deferred[ndeferred++] = {s.p, s.d, s.e, t, slot};
      s.e = -1.0;
      s.alive = false;
      break;
    }
    s.p = s.p + s.d * t;
    s.remaining -= t;
    on_sphere = true;
    Vec3 n;
    if (plan.slot_normal != nullptr) {
      // The absorber's own plane through the entry point; from its inside side the ray does
      // not interact (it continues, skipping this sphere, which it is now inside anyway).
      n = plan.slot_normal[slot];
      if (!(dot(s.d, n) < 0.0)) {
        s.last = slot;
        continue;
      }
    } else {
      const Vec3 pc = s.p - grid.slot_centre(static_cast<std::size_t>(slot));
      n = pc * (1.0 / std::sqrt(norm2(pc)));  // eq. 45 (normalised: |p − c| = r only to rounding)
    }
    const double cos_i = -dot(s.d, n);  // eq. 48
    const double R = reflectance(cos_i);
    const double e_reflected = R * s.e;
    const double e_absorbed = s.e - e_reflected;  // eq. 37
    blk.hits.push_back({static_cast<std::uint32_t>(grid.id_of(static_cast<std::size_t>(slot))), e_absorbed});
    blk.absorbed.add(e_absorbed);
    s.e = e_reflected;
    s.last = slot;
    if (s.path >= 0) paths[static_cast<std::size_t>(s.path)].push_back(s.p);
    ++s.nhits;
    if (plan.first_only || s.e < s.e_min || s.nhits >= plan.max_hits || s.e == 0.0) {
      if (s.e > 0.0) {
        blk.cut_off.add(s.e);
        ++blk.rays_cut_off;
      }
      s.e = -1.0;  // marks "ended, already booked"
      s.alive = false;
      break;
    }
    s.d = reflect(s.d, n);  // eq. 44–47 (|n| = 1 to rounding, so |d| stays 1 to rounding)
    s.inv_d = {1.0 / s.d.x, 1.0 / s.d.y, 1.0 / s.d.z};
  }
}

/// Block b of the trace: its rays traced in order, live rays compacted to the block's front
/// (write index ≤ read index), hits and partial ledger in blk.
template <class Reflectance>
void trace_block(const Reflectance& reflectance, const TracePlan& plan, const SphereGrid& grid, Ray* rays,
                 std::vector<std::vector<Vec3>>& paths, TraceBlock& blk, std::size_t b) {
  const std::size_t r0 = plan.begin + b * block_size, r1 = std::min(plan.nr, r0 + block_size);
  blk.hits.clear();
  blk.absorbed = blk.escaped = blk.cut_off = detail::CompensatedSum{};
  blk.rays_escaped = blk.rays_cut_off = 0;
  std::size_t alive_count = 0;
  DeferredHit deferred[block_size];
  std::size_t ndeferred = 0;
  for (std::size_t r = r0; r < r1; ++r) {
    RayState s;
    load_ray(plan, grid, rays, r, s);
    if (!is_finite(s.p)) {
      blk.escaped.add(s.e);
      ++blk.rays_escaped;
      continue;
    }
    trace_ray(reflectance, plan, grid, paths, r, s, blk, deferred, ndeferred);
    if (!s.alive && s.e >= 0.0) {  // escaped (energy e leaves the domain)
      if (s.e > 0.0) {
        blk.escaped.add(s.e);
        ++blk.rays_escaped;
      }
    }
    if (s.path >= 0) {
      auto& poly = paths[static_cast<std::size_t>(s.path)];
      if (is_finite(s.p) && !(poly.back() == s.p)) poly.push_back(s.p);
    }
    if (s.alive) {  // compact the live rays to the front of the block (write index ≤ read index)
      Ray& dst = rays[r0 + alive_count++];
      dst.position = s.p;
      dst.direction = s.d;
      dst.energy = s.e;
      dst.min_energy = s.e_min;
      dst.last_hit = s.last >= 0 ? grid.id_of(static_cast<std::size_t>(s.last)) : -1;
      dst.path = s.path;
    }
  }
  // First-hit-only mode: the hits of the block, in ray order (so the sums and the hit list
  // are the same as when each hit is processed at once). Done as a separate loop, the
  // square roots and divisions of different rays overlap instead of forming one long chain
  // per ray behind the next ray's grid query.
  double reflectance_of[block_size];
  deferred_reflectance(reflectance, grid, deferred, ndeferred, reflectance_of);
  for (std::size_t k = 0; k < ndeferred; ++k) {
    const DeferredHit& h = deferred[k];
    const double e_reflected = reflectance_of[k] * h.e;
    const double e_absorbed = h.e - e_reflected;  // eq. 37
    blk.hits.push_back(
        {static_cast<std::uint32_t>(grid.id_of(static_cast<std::size_t>(h.slot))), e_absorbed});
    blk.absorbed.add(e_absorbed);
    if (e_reflected > 0.0) {  // the reflected part is dropped (booked as cut off)
      blk.cut_off.add(e_reflected);
      ++blk.rays_cut_off;
    }
  }
  blk.alive = alive_count;
}

}  // namespace

detail::TracePlan RayTracer::plan_trace(double distance, std::size_t begin) {
  TracePlan plan;
  plan.begin = begin;
  plan.stored = rays_.size();  // rays_[0, stored), then the pending set
  plan.nr = plan.stored + pending_.count;
  plan.nb = (plan.nr - begin + block_size - 1) / block_size;
  plan.distance = distance;
  plan.first_only = settings_.absorb_first_hit_only;
  plan.max_hits = settings_.max_hits_per_ray;
  plan.domain = domain_;
  plan.fast_domain = domain_holds_grid_;
  // A pending set along −z: its rays' first queries go through the grid's down map (the same
  // results, about half the instructions of the DDA query and ~2 mispredicted branches less per
  // ray), built once down_map_rays_per_absorber (default 8) such rays per absorber met these
  // absorbers, or at once by build_down_map(). The build (~1500 instructions, ~0.3 µs per absorber
  // at 10⁵) costs about what tracing 3 first-hit rays per absorber does; if the absorbers change
  // right after it, it has added at most ~35 % to the first-hit work done since they were set.
  const bool down = ps_is_down(pending_);
  if (down) {
    down_rays_ += pending_.count;
    if (!grid_.has_down_map() &&
        static_cast<double>(down_rays_) >=
            settings_.down_map_rays_per_absorber * static_cast<double>(grid_.sphere_count()))
      grid_.build_down_map();
  }
  plan.use_down = down && grid_.has_down_map();
  plan.use_vertical = plan.use_down && grid_.has_vertical_kernel();  // d is (0, 0, −1): ps_is_down
  // Prefetching pays only for a map that does not stay in cache (at 10³ spheres it is 0.23 MB and
  // the prefetch's ~40 instructions per ray are pure cost).
  if (plan.use_down) {  // the map's size: 64 bytes per pixel of a quarter cell (the pixel count is bounded)
    const Vec3 gs = grid_.bounds().size();
    const double pix = 0.25 * grid_.cell_size();
    const double pixels = std::min((gs.x / pix + 1.0) * (gs.y / pix + 1.0),
                                   64.0 * static_cast<double>(grid_.sphere_count()) + 64.0);
    plan.prefetch_down = 64.0 * pixels > static_cast<double>(down_prefetch_bytes);
  }
  plan.ps = pending_;
  plan.start_points = emit_sorted_.data();
  // First hit only and no paths recorded: hits are queued per block and processed after the
  // block's queries (same order, same numbers).
  // Per-absorber normals (plane reflection, pass-through from inside) are handled hit by hit.
  plan.slot_normal = slot_normal_.empty() ? nullptr : slot_normal_.data();
  plan.split = plan.first_only && paths_.empty() && plan.slot_normal == nullptr;
  // Instantaneous mode with every absorber inside the domain: where on its line a new ray
  // starts does not matter as long as it is not past the first absorber it could meet (no
  // absorber lies outside the grid bounds, and the ray is traced to its end). So the pending set
  // starts on one common plane, t_lo = min over the grid bounds' corners of (x − focal)·d along the
  // axis (it touches the bounds: for a beam along an axis the rays start on the bounds' face and
  // the query needs no clipping), instead of being clipped to the domain ray by ray. Same hits
  // (up to a start inside a sphere touching the face by rounding, ~10⁻¹⁹ m: a fraction ~10⁻¹⁷ of
  // the rays); a miss escapes either way.
  plan.common_start = plan.fast_domain && distance == inf;
  plan.start_focal = plan.ps.focal;
  if (plan.common_start && plan.ps.count > 0) {
    double t_lo = inf;
    const Box& gb = grid_.bounds();
    for (int c = 0; c < 8; ++c) {
      const Vec3 x{(c & 1) ? gb.hi.x : gb.lo.x, (c & 2) ? gb.hi.y : gb.lo.y, (c & 4) ? gb.hi.z : gb.lo.z};
      t_lo = std::min(t_lo, dot(x - plan.ps.focal, plan.ps.d));
    }
    plan.start_focal = plan.ps.focal + plan.ps.d * t_lo;
  }
  return plan;
}

template <class Reflectance>
void RayTracer::propagate_impl(const Reflectance& reflectance, double distance, std::size_t begin,
                               std::span<double> energy_out) {
  if (begin >= rays_.size() + pending_.count) return;
  const TracePlan plan = plan_trace(distance, begin);
  rays_.resize(plan.nr);  // room for the live rays of the pending set (not initialised)
  if (blocks_.size() < plan.nb) blocks_.resize(plan.nb);
  const std::size_t nb = plan.nb;

  // 1. Trace (parallel over fixed blocks of rays). The tracer works with grid slots (the
  //    grid's cell-ordered numbering) and converts to absorber indices at the block edges.
  const SphereGrid& grid = grid_;
  Ray* rays = rays_.data();
  std::vector<std::vector<Vec3>>& paths = paths_;
  TraceBlock* blocks = blocks_.data();
#pragma omp parallel for schedule(dynamic, 1) if (nb > 1)
  for (std::size_t b = 0; b < nb; ++b) trace_block(reflectance, plan, grid, rays, paths, blocks[b], b);
  pending_.count = 0;  // every pending ray was traced (and, if alive, is now in rays_)

  deposit_hits(nb, energy_out);  // 2.
  gather_blocks(begin, nb);      // 3.
}

void RayTracer::deposit_hits(std::size_t nb, std::span<double> energy_out) const {
  // 2. Deposits in ray order; each thread owns a range of absorbers and adds only into it,
  //    so every absorber sees its hits in the same order for any thread count.
  std::size_t total_hits = 0;
  for (std::size_t b = 0; b < nb; ++b) total_hits += blocks_[b].hits.size();
  const std::size_t na = energy_out.size();
  double* out = energy_out.data();
  const Block* blocks = blocks_.data();
#pragma omp parallel if (total_hits > 32768 && na > 64)
  {
    const std::size_t nt = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t tid = static_cast<std::size_t>(omp_get_thread_num());
    const std::uint32_t lo = static_cast<std::uint32_t>(na * tid / nt);
    const std::uint32_t width = static_cast<std::uint32_t>(na * (tid + 1) / nt) - lo;
    for (std::size_t b = 0; b < nb; ++b) {
      const Hit* hits = blocks[b].hits.data();
      const std::size_t nh = blocks[b].hits.size();
      if (nt == 1) {
        for (std::size_t k = 0; k < nh; ++k) out[hits[k].absorber] += hits[k].energy;
      } else {
        for (std::size_t k = 0; k < nh; ++k)
          if (hits[k].absorber - lo < width) out[hits[k].absorber] += hits[k].energy;
      }
    }
  }
}

void RayTracer::gather_blocks(std::size_t begin, std::size_t nb) {
  // 3. Ledger (block partials in block order) and the live rays moved together (in order).
  std::size_t kept = begin;
  for (std::size_t b = 0; b < nb; ++b) {
    const Block& blk = blocks_[b];
    absorbed_.add(blk.absorbed);
    escaped_.add(blk.escaped);
    cut_off_.add(blk.cut_off);
    ledger_.hits += blk.hits.size();
    ledger_.rays_escaped += blk.rays_escaped;
    ledger_.rays_cut_off += blk.rays_cut_off;
    const std::size_t r0 = begin + b * block_size;
    if (blk.alive > 0 && r0 != kept)
      std::move(rays_.begin() + static_cast<std::ptrdiff_t>(r0),
                rays_.begin() + static_cast<std::ptrdiff_t>(r0 + blk.alive),
                rays_.begin() + static_cast<std::ptrdiff_t>(kept));
    kept += blk.alive;
  }
  rays_.resize(kept);
}

void RayTracer::propagate(double distance, std::span<double> energy_out) {
  propagate_from(distance, 0, energy_out);
}

void RayTracer::propagate_from(double distance, std::size_t begin, std::span<double> energy_out) {
  require(energy_out.size() == grid_.sphere_count(),
          "ray tracer: output span size differs from absorber count");
  require(distance >= 0.0, "ray propagation distance must be >= 0");
  std::visit([&](const auto& model) { propagate_impl(model, distance, begin, energy_out); },
             settings_.reflectance);
  recount_in_flight();
  publish_ledger();
}

}  // namespace slmsim::laser
