// Ray sets: emission of one set of rays from a beam state (start points, Gaussian weights,
// energies, coherent order) and the compact pending form the trace loop reads directly.
#include <algorithm>
#include <bit>
#include <cmath>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/core/rng.hpp"
#include "slmsim/laser/ray_tracer.hpp"
#include "slmsim/laser/ray_tracer_internal.hpp"

namespace slmsim::laser {

using detail::sum_block;

namespace {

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

}  // namespace

void RayTracer::draw_start_points(std::size_t n, double R, bool sampled, bool weighted,
                                  std::uint64_t set_index, int nb1i, double inv_h) {
  // 1. Start points in the beam plane (u, v), bin keys and the Gaussian weights
  //    w_i = e^{−2ρ²/R²} (eq. 9 shape) with their block sums; ray i from its own random stream
  //    (parallel over fixed blocks of sum_block rays; each value depends only on (seed, set, i)).
  emit_u_.resize(n);
  emit_v_.resize(n);
  emit_w_.resize(n);
  emit_key_.resize(n);
  // The set's key (seed, purpose, set index): mixed once per set; ray i draws counter hashes of it.
  const std::uint64_t set_key = stream_key(settings_.seed, RngPurpose::ray_position, set_index);
  const double R2 = R * R;
  const double one_minus_e2 = -std::expm1(-2.0);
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
  const double R = state.radius;
  const bool gaussian = state.profile == BeamProfile::gaussian;
  const bool weighted = gaussian && settings_.energy_mode == RayEnergyMode::uniform_positions_weighted;
  const bool sampled = gaussian && !weighted;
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

  draw_start_points(n, R, sampled, weighted, set_index, nb1i, inv_h);
  const std::size_t nsb = emit_partial_.size();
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
  return start_ray(pending_, pending_.focal, emit_sorted_[j], domain_, true);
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

}  // namespace slmsim::laser
