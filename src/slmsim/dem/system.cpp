#include "slmsim/dem/system.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#include <immintrin.h>
#define SLMSIM_DEM_AVX2_SCATTER 1
#endif

#include "slmsim/core/error.hpp"
#include "slmsim/core/fpu.hpp"
#include "slmsim/dem/contact_kernel.hpp"

namespace slmsim::dem {

namespace {
// Below this many particles a parallel region costs more than it saves (and oversubscribed
// machines suffer from spinning threads); results are identical either way.
constexpr std::size_t kParallelThreshold = 256;
// Number of fixed pair chunks (each with its own force accumulators).
constexpr std::size_t kPairChunks = 16;
// Contacts per packed batch: 27 fields x 128 x 8 B = 27 KB, so a batch stays in L1.
constexpr std::size_t kBatch = 128;
static_assert(kBatch % 4 == 0, "batches are padded to whole AVX2 vectors");

// The contact candidates are the Verlet pairs whose gap is below this fraction of the skin;
// refiltered (O(pairs)) when some particle moved more than half of that since the last filtering.
constexpr double kCandidateSkinFraction = 0.125;
}  // namespace

namespace detail {
using P = ContactPack;

// Adds a packed batch's forces and torques into the chunk accumulators, contact after contact:
// particle i's slot (6 doubles) gets (F, T_i), j's slot gets (−F, T_j), or the discarded slot
// `window` where j is static.
inline void scatter_batch(const double* __restrict pack, std::size_t count, const std::int32_t* __restrict li,
                          const std::int32_t* __restrict lj, std::size_t lo, std::size_t window,
                          std::size_t nfree, double* __restrict acc) {
  const double* FX = pack + P::fx * kBatch;
  const double* FY = pack + P::fy * kBatch;
  const double* FZ = pack + P::fz * kBatch;
  const double* TIX = pack + P::tix * kBatch;
  const double* TIY = pack + P::tiy * kBatch;
  const double* TIZ = pack + P::tiz * kBatch;
  const double* TJX = pack + P::tjx * kBatch;
  const double* TJY = pack + P::tjy * kBatch;
  const double* TJZ = pack + P::tjz * kBatch;
  for (std::size_t m = 0; m < count; ++m) {
    const auto i = static_cast<std::size_t>(li[m]), j = static_cast<std::size_t>(lj[m]);
    double* ai = acc + 6 * (i - lo);
    double* aj = acc + 6 * (j < nfree ? j - lo : window);
    ai[0] += FX[m];
    ai[1] += FY[m];
    ai[2] += FZ[m];
    aj[0] -= FX[m];
    aj[1] -= FY[m];
    aj[2] -= FZ[m];
    ai[3] += TIX[m];
    ai[4] += TIY[m];
    ai[5] += TIZ[m];
    aj[3] += TJX[m];
    aj[4] += TJY[m];
    aj[5] += TJZ[m];
  }
}

#ifdef SLMSIM_DEM_AVX2_SCATTER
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
    __m256d r[4];
    double* s = pack + m;
    transpose4(dv[0], dv[1], dv[2], dv[3], r);
    _mm256_store_pd(s + P::vx * kBatch, r[0]);
    _mm256_store_pd(s + P::vy * kBatch, r[1]);
    _mm256_store_pd(s + P::vz * kBatch, r[2]);
    transpose4(wi[0], wi[1], wi[2], wi[3], r);
    _mm256_store_pd(s + P::wix * kBatch, r[0]);
    _mm256_store_pd(s + P::wiy * kBatch, r[1]);
    _mm256_store_pd(s + P::wiz * kBatch, r[2]);
    transpose4(wj[0], wj[1], wj[2], wj[3], r);
    _mm256_store_pd(s + P::wjx * kBatch, r[0]);
    _mm256_store_pd(s + P::wjy * kBatch, r[1]);
    _mm256_store_pd(s + P::wjz * kBatch, r[2]);
    transpose4(ca[0], ca[1], ca[2], ca[3], r);
    _mm256_store_pd(s + P::radius_sum * kBatch, r[0]);
    _mm256_store_pd(s + P::reff * kBatch, r[1]);
    _mm256_store_pd(s + P::eeff * kBatch, r[2]);
    _mm256_store_pd(s + P::meff * kBatch, r[3]);
    _mm256_store_pd(s + P::radius_sq_diff * kBatch,
                    _mm256_set_m128d(_mm_unpacklo_pd(cb[2], cb[3]), _mm_unpacklo_pd(cb[0], cb[1])));
    _mm256_store_pd(s + P::inv_min_radius * kBatch,
                    _mm256_set_m128d(_mm_unpackhi_pd(cb[2], cb[3]), _mm_unpackhi_pd(cb[0], cb[1])));
  }
  return full;
}
#endif

// Neighbour-list displacement test of free particles [i0, i1): bit 0 where some particle moved more
// than sqrt(limit2) from `reference`, bit 1 more than sqrt(candidate_limit2) from
// `candidate_reference`. A vectorised prefilter first takes the largest squared component
// displacement m of the block: a particle's computed |d|² = (dx² + dy²) + dz² is at most
// 3 m (1 + 2⁻⁵¹), so where 3.0001 m is within a limit no particle of the block exceeds it and the
// exact per-particle test (the same expression as before) is skipped: identical flags.
#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
int displacement_flags(const Vec3* __restrict x, const Vec3* __restrict reference,
                       const Vec3* __restrict candidate_reference, std::size_t i0, std::size_t i1, double limit2,
                       double candidate_limit2) {
  const double* __restrict xs = &x[i0].x;
  const double* __restrict rs = &reference[i0].x;
  const double* __restrict cs = &candidate_reference[i0].x;
  const std::size_t n = 3 * (i1 - i0);
  double m_list = 0.0, m_candidate = 0.0;
#pragma omp simd reduction(max : m_list, m_candidate)
  for (std::size_t d = 0; d < n; ++d) {
    const double a = xs[d] - rs[d], b = xs[d] - cs[d];
    const double a2 = a * a, b2 = b * b;
    m_list = a2 > m_list ? a2 : m_list;
    m_candidate = b2 > m_candidate ? b2 : m_candidate;
  }
  if (3.0001 * m_list <= limit2 && 3.0001 * m_candidate <= candidate_limit2) return 0;
  int flags = 0;
  for (std::size_t i = i0; i < i1; ++i)
    flags |= (norm2(x[i] - reference[i]) > limit2 ? 1 : 0) |
             (norm2(x[i] - candidate_reference[i]) > candidate_limit2 ? 2 : 0);
  return flags;
}

// Adds the wall contacts of free particles [i0, i1) to their forces and torques, particle after
// particle, each in wall order; returns their number. Candidates are screened and packed without
// branches (like the pairs) and evaluated kBatch at a time.
std::size_t add_wall_forces(const std::int32_t* __restrict offset, const std::int32_t* __restrict candidates,
                            const std::int32_t* __restrict owners, const double* __restrict eeff,
                            const double* __restrict meff, const PlaneWall* __restrict walls, std::size_t i0,
                            std::size_t i1, Particles& p, const ContactModel::Coefficients& coefficients,
                            double& max_ratio) {
  using W = WallPack;
  alignas(64) double pack[static_cast<std::size_t>(W::field_count) * kBatch];
  std::int32_t owner[kBatch], candidate[kBatch];
  std::size_t count = 0, contacts = 0;
  const auto flush = [&] {
    if (count == 0) return;
    for (std::size_t m = 0; m < count; ++m) {  // the touching ones' particle data
      const auto i = static_cast<std::size_t>(owner[m]);
      double* s = pack + m;
      s[W::radius * kBatch] = p.radius[i];
      const auto e = static_cast<std::size_t>(candidate[m]);
      s[W::eeff * kBatch] = eeff[e];
      s[W::meff * kBatch] = meff[e];
      s[W::vx * kBatch] = p.velocity[i].x;
      s[W::vy * kBatch] = p.velocity[i].y;
      s[W::vz * kBatch] = p.velocity[i].z;
      s[W::wx * kBatch] = p.angular_velocity[i].x;
      s[W::wy * kBatch] = p.angular_velocity[i].y;
      s[W::wz * kBatch] = p.angular_velocity[i].z;
    }
    max_ratio = std::max(max_ratio, evaluate_wall_pack(pack, kBatch, count, coefficients));
    const double* FX = pack + W::fx * kBatch;
    const double* FY = pack + W::fy * kBatch;
    const double* FZ = pack + W::fz * kBatch;
    const double* TX = pack + W::tx * kBatch;
    const double* TY = pack + W::ty * kBatch;
    const double* TZ = pack + W::tz * kBatch;
    for (std::size_t m = 0; m < count; ++m) {
      const auto i = static_cast<std::size_t>(owner[m]);
      p.force[i] += Vec3{FX[m], FY[m], FZ[m]};
      p.torque[i] += Vec3{TX[m], TY[m], TZ[m]};
    }
    contacts += count;
    count = 0;
  };
  const auto end = static_cast<std::size_t>(offset[i1]);
  for (auto e = static_cast<std::size_t>(offset[i0]); e < end;) {
    // One flat loop over the candidates (particle after particle), kBatch at most per batch.
    const std::size_t stop = std::min(end, e + kBatch);
    for (; e < stop; ++e) {
      const std::int32_t i = owners[e];
      const PlaneWall& w = walls[candidates[e]];
      const double dist = dot(p.position[static_cast<std::size_t>(i)] - w.point, w.normal);
      double* s = pack + count;
      s[W::nx * kBatch] = w.normal.x;
      s[W::ny * kBatch] = w.normal.y;
      s[W::nz * kBatch] = w.normal.z;
      s[W::dist * kBatch] = dist;
      owner[count] = i;
      candidate[count] = static_cast<std::int32_t>(e);
      count += dist < p.radius[static_cast<std::size_t>(i)] ? 1 : 0;
    }
    flush();
  }
  return contacts;
}

// One pair chunk: screens candidate pairs [begin, end) on positions, packs the touching ones
// (ContactPack layout, stride kBatch) into batches of up to kBatch contacts, evaluates each batch
// with the vectorised kernel and adds its forces, in pair order, into the chunk's accumulators
// (6 doubles per particle of [lo, lo + window); slot `window` takes the static particles' side).
// Raw pointers keep every address in a register. Branch-free compaction: every pair is written at
// slot `count`, which only advances for touching pairs (in no predictable pattern); only the
// touching pairs' velocities and constants are then packed. Compiled for AVX2 and baseline
// x86-64 (no FMA in either: identical results).
#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void process_pair_chunk(const std::int32_t* __restrict first, const std::int32_t* __restrict second,
                        const ContactModel::PairConstants* __restrict constants,
                        const double* __restrict cut2, std::size_t begin,
                        std::size_t end, const Vec3* __restrict x, const Vec3* __restrict v,
                        const Vec3* __restrict w, std::size_t lo, std::size_t window, std::size_t nfree,
                        double* __restrict acc, const ContactModel::Coefficients& coefficients,
                        std::size_t& contacts, double& max_ratio) {
  alignas(64) double pack[static_cast<std::size_t>(P::field_count) * kBatch];
  std::int32_t list[kBatch], list_i[kBatch], list_j[kBatch];
#ifdef SLMSIM_DEM_AVX2_SCATTER
  static const bool has_avx2 = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
#endif
  for (std::size_t q = begin; q < end;) {
    std::size_t count = 0;
    // Pass 1: screen (positions only) up to kBatch pairs, keep the separation of every touching pair
    // (four at a time with AVX2, the rest one at a time).
#ifdef SLMSIM_DEM_AVX2_SCATTER
    if (has_avx2) count = screen_avx2(first, second, cut2, q, end, x, pack, list, list_i, list_j);
#endif
    const std::size_t stop = std::min(end, q + (kBatch - count));
    for (; q < stop; ++q) {
      const std::int32_t i = first[q], j = second[q];
      const Vec3 d = x[i] - x[j];
      double* s = pack + count;
      s[P::dx * kBatch] = d.x;
      s[P::dy * kBatch] = d.y;
      s[P::dz * kBatch] = d.z;
      list[count] = static_cast<std::int32_t>(q);
      list_i[count] = i;
      list_j[count] = j;
      count += norm2(d) < cut2[q] ? 1 : 0;
    }
    if (count == 0) continue;
    // Pass 2: pack the rest of the touching pairs' data (four at a time with AVX2).
    std::size_t packed = 0;
#ifdef SLMSIM_DEM_AVX2_SCATTER
    if (has_avx2) packed = pack_avx2(list, list_i, list_j, count, constants, v, w, pack);
#endif
    for (std::size_t m = packed; m < count; ++m) {
      const ContactModel::PairConstants& pc = constants[list[m]];
      const std::int32_t i = list_i[m], j = list_j[m];
      const Vec3 dv = v[i] - v[j];
      const Vec3& wi = w[i];
      const Vec3& wj = w[j];
      double* s = pack + m;
      s[P::vx * kBatch] = dv.x;
      s[P::vy * kBatch] = dv.y;
      s[P::vz * kBatch] = dv.z;
      s[P::wix * kBatch] = wi.x;
      s[P::wiy * kBatch] = wi.y;
      s[P::wiz * kBatch] = wi.z;
      s[P::wjx * kBatch] = wj.x;
      s[P::wjy * kBatch] = wj.y;
      s[P::wjz * kBatch] = wj.z;
      s[P::radius_sum * kBatch] = pc.radius_sum;
      s[P::reff * kBatch] = pc.reff;
      s[P::eeff * kBatch] = pc.eeff;
      s[P::meff * kBatch] = pc.meff;
      s[P::radius_sq_diff * kBatch] = pc.radius_sq_diff;
      s[P::inv_min_radius * kBatch] = pc.inv_min_radius;
    }
    // Pad to a multiple of 4 with copies of the last contact (ignored below), so that the kernel
    // never runs its scalar remainder loop.
    const std::size_t padded = (count + 3) & ~std::size_t{3};
    for (std::size_t m = count; m < padded; ++m)
      for (int f = 0; f < P::input_count; ++f)
        pack[static_cast<std::size_t>(f) * kBatch + m] =
            pack[static_cast<std::size_t>(f) * kBatch + count - 1];
    max_ratio = std::max(max_ratio, evaluate_contact_pack(pack, kBatch, padded, coefficients));
#ifdef SLMSIM_DEM_AVX2_SCATTER
    if (has_avx2)
      scatter_batch_avx2(pack, count, list_i, list_j, lo, window, nfree, acc);
    else
#endif
      scatter_batch(pack, count, list_i, list_j, lo, window, nfree, acc);
    contacts += count;
  }
}
}  // namespace detail

std::vector<PlaneWall> open_box_walls(const Vec3& lo, const Vec3& hi) {
  return {{lo, {0, 0, 1}}, {lo, {1, 0, 0}}, {hi, {-1, 0, 0}}, {lo, {0, 1, 0}}, {hi, {0, -1, 0}}};
}

System::System(Particles particles, const ContactModel& contact, std::vector<PlaneWall> walls,
               double wall_compliance, const Vec3& gravity, double dt, double skin,
               const GearCoefficients& gear)
    : particles_(std::move(particles)),
      contact_(contact),
      walls_(std::move(walls)),
      wall_compliance_(wall_compliance),
      gravity_(gravity),
      dt_(dt),
      skin_(skin),
      gear_(gear) {
  require(dt > 0.0, "time step must be positive");
  for (auto& w : walls_) w.normal = normalized(w.normal);
}

void System::initialise_accelerations() {
  for (std::size_t i = 0; i < particles_.free_count; ++i) particles_.acceleration[i] = gravity_;
}

void System::set_dt(double dt) {
  require(dt > 0.0, "time step must be positive");
  dt_ = dt;
}

void System::scale_stiffness(double factor) {
  require(factor > 0.0, "stiffness factor must be positive");
  for (double& c : particles_.compliance) c /= factor;
  wall_compliance_ /= factor;
  refresh_pair_constants();
}

void System::refresh_pair_constants() {
  if (!list_.built_for(particles_.size())) return;
  const Particles& p = particles_;
  const auto& first = list_.first();
  const auto& second = list_.second();
  for (std::size_t k = 0; k < list_.pair_count(); ++k) {
    const auto i = static_cast<std::size_t>(first[k]), j = static_cast<std::size_t>(second[k]);
    pair_constants_[k] = ContactModel::pair_constants(p.radius[i], p.radius[j], p.inverse_mass[i],
                                                      p.inverse_mass[j], p.compliance[i], p.compliance[j]);
  }
  filter_candidates();
}

void System::serialize(BinaryWriter& w) const {
  particles_.serialize(w);
  w.put(dt_);
  w.put(wall_compliance_);
  w.put(time_);
  w.put<std::int64_t>(steps_);
  w.put<std::uint8_t>(list_.built_for(particles_.size()) ? 1 : 0);
  w.put_vector(list_.reference());
  w.put<std::uint64_t>(list_.builds());
}

void System::restore(BinaryReader& r) {
  particles_ = Particles::deserialize(r);
  dt_ = r.get<double>();
  wall_compliance_ = r.get<double>();
  require(dt_ > 0.0 && wall_compliance_ >= 0.0, "checkpoint: invalid time step or wall stiffness");
  time_ = r.get<double>();
  steps_ = r.get<std::int64_t>();
  const bool built = r.get<std::uint8_t>() != 0;
  const auto reference = r.get_vector<Vec3>();
  const auto builds = r.get<std::uint64_t>();
  list_ = spatial::VerletList{};
  if (built) {
    require(reference.size() == particles_.size(),
            "checkpoint: neighbour-list reference does not match the particles");
    prepare_neighbours(&reference);
    list_.set_builds(builds);
  }
}

void System::prepare_neighbours(const std::vector<Vec3>* reference) {
  Particles& p = particles_;
  list_.build(reference ? *reference : p.position, p.radius, p.free_count, skin_);
  inverse_mass3_.resize(3 * p.size());
  inverse_inertia3_.resize(3 * p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int d = 0; d < 3; ++d) {
      inverse_mass3_[3 * i + static_cast<std::size_t>(d)] = p.inverse_mass[i];
      inverse_inertia3_[3 * i + static_cast<std::size_t>(d)] = p.inverse_inertia[i];
    }
  const std::size_t pairs = list_.pair_count();
  coefficients_ = contact_.coefficients();
  pair_constants_.resize(pairs);
  const auto& first = list_.first();
  const auto& second = list_.second();
  for (std::size_t k = 0; k < pairs; ++k) {
    const auto i = static_cast<std::size_t>(first[k]), j = static_cast<std::size_t>(second[k]);
    pair_constants_[k] = ContactModel::pair_constants(p.radius[i], p.radius[j], p.inverse_mass[i],
                                                      p.inverse_mass[j], p.compliance[i], p.compliance[j]);
  }
  // Fixed pair chunks (their number depends on the pair count only, never on the thread count).
  const std::size_t chunks = pairs == 0 ? 0 : std::min<std::size_t>(kPairChunks, (pairs + 255) / 256);
  chunk_begin_.assign(chunks + 1, 0);
  chunk_lo_.assign(chunks, 0);
  chunk_offset_.assign(chunks + 1, 0);
  for (std::size_t c = 0; c <= chunks; ++c) chunk_begin_[c] = chunks ? pairs * c / chunks : 0;
  chunk_window_.assign(chunks, 0);
  const auto nfree = static_cast<std::int32_t>(p.free_count);
  for (std::size_t c = 0; c < chunks; ++c) {
    // The window covers the chunk's free particles; pairs are sorted by their first (free) particle.
    const std::int32_t lo = first[chunk_begin_[c]];
    std::int32_t hi = first[chunk_begin_[c + 1] - 1];
    for (std::size_t k = chunk_begin_[c]; k < chunk_begin_[c + 1]; ++k)
      if (second[k] < nfree) hi = std::max(hi, second[k]);
    chunk_lo_[c] = lo;
    chunk_window_[c] = hi - lo + 1;
    chunk_offset_[c + 1] = chunk_offset_[c] + static_cast<std::size_t>(hi - lo + 2);  // + the static slot
  }
  accumulators_.assign(6 * chunk_offset_[chunks], 0.0);
  candidate_skin_ = kCandidateSkinFraction * skin_;
  filter_candidates();
}

void System::filter_candidates() {
  const Particles& p = particles_;
  const std::vector<Vec3>& x = p.position;
  candidate_reference_ = x;
  // A particle moves at most candidate_skin_/2 before the next filtering, so a pair (or a wall)
  // whose gap is at least candidate_skin_ now cannot touch until then (the Verlet list's argument).
  const double s = candidate_skin_;
  wall_offset_.assign(p.free_count + 1, 0);
  wall_candidates_.clear();
  wall_owner_.clear();
  wall_eeff_.clear();
  wall_meff_.clear();
  for (std::size_t i = 0; i < p.free_count; ++i) {
    for (std::size_t w = 0; w < walls_.size(); ++w)
      if (dot(x[i] - walls_[w].point, walls_[w].normal) < p.radius[i] + s) {
        wall_candidates_.push_back(static_cast<std::int32_t>(w));
        wall_owner_.push_back(static_cast<std::int32_t>(i));
        wall_eeff_.push_back(1.0 / (p.compliance[i] + wall_compliance_));  // as in sphere_plane
        wall_meff_.push_back(1.0 / p.inverse_mass[i]);
      }
    wall_offset_[i + 1] = static_cast<std::int32_t>(wall_candidates_.size());
  }
  const auto& first = list_.first();
  const auto& second = list_.second();
  const std::size_t chunks = chunk_lo_.size();
  candidate_first_.clear();
  candidate_second_.clear();
  candidate_constants_.clear();
  candidate_cut2_.clear();
  candidate_begin_.assign(chunks + 1, 0);
  for (std::size_t c = 0; c < chunks; ++c) {
    candidate_begin_[c] = candidate_first_.size();
    for (std::size_t k = chunk_begin_[c]; k < chunk_begin_[c + 1]; ++k) {
      const auto i = static_cast<std::size_t>(first[k]), j = static_cast<std::size_t>(second[k]);
      const double cut = pair_constants_[k].radius_sum + s;
      if (norm2(x[i] - x[j]) < cut * cut) {
        candidate_first_.push_back(first[k]);
        candidate_second_.push_back(second[k]);
        candidate_constants_.push_back(pair_constants_[k]);
        candidate_cut2_.push_back(pair_constants_[k].radius_sum * pair_constants_[k].radius_sum);
      }
    }
  }
  candidate_begin_[chunks] = candidate_first_.size();
}

bool System::candidates_stale() const {
  const std::vector<Vec3>& x = particles_.position;
  if (candidate_reference_.size() != x.size()) return true;
  const double limit2 = 0.25 * candidate_skin_ * candidate_skin_;
  for (std::size_t i = 0; i < particles_.free_count; ++i)
    if (norm2(x[i] - candidate_reference_[i]) > limit2) return true;
  return false;
}

// Called by every thread of an enclosing parallel region (orphaned worksharing), or serially.
void System::force_loops(ForceStatistics& stats) {
  Particles& p = particles_;
  const std::size_t n = p.size();
  const std::size_t nfree = p.free_count;
  std::size_t contacts = 0, wall_contacts = 0;
  double max_ratio = 0.0;
  // 1. Pair forces. The pairs are cut into fixed chunks (of the Verlet list, so that the contact
  //    candidates change no sum); each chunk adds its touching pairs' forces, in pair order, into
  //    its own accumulators (a window of particle indices). No chunk shares memory with another.
  const std::size_t chunks = chunk_lo_.size();
#pragma omp for schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    double* acc = accumulators_.data() + 6 * chunk_offset_[c];
    // Loop 2 of the last evaluation cleared the particles' slots as it read them; the static slot
    // (never read) is cleared here.
    std::fill_n(acc + 6 * static_cast<std::size_t>(chunk_window_[c]), 6, 0.0);
    detail::process_pair_chunk(
        candidate_first_.data(), candidate_second_.data(), candidate_constants_.data(),
        candidate_cut2_.data(), candidate_begin_[c], candidate_begin_[c + 1], p.position.data(),
        p.velocity.data(), p.angular_velocity.data(), static_cast<std::size_t>(chunk_lo_[c]),
        static_cast<std::size_t>(chunk_window_[c]), nfree, acc, coefficients_, contacts, max_ratio);
  }
  // 2. Each particle sums gravity, its chunks' accumulators (in chunk order) and then its wall
  //    contacts (in wall order), in fixed blocks of particles; the wall contacts of a block are
  //    screened, packed and evaluated in batches by the vectorised kernel. The chunks are added one
  //    after the other over the block (the same order for every particle, no per-particle lists).
  const std::size_t blocks = (n + kBatch - 1) / kBatch;
#pragma omp for schedule(static)
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t i0 = b * kBatch, i1 = std::min(n, i0 + kBatch);
    const std::size_t f1 = std::min(i1, nfree);
    for (std::size_t i = i0; i < i1; ++i) {
      p.force[i] = i < nfree ? p.mass[i] * gravity_ : Vec3{};
      p.torque[i] = Vec3{};
    }
    for (std::size_t c = 0; c < chunks; ++c) {
      const auto lo = static_cast<std::size_t>(chunk_lo_[c]);
      const std::size_t first = std::max(i0, lo),
                        last = std::min(f1, lo + static_cast<std::size_t>(chunk_window_[c]));
      if (first >= last) continue;
      double* a = accumulators_.data() + 6 * (chunk_offset_[c] + first - lo);
      for (std::size_t i = first; i < last; ++i, a += 6) {
        p.force[i] += Vec3{a[0], a[1], a[2]};
        p.torque[i] += Vec3{a[3], a[4], a[5]};
      }
      // Ready for the next evaluation (each particle's slot is read once).
      std::fill(accumulators_.data() + 6 * (chunk_offset_[c] + first - lo), a, 0.0);
    }
    if (i0 < std::min(i1, nfree))
      wall_contacts += detail::add_wall_forces(
          wall_offset_.data(), wall_candidates_.data(), wall_owner_.data(), wall_eeff_.data(),
          wall_meff_.data(), walls_.data(), i0, std::min(i1, nfree), p, coefficients_, max_ratio);
  }
  // Integer sums and maxima are exact: the result does not depend on the thread count.
#pragma omp critical(slmsim_force_statistics)
  {
    stats.contacts += contacts;
    stats.wall_contacts += wall_contacts;
    stats.max_overlap_ratio = std::max(stats.max_overlap_ratio, max_ratio);
  }
  // No barrier: `stats` is read only after the enclosing parallel region has ended, and the
  // forces are complete after the implicit barrier of loop 2.
}

void System::evaluate_forces() {
  if (list_.needs_rebuild(particles_.position))
    prepare_neighbours();
  else if (candidates_stale())
    filter_candidates();
  ForceStatistics stats;
#pragma omp parallel if (particles_.size() > kParallelThreshold)
  {
    flush_subnormals_to_zero();
    force_loops(stats);
  }
  stats_ = stats;
}

void System::step() {
  Particles& p = particles_;
  const std::size_t nfree = p.free_count;
  const double limit2 = 0.25 * skin_ * skin_;
  const double candidate_limit2 = 0.25 * candidate_skin_ * candidate_skin_;
  const auto& reference = list_.reference();
  const auto& candidate_reference = candidate_reference_;
  bool must_build = !list_.built_for(p.size()) || candidate_reference_.size() != p.size();
  int moved = 0;
  ForceStatistics stats;
#pragma omp parallel if (particles_.size() > kParallelThreshold)
  {
    flush_subnormals_to_zero();
    // 1. Predictor (eq. 12–14).
    const std::size_t n3 = 3 * nfree;
    if (n3 > 0) {
      // Translation and rotation are independent arrays: no barrier between them.
      predict_flat(&p.position[0].x, &p.velocity[0].x, &p.acceleration[0].x, &p.jerk[0].x, &p.snap[0].x, n3,
                   dt_, false);
      predict_flat(&p.rotation[0].x, &p.angular_velocity[0].x, &p.angular_acceleration[0].x,
                   &p.angular_jerk[0].x, &p.angular_snap[0].x, n3, dt_);
    }
    if (!must_build) {
      // Bit 0: some particle moved more than half the skin (rebuild the list); bit 1: more than
      // half the candidate skin (refilter the contact candidates).
      int local = 0;
      const std::size_t blocks = (nfree + kBatch - 1) / kBatch;
#pragma omp for schedule(static)
      for (std::size_t b = 0; b < blocks; ++b)
        local |= detail::displacement_flags(p.position.data(), reference.data(), candidate_reference.data(),
                                            b * kBatch, std::min(nfree, (b + 1) * kBatch), limit2,
                                            candidate_limit2);
      if (local) {
#pragma omp atomic update
        moved |= local;
      }
#pragma omp barrier
    }
    // 2. Neighbour list, only when some particle moved more than half the skin; the contact
    //    candidates when some moved more than half the candidate skin.
#pragma omp single
    {
      if (must_build || (moved & 1))
        prepare_neighbours();
      else if (moved & 2)
        filter_candidates();
    }
    // 3. Forces at the predicted state (eq. 15–30).
    force_loops(stats);
    // 4. Corrector (eq. 31–34).
    if (n3 > 0) {
      correct_flat(&p.position[0].x, &p.velocity[0].x, &p.acceleration[0].x, &p.jerk[0].x, &p.snap[0].x,
                   &p.force[0].x, inverse_mass3_.data(), n3, dt_, gear_, false);
      correct_flat(&p.rotation[0].x, &p.angular_velocity[0].x, &p.angular_acceleration[0].x,
                   &p.angular_jerk[0].x, &p.angular_snap[0].x, &p.torque[0].x, inverse_inertia3_.data(), n3,
                   dt_, gear_);
    }
  }
  stats_ = stats;
  time_ += dt_;
  ++steps_;
}

Diagnostics System::diagnostics() const {
  const Particles& p = particles_;
  Diagnostics d;
  double ke = 0.0, vmax2 = 0.0, pe = 0.0;
  const std::size_t n = p.free_count;
  // Serial on purpose: a fixed summation order keeps the output identical for any thread count.
  for (std::size_t i = 0; i < n; ++i) {
    const double v2 = norm2(p.velocity[i]);
    const double inertia = 0.4 * p.mass[i] * p.radius[i] * p.radius[i];
    ke += 0.5 * p.mass[i] * v2 + 0.5 * inertia * norm2(p.angular_velocity[i]);
    pe -= p.mass[i] * dot(gravity_, p.position[i]);
    vmax2 = std::max(vmax2, v2);
  }
  d.kinetic_energy = ke;
  d.potential_energy = pe;
  d.max_speed = std::sqrt(vmax2);
  return d;
}

}  // namespace slmsim::dem
