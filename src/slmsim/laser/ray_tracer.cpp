#include "slmsim/laser/ray_tracer.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/core/rng.hpp"

namespace slmsim::laser {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();
constexpr std::size_t block_size =
    256;  // rays per work block (fixed: keeps results thread-count independent)
constexpr std::size_t sum_block = 4096;  // values per partial sum in the deterministic blocked sums
// New vertical rays: the down-map block of the ray this many rays on is prefetched (at 10⁵ spheres
// the block is not in cache, and its load held ~45 % of the query's time).
constexpr std::size_t down_prefetch = 8;
constexpr std::size_t down_prefetch_bytes = std::size_t{1} << 20;  // maps larger than this

bool box_holds(const Box& outer, const Box& inner) {
  return !outer.empty() && !inner.empty() && outer.lo.x <= inner.lo.x && outer.lo.y <= inner.lo.y &&
         outer.lo.z <= inner.lo.z && outer.hi.x >= inner.hi.x && outer.hi.y >= inner.hi.y &&
         outer.hi.z >= inner.hi.z;
}

/// e^x for −2 ≤ x ≤ 0 (the Gaussian weights e^{−2ρ²/R²}, ρ ≤ R) in plain arithmetic, so that
/// the weight loop vectorises (std::exp is a library call per ray). x = k ln2 + r with
/// k = round(x/ln2) ∈ {−3, …, 0} and |r| ≤ ln2/2 (Cody–Waite: k·ln2_hi is exact), e^r by its
/// Taylor polynomial of degree 13 (truncation < 5·10⁻¹⁸ relative), 2^k from the exponent bits.
/// Differs from glibc's exp by at most 2 ulp (3.4·10⁻¹⁶ relative; 2·10⁷ points on [−2, 0]);
/// the weights are normalised afterwards, so only their ratios matter.
inline double gaussian_weight_exp(double x) {
  constexpr double log2e = 1.4426950408889634, magic = 0x1.8p52;
  constexpr double ln2_hi = 0x1.62e42fefa39efp-1, ln2_lo = 0x1.abc9e3b39803fp-56;
  const double km = x * log2e + magic;  // round to nearest: k in the low mantissa bits
  const double k = km - magic;
  const double r = (x - k * ln2_hi) - k * ln2_lo;
  double q = 1.0 / 6227020800.0;  // 1/13!
  q = q * r + 1.0 / 479001600.0;
  q = q * r + 1.0 / 39916800.0;
  q = q * r + 1.0 / 3628800.0;
  q = q * r + 1.0 / 362880.0;
  q = q * r + 1.0 / 40320.0;
  q = q * r + 1.0 / 5040.0;
  q = q * r + 1.0 / 720.0;
  q = q * r + 1.0 / 120.0;
  q = q * r + 1.0 / 24.0;
  q = q * r + 1.0 / 6.0;
  q = q * r + 0.5;
  q = q * r + 1.0;
  q = q * r + 1.0;
  // 2^k: the low 12 bits of km's mantissa are k (two's complement) → the exponent field.
  const std::uint64_t scale = (std::bit_cast<std::uint64_t>(km) << 52) + (std::uint64_t{1023} << 52);
  return q * std::bit_cast<double>(scale);
}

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
}  // namespace

// Neumaier's compensated summation step.
// Both branches are computed and one is selected (no data-dependent branch in the hot loops).
void RayTracer::CompensatedSum::add(double x) {
  const double t = sum + x;
  const double a = (sum - t) + x, b = (x - t) + sum;
  comp += std::fabs(sum) >= std::fabs(x) ? a : b;
  sum = t;
}

RayTracer::RayTracer(const RayTracerSettings& settings) : settings_(settings) {
  require(settings_.set_interval > 0.0 && std::isfinite(settings_.set_interval),
          "ray-set interval must be > 0 s");
  require(settings_.rays_per_set < (std::size_t{1} << 32), "rays per set must be < 2^32");
  require(settings_.speed_reduction >= 0.0 && std::isfinite(settings_.speed_reduction),
          "ray speed reduction k_reduce must be >= 0 (0 = instantaneous)");
  require(
      settings_.speed_reduction == 0.0 || settings_.speed_reduction >= 1.0,
      "ray speed reduction k_reduce must be >= 1 (rays cannot be faster than light) or 0 (instantaneous)");
  require(settings_.min_energy_fraction >= 0.0 && settings_.min_energy_fraction < 1.0,
          "minimum ray energy fraction must lie in [0, 1)");
  require(settings_.max_hits_per_ray >= 1, "max hits per ray must be >= 1");
  require(settings_.domain_margin >= 0.0, "domain margin must be >= 0");
  require(settings_.down_map_rays_per_absorber >= 0.0, "down-map threshold must be >= 0 rays per absorber");
  validate(settings_.reflectance);
  domain_given_ = !settings_.domain.empty();
  domain_ = settings_.domain;
}

void RayTracer::set_absorbers(const AbsorberView& absorbers) {
  materialize();                                // a pending set was emitted into the old domain
  grid_.build(absorbers, settings_.cell_size);  // validates the view (normals included)
  down_rays_ = 0;
  slot_normal_.clear();
  if (!absorbers.normals.empty()) {
    slot_normal_.resize(grid_.sphere_count());
    for (std::size_t slot = 0; slot < slot_normal_.size(); ++slot)
      slot_normal_[slot] = normalized(absorbers.normals[static_cast<std::size_t>(grid_.id_of(slot))]);
  }
  if (!domain_given_) {
    double rmax = 0.0;
    for (double r : absorbers.radii) rmax = std::max(rmax, r);
    const double m = settings_.domain_margin > 0.0 ? settings_.domain_margin : 2.0 * rmax;
    domain_ = grid_.bounds();
    if (!domain_.empty()) {
      domain_.lo -= Vec3{m, m, m};
      domain_.hi += Vec3{m, m, m};
    }
  }
  domain_holds_grid_ = box_holds(domain_, grid_.bounds());
}

void RayTracer::emit_set(const BeamState& state, double set_energy, std::uint64_t set_index) {
  const std::size_t n = settings_.rays_per_set;
  if (n == 0 || !(set_energy > 0.0)) return;
  require(std::isfinite(set_energy), "ray set energy must be finite");
  require(state.radius > 0.0, "beam radius must be > 0");
  require(!domain_.empty(), "ray tracer: no domain (set absorbers or give a domain box)");
  const Vec3 d = normalized(state.direction);
  Vec3 e1, e2;
  orthonormal_basis(d, e1, e2);
  const double R = state.radius, R2 = R * R;
  const bool gaussian = state.profile == BeamProfile::gaussian;
  const bool weighted = gaussian && settings_.energy_mode == RayEnergyMode::uniform_positions_weighted;
  const bool sampled = gaussian && !weighted;
  const double one_minus_e2 = -std::expm1(-2.0);
  const bool record = record_set_ >= 0 && static_cast<std::uint64_t>(record_set_) == set_index;
  if (record) paths_.clear();
  materialize();  // a set emitted before and not yet traced becomes rays (the scratch is reused)

  // Coherent order: a 2D bin (about one grid cell) of the start point, rows in serpentine
  // order. Neighbouring rays then walk the same cells (cache and branch friendly); the order
  // depends only on the set, never on the thread count.
  double h = grid_.cell_count() > 0 ? grid_.cell_size() : R / 8.0;
  std::size_t nb1 = static_cast<std::size_t>(std::ceil(2.0 * R / h));
  while (nb1 * nb1 > 4 * n + 16) {
    h *= 1.5;
    nb1 = static_cast<std::size_t>(std::ceil(2.0 * R / h));
  }
  nb1 = std::max<std::size_t>(nb1, 1);
  const double inv_h = 1.0 / h;
  const int nb1i = static_cast<int>(nb1);  // nb1² ≤ 4n + 16 < 2^34, so nb1 < 2^17

  // 1. Start points in the beam plane (u, v), bin keys and the Gaussian weights
  //    w_i = e^{−2ρ²/R²} (eq. 9 shape) with their block sums; ray i from its own random stream
  //    (parallel over fixed blocks of sum_block rays; each value depends only on (seed, set, i)).
  emit_u_.resize(n);
  emit_v_.resize(n);
  emit_w_.resize(n);
  emit_key_.resize(n);
  // The set's key (seed, purpose, set index): mixed once per set; ray i draws counter hashes of it.
  const std::uint64_t set_key = stream_key(settings_.seed, RngPurpose::ray_position, set_index);
  const bool par = n > 4096;
  const std::size_t nsb = (n + sum_block - 1) / sum_block;
  emit_partial_.assign(nsb, CompensatedSum{});
  const long nsbl = static_cast<long>(nsb);
  {
    double* __restrict U = emit_u_.data();
    double* __restrict V = emit_v_.data();
    double* __restrict W = emit_w_.data();
    std::uint32_t* __restrict K = emit_key_.data();
    const double k2 = -2.0 / R2;
#pragma omp parallel for schedule(static) if (par)
    for (long bl = 0; bl < nsbl; ++bl) {
      const std::size_t b = static_cast<std::size_t>(bl);
      const std::size_t i0 = b * sum_block, i1 = std::min(n, i0 + sum_block);
      for (std::size_t i = i0; i < i1; ++i) {
        // One 64-bit counter hash per candidate point, split into two 32-bit uniforms; try c of
        // ray i has counter i + c·2³² (i < 2³²), so every (i, c) has its own value.
        double u, v;
        std::uint64_t h = counter_hash(set_key, i);
        if (sampled) {
          // Inverse CDF of the truncated Gaussian e^{-2ρ²/R²}, ρ ≤ R.
          const double rho = std::sqrt(-0.5 * R2 * std::log1p(-open_uniform_hi(h) * one_minus_e2));
          const double phi = 2.0 * constants::pi * open_uniform_lo(h);
          u = rho * std::cos(phi);
          v = rho * std::sin(phi);
        } else {
          // Uniform in the disc by rejection from the square (π/4 acceptance); the symmetric
          // uniforms are (k + ½)·2⁻³¹, so the points have mean exactly 0 and lie strictly inside.
          for (std::uint64_t c = std::uint64_t{1} << 32;; c += std::uint64_t{1} << 32) {
            u = R * symmetric_uniform_hi(h);
            v = R * symmetric_uniform_lo(h);
            if (u * u + v * v <= R2) break;
            h = counter_hash(set_key, i + c);
          }
        }
        U[i] = u;
        V[i] = v;
        // (signed conversions: double → unsigned 64-bit is a slow branchy sequence without AVX-512)
        const int bx = std::min(nb1i - 1, static_cast<int>(std::max(0.0, (u + R) * inv_h)));
        const int by = std::min(nb1i - 1, static_cast<int>(std::max(0.0, (v + R) * inv_h)));
        K[i] = static_cast<std::uint32_t>(by * nb1i + ((by & 1) ? nb1i - 1 - bx : bx));
      }
      if (weighted) {
        for (std::size_t i = i0; i < i1; ++i) W[i] = gaussian_weight_exp(k2 * (U[i] * U[i] + V[i] * V[i]));
        double part = 0.0;
        for (std::size_t i = i0; i < i1; ++i) part += W[i];
        emit_partial_[b].sum = part;
      }
    }
  }
  // 2. Energies: E_i = E_k w_i / Σw for i < n − 1; the last ray takes the remainder
  //    E_k − Σ_{i<n−1} E_i (compensated), so the exact sum of the set is E_k to one rounding.
  //    Σw and Σ E_i are blocked sums (fixed blocks of sum_block, combined in order): the same
  //    numbers for any thread count.
  double wsum = 0.0;
  if (weighted) {
    for (std::size_t b = 0; b < nsb; ++b) wsum += emit_partial_[b].sum;
  } else {
    wsum = static_cast<double>(n);
  }
  const double equal = set_energy / static_cast<double>(n);
  const double scale = set_energy / wsum;  // E_i = w_i · (E_k / Σw): one multiplication per ray
  // 3. Counting sort by bin key (serial, stable: index order within a bin). The energies are
  //    made in the same pass as the start points are scattered into stored order (so the trace
  //    loop reads them as one sequential stream); Σ_{i<n−1} E_i is summed over the same fixed
  //    blocks of sum_block rays, combined in order, as a parallel pass would.
  emit_bin_.assign(nb1 * nb1 + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++emit_bin_[emit_key_[i] + 1];
  for (std::size_t b = 0; b + 1 < emit_bin_.size(); ++b) emit_bin_[b + 1] += emit_bin_[b];
  emit_sorted_.resize(n);
  CompensatedSum partial;
  double last_energy;
  {
    const std::uint32_t* __restrict K = emit_key_.data();
    const double* __restrict U = emit_u_.data();
    const double* __restrict V = emit_v_.data();
    const double* __restrict W = emit_w_.data();
    std::size_t* __restrict bin = emit_bin_.data();
    StartPoint* __restrict out = emit_sorted_.data();
    for (std::size_t i0 = 0; i0 < n - 1; i0 += sum_block) {
      CompensatedSum part;
      for (std::size_t i = i0, i1 = std::min(n - 1, i0 + sum_block); i < i1; ++i) {
        const double ei = weighted ? W[i] * scale : equal;
        part.add(ei);
        out[bin[K[i]]++] = {U[i], V[i], ei};
      }
      partial.add(part);
    }
    last_energy = std::max(0.0, set_energy - partial.value());
    out[bin[K[n - 1]]++] = {U[n - 1], V[n - 1], last_energy};
  }
  // 4. The rays themselves are written by the trace loop (or materialize()): the set stays in
  //    this compact form (u, v, E and the slot order), which saves writing and reading back a
  //    full ray record per ray in instantaneous mode.
  pending_.count = n;
  pending_.focal = state.focal_point;
  pending_.e1 = e1;
  pending_.e2 = e2;
  pending_.d = d;
  pending_.inv_d = {1.0 / d.x, 1.0 / d.y, 1.0 / d.z};
  pending_.min_fraction = settings_.min_energy_fraction;
  // Emitted energy: the compensated Σ_{i<n−1} E_i plus the last ray, i.e. exactly the rays created.
  emitted_.add(partial);
  emitted_.add(last_energy);
  in_flight_.add(partial);  // the new rays are in flight: exactly the energies just created
  in_flight_.add(last_energy);
  if (record) {
    const std::size_t first = rays_.size();
    materialize();
    for (std::size_t k = first; k < rays_.size(); ++k) {
      rays_[k].path = static_cast<std::int64_t>(paths_.size());
      paths_.push_back({rays_[k].position});
    }
  }
  ledger_.rays_emitted += n;
  publish_ledger();
}

Ray RayTracer::pending_ray(std::size_t j) const {
  const PendingSet& ps = pending_;
  const StartPoint& sp = emit_sorted_[j];
  Ray ray;
  ray.position = ps.focal + ps.e1 * sp.u + ps.e2 * sp.v;
  ray.direction = ps.d;
  ray.energy = sp.energy;
  ray.min_energy = ps.min_fraction * ray.energy;
  ray.last_hit = -1;
  ray.path = -1;
  // Moved back along the axis to where the beam enters the domain. A ray that never enters
  // keeps its start point; propagate() books it as escaped.
  double s0, s1;
  if (clip_to_box_inv(domain_, ray.position, ps.inv_d, s0, s1) && s1 >= 0.0)
    ray.position = ray.position + ps.d * s0;
  return ray;
}

void RayTracer::materialize() const {
  const std::size_t n = pending_.count;
  if (n == 0) return;
  const std::size_t first = rays_.size();
  rays_.resize(first + n);
  Ray* out = rays_.data() + first;
  const long nl = static_cast<long>(n);
#pragma omp parallel for schedule(static) if (n > 4096)
  for (long jl = 0; jl < nl; ++jl) out[jl] = pending_ray(static_cast<std::size_t>(jl));
  pending_.count = 0;
}

template <class Reflectance>
void RayTracer::propagate_impl(const Reflectance& reflectance, double distance, std::size_t begin,
                               std::span<double> energy_out) {
  const std::size_t stored = rays_.size();  // rays_[0, stored), then the pending set
  const std::size_t nr = stored + pending_.count;
  if (begin >= nr) return;
  rays_.resize(nr);  // room for the live rays of the pending set (not initialised)
  const std::size_t count = nr - begin;
  const std::size_t nb = (count + block_size - 1) / block_size;
  if (blocks_.size() < nb) blocks_.resize(nb);
  const bool first_only = settings_.absorb_first_hit_only;
  const std::size_t max_hits = settings_.max_hits_per_ray;
  const Box domain = domain_;
  const bool fast_domain = domain_holds_grid_;  // every hit lies in the domain: test it only on a miss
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
  const bool use_down = down && grid_.has_down_map();
  const bool use_vertical = use_down && grid_.has_vertical_kernel();  // d is (0, 0, −1): ps_is_down
  // Prefetching pays only for a map that does not stay in cache (at 10³ spheres it is 0.23 MB and
  // the prefetch's ~40 instructions per ray are pure cost).
  bool prefetch_down = false;
  if (use_down) {  // the map's size: 64 bytes per pixel of a quarter cell (the pixel count is bounded)
    const Vec3 gs = grid_.bounds().size();
    const double pix = 0.25 * grid_.cell_size();
    const double pixels = std::min((gs.x / pix + 1.0) * (gs.y / pix + 1.0),
                                   64.0 * static_cast<double>(grid_.sphere_count()) + 64.0);
    prefetch_down = 64.0 * pixels > static_cast<double>(down_prefetch_bytes);
  }
  const SphereGrid& grid = grid_;
  Ray* rays = rays_.data();
  std::vector<std::vector<Vec3>>& paths = paths_;
  const PendingSet ps = pending_;
  const StartPoint* start_points = emit_sorted_.data();
  // First hit only and no paths recorded: hits are queued per block and processed after the
  // block's queries (same order, same numbers).
  // Per-absorber normals (plane reflection, pass-through from inside) are handled hit by hit.
  const Vec3* slot_normal = slot_normal_.empty() ? nullptr : slot_normal_.data();
  const bool split = first_only && paths_.empty() && slot_normal == nullptr;
  // Instantaneous mode with every absorber inside the domain: where on its line a new ray
  // starts does not matter as long as it is not past the first absorber it could meet (no
  // absorber lies outside the grid bounds, and the ray is traced to its end). So the pending set
  // starts on one common plane, t_lo = min over the grid bounds' corners of (x − focal)·d along the
  // axis (it touches the bounds: for a beam along an axis the rays start on the bounds' face and
  // the query needs no clipping), instead of being clipped to the domain ray by ray. Same hits
  // (up to a start inside a sphere touching the face by rounding, ~10⁻¹⁹ m: a fraction ~10⁻¹⁷ of
  // the rays); a miss escapes either way.
  const bool common_start = fast_domain && distance == inf;
  Vec3 start_focal = ps.focal;
  if (common_start && ps.count > 0) {
    double t_lo = inf;
    const Box& gb = grid.bounds();
    for (int c = 0; c < 8; ++c) {
      const Vec3 x{(c & 1) ? gb.hi.x : gb.lo.x, (c & 2) ? gb.hi.y : gb.lo.y, (c & 4) ? gb.hi.z : gb.lo.z};
      t_lo = std::min(t_lo, dot(x - ps.focal, ps.d));
    }
    start_focal = ps.focal + ps.d * t_lo;
  }

  // 1. Trace (parallel over fixed blocks of rays). The tracer works with grid slots (the
  //    grid's cell-ordered numbering) and converts to absorber indices at the block edges.
#pragma omp parallel for schedule(dynamic, 1) if (nb > 1)
  for (std::size_t b = 0; b < nb; ++b) {
    Block& blk = blocks_[b];
    const std::size_t r0 = begin + b * block_size, r1 = std::min(nr, r0 + block_size);
    blk.hits.clear();
    blk.absorbed = blk.escaped = blk.cut_off = CompensatedSum{};
    blk.rays_escaped = blk.rays_cut_off = 0;
    std::size_t alive_count = 0;
    DeferredHit deferred[block_size];
    std::size_t ndeferred = 0;
    for (std::size_t r = r0; r < r1; ++r) {
      bool alive = true;
      double remaining = distance;
      std::size_t nhits = 0;
      Vec3 p, d, inv_d;
      double e, e_min;
      std::int64_t last, path;
      if (r < stored) {
        const Ray& ray = rays[r];
        p = ray.position;
        d = ray.direction;
        inv_d = {1.0 / d.x, 1.0 / d.y, 1.0 / d.z};
        e = ray.energy;
        e_min = ray.min_energy;
        last = ray.last_hit >= 0 ? grid.slot_of(static_cast<std::size_t>(ray.last_hit)) : -1;
        path = ray.path;
      } else {  // a new ray of the pending set, built here (the beam's 1/d is shared)
        const StartPoint& sp = start_points[r - stored];
        if (prefetch_down && r + down_prefetch < nr) {  // the down-map block of a ray a few rays on
          const StartPoint& sq = start_points[r + down_prefetch - stored];
          __builtin_prefetch(grid.down_block(start_focal + ps.e1 * sq.u + ps.e2 * sq.v));
        }
        p = start_focal + ps.e1 * sp.u + ps.e2 * sp.v;
        d = ps.d;
        inv_d = ps.inv_d;
        e = sp.energy;
        e_min = ps.min_fraction * e;
        last = -1;
        path = -1;
        double s0, s1;
        if (!common_start && clip_to_box_inv(domain, p, inv_d, s0, s1) && s1 >= 0.0) p = p + d * s0;
      }
      if (!is_finite(p)) {
        blk.escaped.add(e);
        ++blk.rays_escaped;
        continue;
      }
      bool on_sphere = false;  // p lies on a sphere (after a hit or a pass-through)
      for (;;) {
        double te0 = 0.0, te1 = inf;
        double t_max = remaining;
        if (!fast_domain) {
          if (!clip_to_box_inv(domain, p, inv_d, te0, te1) || te1 < 0.0) {
            alive = false;
            break;
          }
          t_max = std::min(remaining, te1);
        }
        double t;
        // A new ray of the pending set (no sphere to skip, not on a sphere): the down map.
        const bool first_down = use_down && r >= stored && nhits == 0 && !on_sphere;
        const std::int64_t slot = first_down && use_vertical
                                      ? grid.first_hit_down_vertical(p, d, inv_d, t_max, t)
                                  : first_down ? grid.first_hit_down(p, d, inv_d, t_max, last, t, on_sphere)
                                               : grid.first_hit_slot(p, d, inv_d, t_max, last, t, on_sphere);
        if (slot < 0) {
          // No absorber within reach: leave the domain or travel the rest of the step.
          if (fast_domain && !(clip_to_box_inv(domain, p, inv_d, te0, te1) && te1 >= 0.0)) {
            alive = false;
          } else if (te1 <= remaining) {
            p = p + d * te1;
            alive = false;
          } else {
            p = p + d * remaining;
          }
          break;
        }
        if (split) {  // first hit only: the hit's physics is done below, for the whole block
          deferred[ndeferred++] = {p, d, e, t, slot};
          e = -1.0;
          alive = false;
          break;
        }
        p = p + d * t;
        remaining -= t;
        on_sphere = true;
        Vec3 n;
        if (slot_normal != nullptr) {
          // The absorber's own plane through the entry point; from its inside side the ray does
          // not interact (it continues, skipping this sphere, which it is now inside anyway).
          n = slot_normal[slot];
          if (!(dot(d, n) < 0.0)) {
            last = slot;
            continue;
          }
        } else {
          const Vec3 pc = p - grid.slot_centre(static_cast<std::size_t>(slot));
          n = pc * (1.0 / std::sqrt(norm2(pc)));  // eq. 45 (normalised: |p − c| = r only to rounding)
        }
        const double cos_i = -dot(d, n);  // eq. 48
        const double R = reflectance(cos_i);
        const double e_reflected = R * e;
        const double e_absorbed = e - e_reflected;  // eq. 37
        blk.hits.push_back(
            {static_cast<std::uint32_t>(grid.id_of(static_cast<std::size_t>(slot))), e_absorbed});
        blk.absorbed.add(e_absorbed);
        e = e_reflected;
        last = slot;
        if (path >= 0) paths[static_cast<std::size_t>(path)].push_back(p);
        ++nhits;
        if (first_only || e < e_min || nhits >= max_hits || e == 0.0) {
          if (e > 0.0) {
            blk.cut_off.add(e);
            ++blk.rays_cut_off;
          }
          e = -1.0;  // marks "ended, already booked"
          alive = false;
          break;
        }
        d = reflect(d, n);  // eq. 44–47 (|n| = 1 to rounding, so |d| stays 1 to rounding)
        inv_d = {1.0 / d.x, 1.0 / d.y, 1.0 / d.z};
      }
      if (!alive && e >= 0.0) {  // escaped (energy e leaves the domain)
        if (e > 0.0) {
          blk.escaped.add(e);
          ++blk.rays_escaped;
        }
      }
      if (path >= 0) {
        auto& poly = paths[static_cast<std::size_t>(path)];
        if (is_finite(p) && !(poly.back() == p)) poly.push_back(p);
      }
      if (alive) {  // compact the live rays to the front of the block (write index ≤ read index)
        Ray& dst = rays[r0 + alive_count++];
        dst.position = p;
        dst.direction = d;
        dst.energy = e;
        dst.min_energy = e_min;
        dst.last_hit = last >= 0 ? grid.id_of(static_cast<std::size_t>(last)) : -1;
        dst.path = path;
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
  pending_.count = 0;  // every pending ray was traced (and, if alive, is now in rays_)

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

void RayTracer::recount_in_flight() {
  // A blocked compensated sum over the live rays (fixed blocks, combined in order): the same
  // for any thread count; O(live rays), nothing in instantaneous mode.
  const std::size_t n = rays_.size();
  const std::size_t nsb = (n + sum_block - 1) / sum_block;
  ledger_partial_.assign(nsb, CompensatedSum{});
  const long nsbl = static_cast<long>(nsb);
  const Ray* rays = rays_.data();
#pragma omp parallel for schedule(static) if (nsb > 4)
  for (long bl = 0; bl < nsbl; ++bl) {
    const std::size_t b = static_cast<std::size_t>(bl);
    CompensatedSum part;
    for (std::size_t i = b * sum_block, e = std::min(n, i + sum_block); i < e; ++i) part.add(rays[i].energy);
    ledger_partial_[b] = part;
  }
  in_flight_ = CompensatedSum{};
  for (std::size_t b = 0; b < nsb; ++b) in_flight_.add(ledger_partial_[b]);
}

void RayTracer::serialize(BinaryWriter& w) const {
  materialize();
  static_assert(std::is_trivially_copyable_v<Ray>);
  w.put<std::uint64_t>(rays_.size());
  for (const Ray& r : rays_) w.put(r);
  for (const CompensatedSum* c : {&emitted_, &absorbed_, &escaped_, &cut_off_, &in_flight_}) {
    w.put(c->sum);
    w.put(c->comp);
  }
  w.put(ledger_.rays_emitted);
  w.put(ledger_.hits);
  w.put(ledger_.rays_escaped);
  w.put(ledger_.rays_cut_off);
  w.put(next_set_);
  w.put<std::uint8_t>(started_ ? 1 : 0);
}

void RayTracer::restore(BinaryReader& r) {
  const auto n = r.get<std::uint64_t>();
  if (n > (std::uint64_t{1} << 40)) throw Error("checkpoint: implausible number of rays in flight");
  rays_.clear();
  pending_.count = 0;
  for (std::uint64_t k = 0; k < n; ++k) rays_.push_back(r.get<Ray>());
  for (CompensatedSum* c : {&emitted_, &absorbed_, &escaped_, &cut_off_, &in_flight_}) {
    c->sum = r.get<double>();
    c->comp = r.get<double>();
  }
  ledger_.rays_emitted = r.get<std::uint64_t>();
  ledger_.hits = r.get<std::uint64_t>();
  ledger_.rays_escaped = r.get<std::uint64_t>();
  ledger_.rays_cut_off = r.get<std::uint64_t>();
  next_set_ = r.get<std::uint64_t>();
  started_ = r.get<std::uint8_t>() != 0;
  publish_ledger();
}

void RayTracer::publish_ledger() {
  ledger_.in_flight = in_flight_.value();
  ledger_.emitted = emitted_.value();
  ledger_.absorbed = absorbed_.value();
  ledger_.escaped = escaped_.value();
  ledger_.cut_off = cut_off_.value();
}

void RayTracer::advance(const Beam& beam, double t, double dt, std::span<double> energy_out) {
  require(dt > 0.0 && std::isfinite(dt) && std::isfinite(t), "ray tracer: time step must be > 0");
  require(energy_out.size() == grid_.sphere_count(),
          "ray tracer: output span size differs from absorber count");
  std::fill(energy_out.begin(), energy_out.end(), 0.0);
  const double dtr = settings_.set_interval;
  if (!started_) {
    next_set_ = static_cast<std::uint64_t>(std::max(0.0, std::ceil(t / dtr)));
    while (next_set_ > 0 && static_cast<double>(next_set_ - 1) * dtr >= t) --next_set_;
    started_ = true;
  }
  const double t_end = t + dt;
  const bool instantaneous = settings_.speed_reduction == 0.0;
  const double speed = instantaneous ? inf : constants::speed_of_light / settings_.speed_reduction;  // eq. 11
  if (!instantaneous && live_rays() > 0) propagate_from(speed * dt, 0, energy_out);
  for (;;) {
    const double tk = static_cast<double>(next_set_) * dtr;
    if (!(tk < t_end)) break;
    const std::size_t begin = live_rays();
    const double e = beam.energy(tk, tk + dtr);
    if (e > 0.0) emit_set(beam.state(tk), e, next_set_);
    ++next_set_;
    if (!instantaneous && live_rays() > begin) propagate_from(speed * (t_end - tk), begin, energy_out);
  }
  if (instantaneous && live_rays() > 0) propagate_from(inf, 0, energy_out);
  publish_ledger();
}

void write_ray_paths_vtp(const std::string& path, const std::vector<std::vector<Vec3>>& polylines) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw Error(fmt::format("{}: cannot open for writing", tmp));
    std::size_t npoints = 0;
    for (const auto& l : polylines) npoints += l.size();
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
           "byte_order=\"LittleEndian\">\n"
        << "  <PolyData>\n"
        << fmt::format(
               "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" "
               "NumberOfStrips=\"0\" "
               "NumberOfPolys=\"0\">\n",
               npoints, polylines.size())
        << "      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const auto& l : polylines)
      for (const Vec3& p : l) out << fmt::format("          {:.17g} {:.17g} {:.17g}\n", p.x, p.y, p.z);
    out << "        </DataArray>\n      </Points>\n      <Lines>\n"
        << "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    std::size_t k = 0;
    for (const auto& l : polylines) {
      out << "         ";
      for (std::size_t i = 0; i < l.size(); ++i) out << ' ' << k++;
      out << '\n';
    }
    out << "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    k = 0;
    for (const auto& l : polylines) {
      k += l.size();
      out << "          " << k << '\n';
    }
    out << "        </DataArray>\n      </Lines>\n      <CellData Scalars=\"ray\">\n"
        << "        <DataArray type=\"Int64\" Name=\"ray\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < polylines.size(); ++i) out << "          " << i << '\n';
    out << "        </DataArray>\n      </CellData>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
    out.flush();
    if (!out) throw Error(fmt::format("{}: write failed", tmp));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error(fmt::format("{}: cannot rename to {}: {}", tmp, path, ec.message()));
}

}  // namespace slmsim::laser
