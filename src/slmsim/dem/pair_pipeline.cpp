#include "slmsim/dem/pair_pipeline.hpp"

#include <algorithm>
#ifdef SLMSIM_DEM_HAVE_AVX2
#include <immintrin.h>
#endif

#include "slmsim/core/error.hpp"

namespace slmsim::dem::detail {

namespace {
using P = ContactPack;

// Adds a packed batch's forces and torques into the chunk accumulators, contact after contact:
// particle i's slot (6 doubles) gets (F, T_i), j's slot gets (−F, T_j), or the discarded slot
// `window` where j is static.
inline void scatter_batch(const double* __restrict pack, std::size_t count, const std::int32_t* __restrict li,
                          const std::int32_t* __restrict lj, std::size_t lo, std::size_t window,
                          std::size_t nfree, double* __restrict acc) {
  for (std::size_t m = 0; m < count; ++m) {
    const auto i = static_cast<std::size_t>(li[m]), j = static_cast<std::size_t>(lj[m]);
    double* ai = acc + 6 * (i - lo);
    double* aj = acc + 6 * (j < nfree ? j - lo : window);
    const double* s = pack + m;
    const Vec3 f = get_vec3(s, kBatch, P::fx), ti = get_vec3(s, kBatch, P::tix),
               tj = get_vec3(s, kBatch, P::tjx);
    add_to(ai, f);
    add_to(aj, -f);
    add_to(ai + 3, ti);
    add_to(aj + 3, tj);
  }
}

#ifdef SLMSIM_DEM_HAVE_AVX2
// The same with AVX2: four contacts' outputs are transposed into per-contact rows (F, T_i) and
// (−F, T_j), each added to its slot with one 4-wide and one 2-wide add, still contact after
// contact (a − b and a + (−b) are the same IEEE operation: identical results).
__attribute__((target("avx2"))) inline void transpose4(__m256d a, __m256d b, __m256d c, __m256d d,
                                                       __m256d* r) {
  const __m256d t0 = _mm256_unpacklo_pd(a, b), t1 = _mm256_unpackhi_pd(a, b);
  const __m256d t2 = _mm256_unpacklo_pd(c, d), t3 = _mm256_unpackhi_pd(c, d);
  r[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  r[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  r[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  r[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

// Rows of four contacts (x, y, z[, w]) into the first `columns` consecutive pack fields at `at`
// (field f + k at at + k * kBatch), four contacts per store.
__attribute__((target("avx2"))) inline void store_columns(const __m256d* rows, int columns, double* at) {
  __m256d r[4];
  transpose4(rows[0], rows[1], rows[2], rows[3], r);
  for (int k = 0; k < columns; ++k) _mm256_store_pd(at + static_cast<std::size_t>(k) * kBatch, r[k]);
}

__attribute__((target("avx2"))) void scatter_batch_avx2(const double* __restrict pack, std::size_t count,
                                                        const std::int32_t* __restrict li,
                                                        const std::int32_t* __restrict lj, std::size_t lo,
                                                        std::size_t window, std::size_t nfree,
                                                        double* __restrict acc) {
  const std::size_t full = count & ~std::size_t{3};
  const __m256d sign = _mm256_set1_pd(-0.0);
  for (std::size_t m = 0; m < full; m += 4) {
    const double* base = pack + m;
    const __m256d fx = _mm256_load_pd(base + P::fx * kBatch), fy = _mm256_load_pd(base + P::fy * kBatch),
                  fz = _mm256_load_pd(base + P::fz * kBatch);
    const __m256d nfx = _mm256_xor_pd(fx, sign), nfy = _mm256_xor_pd(fy, sign), nfz = _mm256_xor_pd(fz, sign);
    const __m256d tix = _mm256_load_pd(base + P::tix * kBatch), tiy = _mm256_load_pd(base + P::tiy * kBatch),
                  tiz = _mm256_load_pd(base + P::tiz * kBatch);
    const __m256d tjx = _mm256_load_pd(base + P::tjx * kBatch), tjy = _mm256_load_pd(base + P::tjy * kBatch),
                  tjz = _mm256_load_pd(base + P::tjz * kBatch);
    // 4x4 transposes: rows [fx fy fz tix] and [-fx -fy -fz tjx] of contacts m..m+3.
    __m256d ri[4], rj[4];
    transpose4(fx, fy, fz, tix, ri);
    transpose4(nfx, nfy, nfz, tjx, rj);
    // Pairs [tiy tiz] and [tjy tjz]: contacts 0, 2 in ui0's halves, 1, 3 in ui1's.
    const __m256d ui0 = _mm256_unpacklo_pd(tiy, tiz), ui1 = _mm256_unpackhi_pd(tiy, tiz);
    const __m256d uj0 = _mm256_unpacklo_pd(tjy, tjz), uj1 = _mm256_unpackhi_pd(tjy, tjz);
    const __m128d ti[4] = {_mm256_castpd256_pd128(ui0), _mm256_castpd256_pd128(ui1),
                           _mm256_extractf128_pd(ui0, 1), _mm256_extractf128_pd(ui1, 1)};
    const __m128d tj[4] = {_mm256_castpd256_pd128(uj0), _mm256_castpd256_pd128(uj1),
                           _mm256_extractf128_pd(uj0, 1), _mm256_extractf128_pd(uj1, 1)};
    for (int k = 0; k < 4; ++k) {
      const auto i = static_cast<std::size_t>(li[m + static_cast<std::size_t>(k)]);
      const auto j = static_cast<std::size_t>(lj[m + static_cast<std::size_t>(k)]);
      double* ai = acc + 6 * (i - lo);
      double* aj = acc + 6 * (j < nfree ? j - lo : window);
      _mm256_storeu_pd(ai, _mm256_add_pd(_mm256_loadu_pd(ai), ri[k]));
      _mm_storeu_pd(ai + 4, _mm_add_pd(_mm_loadu_pd(ai + 4), ti[k]));
      _mm256_storeu_pd(aj, _mm256_add_pd(_mm256_loadu_pd(aj), rj[k]));
      _mm_storeu_pd(aj + 4, _mm_add_pd(_mm_loadu_pd(aj + 4), tj[k]));
    }
  }
  // The last count % 4 contacts: the scalar loop on the fields shifted by `full`.
  if (full < count) scatter_batch(pack + full, count - full, li + full, lj + full, lo, window, nfree, acc);
}

// Compaction tables: for a 4-bit mask of touching lanes, the lanes in order (as pairs of 32-bit
// indices for doubles, and as 32-bit indices for ints), the rest don't-care.
struct CompactionTables {
  alignas(32) std::int32_t doubles[16][8];
  alignas(32) std::int32_t ints[16][8];
};
constexpr CompactionTables make_compaction_tables() {
  CompactionTables t{};
  for (int mask = 0; mask < 16; ++mask) {
    int k = 0;
    for (int lane = 0; lane < 4; ++lane)
      if (mask & (1 << lane)) {
        t.doubles[mask][2 * k] = 2 * lane;
        t.doubles[mask][2 * k + 1] = 2 * lane + 1;
        t.ints[mask][k] = lane;
        ++k;
      }
  }
  return t;
}
constexpr CompactionTables kCompaction = make_compaction_tables();

__attribute__((target("avx2"))) inline __m256d compact(__m256d v, __m256i permutation) {
  return _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), permutation));
}
__attribute__((target("avx2"))) inline __m128i compact_ints(__m128i v, __m256i permutation) {
  return _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(_mm256_castsi128_si256(v), permutation));
}

// Pass 1 of process_pair_chunk (screening) four candidates at a time, while q + 4 <= end and the
// batch has room for four more: the separations of four pairs are loaded as rows (x, y, z, -),
// transposed to columns, and |d|² = (dx² + dy²) + dz² < cut² is evaluated as in the scalar loop
// (identical results); the touching pairs' separations and indices are compacted to slot
// `count` with a permutation. Returns the new count; advances q.
__attribute__((target("avx2"))) std::size_t screen_avx2(
    const std::int32_t* __restrict first, const std::int32_t* __restrict second,
    const double* __restrict cut2, std::size_t& q, std::size_t end, const Vec3* __restrict x,
    double* __restrict pack, std::int32_t* __restrict list, std::int32_t* __restrict list_i,
    std::int32_t* __restrict list_j) {
  const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);  // a Vec3 without reading past it
  std::size_t count = 0;
  std::size_t k = q;
  for (; k + 4 <= end && count + 4 <= kBatch; k += 4) {
    __m256d d[4];
    for (int l = 0; l < 4; ++l) {
      const double* xi = &x[first[k + static_cast<std::size_t>(l)]].x;
      const double* xj = &x[second[k + static_cast<std::size_t>(l)]].x;
      d[l] = _mm256_sub_pd(_mm256_maskload_pd(xi, xyz), _mm256_maskload_pd(xj, xyz));
    }
    __m256d c[4];
    transpose4(d[0], d[1], d[2], d[3], c);
    const __m256d n2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(c[0], c[0]), _mm256_mul_pd(c[1], c[1])),
                                     _mm256_mul_pd(c[2], c[2]));
    const int mask = _mm256_movemask_pd(_mm256_cmp_pd(n2, _mm256_loadu_pd(cut2 + k), _CMP_LT_OQ));
    const __m256i pd = _mm256_load_si256(reinterpret_cast<const __m256i*>(kCompaction.doubles[mask]));
    const __m256i pi = _mm256_load_si256(reinterpret_cast<const __m256i*>(kCompaction.ints[mask]));

    _mm256_storeu_pd(pack + P::dx * kBatch + count, compact(c[0], pd));
    _mm256_storeu_pd(pack + P::dy * kBatch + count, compact(c[1], pd));
    _mm256_storeu_pd(pack + P::dz * kBatch + count, compact(c[2], pd));

    const auto index = static_cast<std::int32_t>(k);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(list + count),
                     compact_ints(_mm_setr_epi32(index, index + 1, index + 2, index + 3), pi));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(list_i + count),
                     compact_ints(_mm_loadu_si128(reinterpret_cast<const __m128i*>(first + k)), pi));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(list_j + count),
                     compact_ints(_mm_loadu_si128(reinterpret_cast<const __m128i*>(second + k)), pi));
    count += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mask)));
  }
  q = k;
  return count;
}

// Pass 2 of process_pair_chunk four contacts at a time (contacts [0, count & ~3)): each contact's
// v_i − v_j, ω_i, ω_j and constants are loaded as rows and transposed into the pack's columns
// (the same subtraction as the scalar loop: identical results). Returns the number packed.
__attribute__((target("avx2"))) std::size_t pack_avx2(const std::int32_t* __restrict list,
                                                      const std::int32_t* __restrict list_i,
                                                      const std::int32_t* __restrict list_j,
                                                      std::size_t count,
                                                      const ContactModel::PairConstants* __restrict constants,
                                                      const Vec3* __restrict v, const Vec3* __restrict w,
                                                      double* __restrict pack) {
  const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);
  const std::size_t full = count & ~std::size_t{3};
  for (std::size_t m = 0; m < full; m += 4) {
    __m256d dv[4], wi[4], wj[4], ca[4];
    __m128d cb[4];
    for (std::size_t l = 0; l < 4; ++l) {
      const std::int32_t i = list_i[m + l], j = list_j[m + l];
      dv[l] = _mm256_sub_pd(_mm256_maskload_pd(&v[i].x, xyz), _mm256_maskload_pd(&v[j].x, xyz));
      wi[l] = _mm256_maskload_pd(&w[i].x, xyz);
      wj[l] = _mm256_maskload_pd(&w[j].x, xyz);
      const double* c = &constants[list[m + l]].radius_sum;
      ca[l] = _mm256_loadu_pd(c);   // radius_sum, reff, eeff, meff
      cb[l] = _mm_loadu_pd(c + 4);  // radius_sq_diff, inv_min_radius
    }
    static_assert(sizeof(ContactModel::PairConstants) == 6 * sizeof(double), "six packed doubles");
    double* s = pack + m;
    store_columns(dv, 3, s + P::vx * kBatch);
    store_columns(wi, 3, s + P::wix * kBatch);
    store_columns(wj, 3, s + P::wjx * kBatch);
    store_columns(ca, 4, s + P::radius_sum * kBatch);  // radius_sum, reff, eeff, meff
    _mm256_store_pd(s + P::radius_sq_diff * kBatch,
                    _mm256_set_m128d(_mm_unpacklo_pd(cb[2], cb[3]), _mm_unpacklo_pd(cb[0], cb[1])));
    _mm256_store_pd(s + P::inv_min_radius * kBatch,
                    _mm256_set_m128d(_mm_unpackhi_pd(cb[2], cb[3]), _mm_unpackhi_pd(cb[0], cb[1])));
  }
  return full;
}
#endif

// One pair chunk: screens candidate pairs [begin, end) on positions, packs the touching ones
// (ContactPack layout, stride kBatch) into batches of up to kBatch contacts, evaluates each batch
// with the vectorised kernel and adds its forces, in pair order, into the chunk's accumulators
// (6 doubles per particle of [lo, lo + window); slot `window` takes the static particles' side).
// Raw pointers keep every address in a register. Branch-free compaction: every pair is written at
// slot `count`, which only advances for touching pairs (in no predictable pattern); only the
// touching pairs' velocities and constants are then packed. Instantiated for AVX2 and baseline
// x86-64 (no FMA in either: identical results).
template <SimdVariant V>
[[gnu::always_inline]] inline void pair_chunk(const PairChunk& chunk, const double* __restrict cut2,
                                              const ContactModel::Coefficients& coefficients,
                                              std::size_t& contacts, double& max_ratio) {
  // Raw __restrict locals keep every address in a register.
  const std::int32_t* __restrict first = chunk.first;
  const std::int32_t* __restrict second = chunk.second;
  const ContactModel::PairConstants* __restrict constants = chunk.constants;
  const Vec3* __restrict x = chunk.x;
  const Vec3* __restrict v = chunk.v;
  const Vec3* __restrict w = chunk.w;
  double* __restrict acc = chunk.acc;
  const std::size_t begin = chunk.begin, end = chunk.end, lo = chunk.lo, window = chunk.window,
                    nfree = chunk.nfree;
  alignas(64) double pack[static_cast<std::size_t>(P::field_count) * kBatch];
  std::int32_t list[kBatch], list_i[kBatch], list_j[kBatch];
  for (std::size_t q = begin; q < end;) {
    std::size_t count = 0;
    // Pass 1: screen (positions only) up to kBatch pairs, keep the separation of every touching pair
    // (four at a time with AVX2, the rest one at a time).
#ifdef SLMSIM_DEM_HAVE_AVX2
    if constexpr (V == SimdVariant::avx2)
      count = screen_avx2(first, second, cut2, q, end, x, pack, list, list_i, list_j);
#endif
    const std::size_t stop = std::min(end, q + (kBatch - count));
    for (; q < stop; ++q) {
      const std::int32_t i = first[q], j = second[q];
      const Vec3 d = x[i] - x[j];
      double* s = pack + count;
      put_vec3(s, kBatch, P::dx, d);
      list[count] = static_cast<std::int32_t>(q);
      list_i[count] = i;
      list_j[count] = j;
      count += norm2(d) < cut2[q] ? 1 : 0;
    }
    if (count == 0) continue;
    // Pass 2: pack the rest of the touching pairs' data (four at a time with AVX2).
    std::size_t packed = 0;
#ifdef SLMSIM_DEM_HAVE_AVX2
    if constexpr (V == SimdVariant::avx2)
      packed = pack_avx2(list, list_i, list_j, count, constants, v, w, pack);
#endif
    for (std::size_t m = packed; m < count; ++m) {
      const ContactModel::PairConstants& pc = constants[list[m]];
      const std::int32_t i = list_i[m], j = list_j[m];
      const Vec3 dv = v[i] - v[j];
      const Vec3& wi = w[i];
      const Vec3& wj = w[j];
      double* s = pack + m;
      put_vec3(s, kBatch, P::vx, dv);
      put_vec3(s, kBatch, P::wix, wi);
      put_vec3(s, kBatch, P::wjx, wj);
      // radius_sum, reff, eeff, meff, radius_sq_diff, inv_min_radius: the pack's order
      const double* constant = &pc.radius_sum;
      for (int f = 0; f < 6; ++f) s[static_cast<std::size_t>(P::radius_sum + f) * kBatch] = constant[f];
    }
    // Pad to a multiple of 4 with copies of the last contact (ignored below), so that the kernel
    // never runs its scalar remainder loop.
    const std::size_t padded = (count + 3) & ~std::size_t{3};
    for (std::size_t m = count; m < padded; ++m)
      for (int f = 0; f < P::input_count; ++f)
        pack[static_cast<std::size_t>(f) * kBatch + m] =
            pack[static_cast<std::size_t>(f) * kBatch + count - 1];
    max_ratio = std::max(max_ratio, evaluate_contact_pack(V, pack, kBatch, padded, coefficients));
#ifdef SLMSIM_DEM_HAVE_AVX2
    if constexpr (V == SimdVariant::avx2)
      scatter_batch_avx2(pack, count, list_i, list_j, lo, window, nfree, acc);
    else
#endif
      scatter_batch(pack, count, list_i, list_j, lo, window, nfree, acc);
    contacts += count;
  }
}

void pair_chunk_baseline(const PairChunk& chunk, const double* cut2,
                         const ContactModel::Coefficients& coefficients, std::size_t& contacts,
                         double& max_ratio) {
  pair_chunk<SimdVariant::baseline>(chunk, cut2, coefficients, contacts, max_ratio);
}
#ifdef SLMSIM_DEM_HAVE_AVX2
__attribute__((target("avx2"))) void pair_chunk_avx2(const PairChunk& chunk, const double* cut2,
                                                     const ContactModel::Coefficients& coefficients,
                                                     std::size_t& contacts, double& max_ratio) {
  pair_chunk<SimdVariant::avx2>(chunk, cut2, coefficients, contacts, max_ratio);
}
#endif
}  // namespace

void process_pair_chunk(SimdVariant simd, const PairChunk& chunk, const double* cut2,
                        const ContactModel::Coefficients& coefficients, std::size_t& contacts,
                        double& max_ratio) {
#ifdef SLMSIM_DEM_HAVE_AVX2
  if (simd == SimdVariant::avx2) return pair_chunk_avx2(chunk, cut2, coefficients, contacts, max_ratio);
#endif
  require(simd == SimdVariant::baseline, "pair pipeline: SIMD variant not compiled");
  pair_chunk_baseline(chunk, cut2, coefficients, contacts, max_ratio);
}

}  // namespace slmsim::dem::detail
