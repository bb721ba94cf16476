#include "slmsim/laser/sphere_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include "slmsim/core/error.hpp"

namespace slmsim::laser {

namespace {
constexpr double inf = std::numeric_limits<double>::infinity();

#if defined(__SSE2__)
/// Entry test quantities of the ray p + t d against two spheres (slots s0, s1 into rec), lane by
/// lane: b = (c − p)·d, c = |c − p|² − r², disc = b² − c; the same operations in the same order as
/// the scalar test, so both candidate loops below agree bit for bit with it.
struct PairEntry {
  __m128d b, c, disc;
};
template <class Record>
inline PairEntry pair_entry(const Record* __restrict rec, std::uint32_t s0, std::uint32_t s1, __m128d vpx,
                            __m128d vpy, __m128d vpz, __m128d vdx, __m128d vdy, __m128d vdz) {
  const __m128d xy0 = _mm_load_pd(&rec[s0].x), zr0 = _mm_load_pd(&rec[s0].z);
  const __m128d xy1 = _mm_load_pd(&rec[s1].x), zr1 = _mm_load_pd(&rec[s1].z);
  const __m128d ox = _mm_sub_pd(_mm_unpacklo_pd(xy0, xy1), vpx);
  const __m128d oy = _mm_sub_pd(_mm_unpackhi_pd(xy0, xy1), vpy);
  const __m128d oz = _mm_sub_pd(_mm_unpacklo_pd(zr0, zr1), vpz);
  const __m128d r2 = _mm_unpackhi_pd(zr0, zr1);
  const __m128d b = _mm_add_pd(_mm_add_pd(_mm_mul_pd(ox, vdx), _mm_mul_pd(oy, vdy)), _mm_mul_pd(oz, vdz));
  const __m128d c =
      _mm_sub_pd(_mm_add_pd(_mm_add_pd(_mm_mul_pd(ox, ox), _mm_mul_pd(oy, oy)), _mm_mul_pd(oz, oz)), r2);
  return {b, c, _mm_sub_pd(_mm_mul_pd(b, b), c)};
}
#endif

/// Tests the candidates item[b, e) (slots into rec) against the ray p + t d and keeps the nearest
/// entry distance in (best, best_slot), ignoring slot `skip`; ties keep the earlier candidate.
template <class Record>
inline void test_candidates(const std::uint32_t* __restrict item, std::uint32_t b, std::uint32_t e,
                            const Record* __restrict rec, const Vec3& p, const Vec3& d, std::int64_t skip,
                            double& best, std::int64_t& best_slot) {
  std::uint32_t k = b;
#if defined(__SSE2__)
  const __m128d vpx = _mm_set1_pd(p.x), vpy = _mm_set1_pd(p.y), vpz = _mm_set1_pd(p.z);
  const __m128d vdx = _mm_set1_pd(d.x), vdy = _mm_set1_pd(d.y), vdz = _mm_set1_pd(d.z);
  // Two candidates per iteration (SSE2, part of the x86-64 baseline): the same operations in
  // the same order as the scalar loop below, lane by lane, so the results are identical; only
  // candidates that pass the entry test leave the vector registers.
  for (; k + 1 < e; k += 2) {
    const std::uint32_t s0 = item[k], s1 = item[k + 1];
    const PairEntry q = pair_entry(rec, s0, s1, vpx, vpy, vpz, vdx, vdy, vdz);
    const __m128d bb = q.b, c2 = q.c, disc = q.disc;
    const __m128d zero = _mm_setzero_pd();
    const int mask = _mm_movemask_pd(
        _mm_and_pd(_mm_and_pd(_mm_cmpgt_pd(c2, zero), _mm_cmpge_pd(disc, zero)), _mm_cmpgt_pd(bb, zero)));
    if (mask != 0) [[unlikely]] {
      alignas(16) double vb[2], vc[2], vd[2];
      _mm_store_pd(vb, bb);
      _mm_store_pd(vc, c2);
      _mm_store_pd(vd, disc);
      for (int l = 0; l < 2; ++l) {
        if (!(mask & (1 << l))) continue;
        const double t = vc[l] / (vb[l] + std::sqrt(vd[l]));  // smaller root, no cancellation
        const std::uint32_t sl = l == 0 ? s0 : s1;
        if (t < best && static_cast<std::int64_t>(sl) != skip) {
          best = t;
          best_slot = sl;
        }
      }
    }
  }
#endif
  for (; k < e; ++k) {
    const std::uint32_t s = item[k];
    const Record& q = rec[s];
    const double ox = q.x - p.x, oy = q.y - p.y, oz = q.z - p.z;
    const double bb = ox * d.x + oy * d.y + oz * d.z;
    const double c2 = ox * ox + oy * oy + oz * oz - q.r2;
    const double disc = bb * bb - c2;
    if (c2 > 0.0 && disc >= 0.0 && bb > 0.0) {
      const double t = c2 / (bb + std::sqrt(disc));  // smaller root, no cancellation
      if (t < best && static_cast<std::int64_t>(s) != skip) {
        best = t;
        best_slot = s;
      }
    }
  }
}

/// test_candidates without data-dependent branches (for the short lists of the down map, where
/// about every third candidate is entered and the branch would be mispredicted): every
/// candidate's entry distance, the same operations lane by lane, masked to +inf where the
/// entry test fails; the nearest, ties to the earlier candidate, as test_candidates finds it
/// (starting from best = +inf).
template <class Record>
inline void test_candidates_flat(const std::uint32_t* __restrict item, std::uint32_t b, std::uint32_t e,
                                 const Record* __restrict rec, const Vec3& p, const Vec3& d,
                                 std::int64_t skip, double& best, std::int64_t& best_slot) {
#if defined(__SSE2__)
  const __m128d vpx = _mm_set1_pd(p.x), vpy = _mm_set1_pd(p.y), vpz = _mm_set1_pd(p.z);
  const __m128d vdx = _mm_set1_pd(d.x), vdy = _mm_set1_pd(d.y), vdz = _mm_set1_pd(d.z);
  const __m128d zero = _mm_setzero_pd(), vinf = _mm_set1_pd(inf);
  const __m128d vskip = _mm_set1_pd(static_cast<double>(skip));
  __m128d vbest = vinf, vpos = _mm_set1_pd(-1.0);
  __m128d pos = _mm_set_pd(static_cast<double>(b) + 1.0, static_cast<double>(b));
  const __m128d two = _mm_set1_pd(2.0);
  for (std::uint32_t k = b; k < e; k += 2) {
    const std::uint32_t s0 = item[k], s1 = k + 1 < e ? item[k + 1] : s0;  // odd tail: s0 twice
    const PairEntry q = pair_entry(rec, s0, s1, vpx, vpy, vpz, vdx, vdy, vdz);
    const __m128d bb = q.b, c2 = q.c, disc = q.disc;
    const __m128d slot = _mm_set_pd(static_cast<double>(s1), static_cast<double>(s0));
    const __m128d ok = _mm_andnot_pd(
        _mm_cmpeq_pd(slot, vskip),
        _mm_and_pd(_mm_and_pd(_mm_cmpgt_pd(c2, zero), _mm_cmpge_pd(disc, zero)), _mm_cmpgt_pd(bb, zero)));
    const __m128d t = _mm_div_pd(c2, _mm_add_pd(bb, _mm_sqrt_pd(disc)));  // smaller root
    const __m128d tm = _mm_or_pd(_mm_and_pd(ok, t), _mm_andnot_pd(ok, vinf));
    const __m128d lt = _mm_cmplt_pd(tm, vbest);
    vbest = _mm_or_pd(_mm_and_pd(lt, tm), _mm_andnot_pd(lt, vbest));
    vpos = _mm_or_pd(_mm_and_pd(lt, pos), _mm_andnot_pd(lt, vpos));
    pos = _mm_add_pd(pos, two);
  }
  alignas(16) double tb[2], pb[2];
  _mm_store_pd(tb, vbest);
  _mm_store_pd(pb, vpos);
  const int l = (tb[1] < tb[0] || (tb[1] == tb[0] && pb[1] < pb[0])) ? 1 : 0;
  if (pb[l] >= 0.0) {
    best = tb[l];
    best_slot = item[static_cast<std::size_t>(pb[l])];
  }
#else
  test_candidates(item, b, e, rec, p, d, skip, best, best_slot);
#endif
}
}  // namespace

void SphereGrid::build(const AbsorberView& absorbers, double cell_size) {
  absorbers.validate();
  const std::size_t n = absorbers.size();
  require(n < std::numeric_limits<std::uint32_t>::max(), "sphere grid: too many absorbers");
  cell_start_.clear();
  item_.clear();
  rec_.clear();
  slot_id_.clear();
  id_slot_.clear();
  radii_.assign(absorbers.radii.begin(), absorbers.radii.end());
  pix_.clear();
  pix_item_.clear();
  pix_listed_ = 0;
  npx_ = npy_ = 0;
  bounds_ = Box{};
  nx_ = ny_ = nz_ = 0;
  if (n == 0) return;
  bounds_ = absorbers.bounds();
  if (cell_size <= 0.0) {
    double sum = 0.0;
    for (double r : radii_) sum += r;
    cell_size = 2.0 * sum / static_cast<double>(n);
  }
  const Vec3 size = bounds_.size();
  // Keep the cell count bounded (a few per sphere at most) for sparse sets.
  for (;;) {
    const double cx = std::ceil(size.x / cell_size), cy = std::ceil(size.y / cell_size),
                 cz = std::ceil(size.z / cell_size);
    const double cells = std::max(1.0, cx) * std::max(1.0, cy) * std::max(1.0, cz);
    if (cells <= 8.0 * static_cast<double>(n) + 64.0 && cells < 4.0e9) break;
    cell_size *= 1.25;
  }
  cell_ = cell_size;
  inv_cell_ = 1.0 / cell_;
  origin_ = bounds_.lo;
  nx_ = std::max(1, static_cast<int>(std::ceil(size.x * inv_cell_)));
  ny_ = std::max(1, static_cast<int>(std::ceil(size.y * inv_cell_)));
  nz_ = std::max(1, static_cast<int>(std::ceil(size.z * inv_cell_)));
  const std::size_t ncell =
      static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_) * static_cast<std::size_t>(nz_);
  require(ncell < std::numeric_limits<std::uint32_t>::max(), "sphere grid: too many cells");
  const std::size_t sx = static_cast<std::size_t>(nx_), sxy = sx * static_cast<std::size_t>(ny_);
  // Truncation instead of floor (a library call without SSE4.1): the argument is ≥ 0 up to
  // rounding, and a slightly negative one truncates to 0 where floor gives −1 → clamped to 0.
  auto cell_of = [&](double v, double o, int na) {
    return std::clamp(static_cast<int>((v - o) * inv_cell_), 0, na - 1);
  };
  const Vec3* centres = absorbers.centres.data();
  const double* radii = radii_.data();

  // 1. Counting sort of the spheres by the cell of their centre (index order within a cell):
  //    slot s holds sphere slot_id_[s]. Neighbouring cells' spheres then lie close in memory.
  std::vector<std::uint32_t> key(n);
  std::vector<std::uint32_t> count(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& c = centres[i];
    const std::size_t k = static_cast<std::size_t>(cell_of(c.x, origin_.x, nx_)) +
                          sx * static_cast<std::size_t>(cell_of(c.y, origin_.y, ny_)) +
                          sxy * static_cast<std::size_t>(cell_of(c.z, origin_.z, nz_));
    key[i] = static_cast<std::uint32_t>(k);
    ++count[k + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
  slot_id_.resize(n);
  id_slot_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t s = count[key[i]]++;
    slot_id_[s] = static_cast<std::uint32_t>(i);
    id_slot_[i] = s;
  }
  rec_.resize(n);
  for (std::size_t s = 0; s < n; ++s) {
    const std::size_t i = slot_id_[s];
    rec_[s] = {centres[i].x, centres[i].y, centres[i].z, radii[i] * radii[i]};
  }

  // 2. Cell lists (CSR, two passes over the slots in order): every cell its bounding box
  //    overlaps lists the slot, in ascending slot order. Walking the slots in cell order keeps
  //    both passes' writes local.
  auto cell_range = [&](std::size_t s, int lo[3], int hi[3]) {
    const Record& q = rec_[s];
    const double r = radii[slot_id_[s]];
    lo[0] = cell_of(q.x - r, origin_.x, nx_);
    hi[0] = cell_of(q.x + r, origin_.x, nx_);
    lo[1] = cell_of(q.y - r, origin_.y, ny_);
    hi[1] = cell_of(q.y + r, origin_.y, ny_);
    lo[2] = cell_of(q.z - r, origin_.z, nz_);
    hi[2] = cell_of(q.z + r, origin_.z, nz_);
  };
  std::fill(count.begin(), count.end(), 0u);
  int lo[3], hi[3];
  std::size_t items = 0;
  for (std::size_t s = 0; s < n; ++s) {
    cell_range(s, lo, hi);
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y) {
        const std::size_t row = sx * static_cast<std::size_t>(y) + sxy * static_cast<std::size_t>(z) + 1;
        for (int x = lo[0]; x <= hi[0]; ++x) ++count[row + static_cast<std::size_t>(x)];
        items += static_cast<std::size_t>(hi[0] - lo[0] + 1);
      }
  }
  require(items < std::numeric_limits<std::uint32_t>::max(), "sphere grid: too many cell entries");
  for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
  cell_start_ = count;
  item_.resize(items);
  std::uint32_t* item = item_.data();
  for (std::size_t s = 0; s < n; ++s) {
    cell_range(s, lo, hi);
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y) {
        const std::size_t row = sx * static_cast<std::size_t>(y) + sxy * static_cast<std::size_t>(z);
        for (int x = lo[0]; x <= hi[0]; ++x)
          item[count[row + static_cast<std::size_t>(x)]++] = static_cast<std::uint32_t>(s);
      }
  }
}

std::int64_t SphereGrid::first_hit_slot(const Vec3& p, const Vec3& d, const Vec3& inv_d, double t_max,
                                        std::int64_t skip, double& t_hit, bool on_sphere) const {
  if (cell_start_.empty()) return -1;
  double t0 = 0.0, t1 = t_max;
  int ix, iy, iz;
  if (on_sphere || bounds_.contains(p)) {  // e.g. a ray reflected at a sphere: no clipping needed
    ix = std::clamp(static_cast<int>((p.x - origin_.x) * inv_cell_), 0, nx_ - 1);
    iy = std::clamp(static_cast<int>((p.y - origin_.y) * inv_cell_), 0, ny_ - 1);
    iz = std::clamp(static_cast<int>((p.z - origin_.z) * inv_cell_), 0, nz_ - 1);
  } else {
    if (!clip_to_box_inv(bounds_, p, inv_d, t0, t1)) return -1;
    t0 = std::max(t0, 0.0);
    t1 = std::min(t1, t_max);
    if (t0 > t1) return -1;
    // Entry cell.
    const Vec3 q = p + d * t0;
    ix = std::clamp(static_cast<int>((q.x - origin_.x) * inv_cell_), 0, nx_ - 1);
    iy = std::clamp(static_cast<int>((q.y - origin_.y) * inv_cell_), 0, ny_ - 1);
    iz = std::clamp(static_cast<int>((q.z - origin_.z) * inv_cell_), 0, nz_ - 1);
  }
  const int sx = d.x > 0.0 ? 1 : -1, sy = d.y > 0.0 ? 1 : -1, sz = d.z > 0.0 ? 1 : -1;
  const double dtx = cell_ * std::fabs(inv_d.x);  // +inf for an axis the ray is parallel to
  const double dty = cell_ * std::fabs(inv_d.y);
  const double dtz = cell_ * std::fabs(inv_d.z);
  double tnx = d.x != 0.0 ? (origin_.x + (ix + (sx > 0 ? 1 : 0)) * cell_ - p.x) * inv_d.x : inf;
  double tny = d.y != 0.0 ? (origin_.y + (iy + (sy > 0 ? 1 : 0)) * cell_ - p.y) * inv_d.y : inf;
  double tnz = d.z != 0.0 ? (origin_.z + (iz + (sz > 0 ? 1 : 0)) * cell_ - p.z) * inv_d.z : inf;
  const std::ptrdiff_t step_x = sx, step_y = sy > 0 ? nx_ : -nx_,
                       step_z = sz > 0 ? static_cast<std::ptrdiff_t>(nx_) * ny_
                                       : -static_cast<std::ptrdiff_t>(nx_) * ny_;
  std::ptrdiff_t cell = ix + static_cast<std::ptrdiff_t>(nx_) * (iy + static_cast<std::ptrdiff_t>(ny_) * iz);
  const std::uint32_t* __restrict start = cell_start_.data();
  const std::uint32_t* __restrict item = item_.data();
  const Record* __restrict rec = rec_.data();
  double best = inf;
  std::int64_t best_slot = -1;
  for (;;) {
    test_candidates(item, start[cell], start[cell + 1], rec, p, d, skip, best, best_slot);
    const double t_exit = std::min(tnx, std::min(tny, tnz));
    if (best <= t_exit || t_exit >= t1) break;
    if (tnx <= tny && tnx <= tnz) {
      ix += sx;
      if (static_cast<unsigned>(ix) >= static_cast<unsigned>(nx_)) break;
      tnx += dtx;
      cell += step_x;
    } else if (tny <= tnz) {
      iy += sy;
      if (static_cast<unsigned>(iy) >= static_cast<unsigned>(ny_)) break;
      tny += dty;
      cell += step_y;
    } else {
      iz += sz;
      if (static_cast<unsigned>(iz) >= static_cast<unsigned>(nz_)) break;
      tnz += dtz;
      cell += step_z;
    }
  }
  if (best_slot >= 0 && best <= t1 && best >= 0.0) {
    t_hit = best;
    return best_slot;
  }
  return -1;
}

namespace {
// The indices 0 .. key.size() − 1 ordered by key (each < keys), index order within a key: a stable
// counting sort.
std::vector<std::uint32_t> counting_order(const std::vector<std::uint32_t>& key, std::size_t keys) {
  const std::size_t n = key.size();
  std::vector<std::uint32_t> start(keys + 1, 0), order(n);
  for (std::size_t s = 0; s < n; ++s) ++start[key[s] + 1];
  for (std::size_t c = 0; c < keys; ++c) start[c + 1] += start[c];
  for (std::size_t s = 0; s < n; ++s) order[start[key[s]]++] = static_cast<std::uint32_t>(s);
  return order;
}
}  // namespace

void SphereGrid::size_down_pixels() {
  // Pixels of a quarter cell (half the mean radius): lists of ~4 candidates; bounded count.
  const std::size_t n = rec_.size();
  double pix = 0.25 * cell_;
  const Vec3 size = bounds_.size();
  for (;;) {
    const double cx = std::max(1.0, std::ceil(size.x / pix)), cy = std::max(1.0, std::ceil(size.y / pix));
    if (cx * cy <= 64.0 * static_cast<double>(n) + 64.0) break;
    pix *= 1.25;
  }
  pix_size_ = pix;
  inv_pix_ = 1.0 / pix;
  npx_ = std::max(1, static_cast<int>(std::ceil(size.x * inv_pix_)));
  npy_ = std::max(1, static_cast<int>(std::ceil(size.y * inv_pix_)));
  require(static_cast<std::size_t>(npx_) * static_cast<std::size_t>(npy_) <
              std::numeric_limits<std::uint32_t>::max(),
          "sphere grid: too many pixels");
}

std::vector<SphereGrid::PixelRange> SphereGrid::down_pixel_ranges() const {
  const std::size_t n = rec_.size();
  auto pix_of = [&](double v, double o, int na) {
    return std::clamp(static_cast<int>((v - o) * inv_pix_), 0, na - 1);
  };
  std::vector<PixelRange> range(n);
  for (std::size_t s = 0; s < n; ++s) {
    const Record& q = rec_[s];
    const double r = radii_[slot_id_[s]];
    range[s] = {pix_of(q.x - r, origin_.x, npx_), pix_of(q.x + r, origin_.x, npx_),
                pix_of(q.y - r, origin_.y, npy_), pix_of(q.y + r, origin_.y, npy_)};
  }
  return range;
}

std::vector<std::uint32_t> SphereGrid::down_column_order() const {
  const std::size_t n = rec_.size();
  const std::size_t ncol = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  std::vector<std::uint32_t> col(n);
  for (std::size_t s = 0; s < n; ++s) {
    const Record& q = rec_[s];
    const std::size_t c =
        static_cast<std::size_t>(std::clamp(static_cast<int>((q.x - origin_.x) * inv_cell_), 0, nx_ - 1)) +
        static_cast<std::size_t>(nx_) *
            static_cast<std::size_t>(std::clamp(static_cast<int>((q.y - origin_.y) * inv_cell_), 0, ny_ - 1));
    col[s] = static_cast<std::uint32_t>(c);
  }
  return counting_order(col, ncol);
}

std::vector<std::uint32_t> SphereGrid::down_top_order(std::vector<double>& top) const {
  const std::size_t n = rec_.size();
  top.resize(n);
  std::vector<std::uint32_t> tcell(n);
  for (std::size_t s = 0; s < n; ++s) {
    top[s] = rec_[s].z + radii_[slot_id_[s]];
    const int tc = std::clamp(static_cast<int>((top[s] - origin_.z) * inv_cell_), 0, nz_ - 1);
    tcell[s] = static_cast<std::uint32_t>(nz_ - 1 - tc);
  }
  return counting_order(tcell, static_cast<std::size_t>(nz_));
}

std::vector<double> SphereGrid::down_floors(const std::vector<PixelRange>& range,
                                            const std::vector<std::uint32_t>& order) const {
  const double pix = pix_size_;
  const std::size_t sx = static_cast<std::size_t>(npx_);
  const std::size_t np = sx * static_cast<std::size_t>(npy_);
  const double eps = 1.0e-9 * pix;
  // The grown pixels' edges, once per column and row.
  std::vector<double> x0(sx), x1(sx), y0(static_cast<std::size_t>(npy_)), y1(static_cast<std::size_t>(npy_));
  for (int i = 0; i < npx_; ++i) {
    x0[static_cast<std::size_t>(i)] = origin_.x + i * pix - eps;
    x1[static_cast<std::size_t>(i)] = origin_.x + (i + 1) * pix + eps;
  }
  for (int j = 0; j < npy_; ++j) {
    y0[static_cast<std::size_t>(j)] = origin_.y + j * pix - eps;
    y1[static_cast<std::size_t>(j)] = origin_.y + (j + 1) * pix + eps;
  }
  std::vector<double> L(np, -inf);
  for (const std::uint32_t s : order) {
    const Record& q = rec_[s];
    const PixelRange& g = range[s];
    for (int j = g.j0; j <= g.j1; ++j) {
      const std::size_t jj = static_cast<std::size_t>(j);
      const double dy = std::max(std::fabs(y0[jj] - q.y), std::fabs(y1[jj] - q.y));
      const double dy2 = dy * dy;
      double* __restrict Lrow = L.data() + sx * jj;
      for (int i = g.i0; i <= g.i1; ++i) {  // without branches (about half the pixels are covered)
        const std::size_t ii = static_cast<std::size_t>(i);
        const double dx = std::max(std::fabs(x0[ii] - q.x), std::fabs(x1[ii] - q.x));
        const double d2 = dx * dx + dy2;
        const double h = q.z + std::sqrt(std::max(q.r2 - d2, 0.0));
        Lrow[ii] = std::max(Lrow[ii], d2 < q.r2 ? h : -inf);
      }
    }
  }
  return L;
}

void SphereGrid::fill_down_lists(const std::vector<PixelRange>& range,
                                 const std::vector<std::uint32_t>& order, const std::vector<double>& L,
                                 double margin) {
  const std::size_t sx = static_cast<std::size_t>(npx_);
  const std::size_t np = sx * static_cast<std::size_t>(npy_);
  std::vector<double> top;
  const std::vector<std::uint32_t> by_top = down_top_order(top);  // DDA order: top cell descending, then slot
  // Entries per pixel, counted in column order.
  std::vector<std::uint32_t> count(np + 1, 0);
  for (const std::uint32_t s : order) {
    const PixelRange& g = range[s];
    const double ts = top[s];
    for (int j = g.j0; j <= g.j1; ++j) {
      const std::size_t row = sx * static_cast<std::size_t>(j);
      for (int i = g.i0; i <= g.i1; ++i) {
        const std::size_t k = row + static_cast<std::size_t>(i);
        count[k + 1] += ts >= L[k];
      }
    }
  }
  // The blocks (zero-initialised): lists padded to multiples of 4 (the AVX2 query takes four
  // candidates at a time), up to inline_items in the block, longer ones in pix_item_.
  pix_.resize(np);
  std::vector<std::uint32_t*> dst(np);
  std::size_t overflow = 0;
  pix_listed_ = 0;
  for (std::size_t k = 0; k < np; ++k) {
    const std::uint32_t c = count[k + 1], padded = (c + 3u) & ~3u;
    pix_listed_ += c;
    PixelBlock& blk = pix_[k];
    blk.floor = L[k] + margin;
    blk.count = padded;
    if (padded > inline_items) {
      blk.begin = static_cast<std::uint32_t>(overflow);
      overflow += padded;
    }
  }
  require(overflow < std::numeric_limits<std::uint32_t>::max(), "sphere grid: too many pixel entries");
  pix_item_.resize(overflow);
  for (std::size_t k = 0; k < np; ++k)
    dst[k] = pix_[k].count <= inline_items ? pix_[k].item : pix_item_.data() + pix_[k].begin;
  // Filled in DDA order, so every list comes out in that order.
  std::fill(count.begin(), count.end(), 0u);  // entries written per pixel
  std::uint32_t spare = 0;                    // written by unlisted spheres
  for (const std::uint32_t s : by_top) {
    const PixelRange& g = range[s];
    const double ts = top[s];
    for (int j = g.j0; j <= g.j1; ++j) {
      const std::size_t row = sx * static_cast<std::size_t>(j);
      for (int i = g.i0; i <= g.i1; ++i) {  // without branches: an unlisted sphere writes the spare entry
        const std::size_t k = row + static_cast<std::size_t>(i);
        const bool in = ts >= L[k];
        std::uint32_t* at = in ? dst[k] + count[k] : &spare;
        *at = s;
        count[k] += in;
      }
    }
  }
  for (std::size_t k = 0; k < np; ++k)  // the padding: copies of the first entry
    for (std::uint32_t q = count[k]; q < pix_[k].count; ++q) dst[k][q] = dst[k][0];
}

void SphereGrid::build_down_map() {
  pix_.clear();
  pix_item_.clear();
  pix_listed_ = 0;
  npx_ = npy_ = 0;
  if (rec_.empty()) return;
  size_down_pixels();
  // Every sphere's pixel range (its bounding box), once.
  const std::vector<PixelRange> range = down_pixel_ranges();
  // The spheres in column order (by the grid column of their centre, slot order within), so
  // that the passes below touch a few rows of pixels at a time instead of sweeping the whole map
  // once per layer of cells.
  const std::vector<std::uint32_t> order = down_column_order();
  // L per pixel: the lowest entry height, over the pixel (grown by eps against the rounding of a
  // ray's pixel index), of the highest sphere covering it; −inf where none covers it. The margin
  // (≫ the rounding of L and of the entry distances) makes both uses below conservative.
  const double margin = 1.0e-7 * cell_;
  std::vector<double> L = down_floors(range, order);
  // Lists: spheres whose top reaches L − 2·margin (every sphere a ray through the pixel from
  // above can enter before the covering one); the query trusts a hit up to L − margin.
  for (double& l : L) l -= 2.0 * margin;
  fill_down_lists(range, order, L, margin);
#if defined(__x86_64__) && defined(__GNUC__)
  down_avx2_ = __builtin_cpu_supports("avx2") != 0;
#endif
}

#if defined(__x86_64__) && defined(__GNUC__)
namespace {
/// test_candidates_flat for d = (0, 0, −1) and no sphere skipped, four candidates per iteration
/// (AVX2; the list's length is a multiple of 4). The same operations lane by lane: with d.x = d.y
/// = 0 and d.z = −1, b = (ox·0 + oy·0) + oz·(−1) is −oz = p.z − q.z exactly wherever b > 0 can
/// hold (a zero b fails the entry test either way, and b² = oz² then too), so slot and t agree
/// bit for bit with it.
template <class Record>
__attribute__((target("avx2"))) void test_candidates_down_avx2(const std::uint32_t* __restrict item,
                                                               std::uint32_t b, std::uint32_t e,
                                                               const Record* __restrict rec, const Vec3& p,
                                                               double& best, std::int64_t& best_slot) {
  const __m256d vpx = _mm256_set1_pd(p.x), vpy = _mm256_set1_pd(p.y), vpz = _mm256_set1_pd(p.z);
  const __m256d zero = _mm256_setzero_pd(), vinf = _mm256_set1_pd(inf);
  __m256d vbest = vinf, vpos = _mm256_set1_pd(-1.0);
  const double b0 = static_cast<double>(b);
  __m256d pos = _mm256_set_pd(b0 + 3.0, b0 + 2.0, b0 + 1.0, b0);
  const __m256d four = _mm256_set1_pd(4.0);
  for (std::uint32_t k = b; k < e; k += 4) {
    const __m256d r0 = _mm256_load_pd(&rec[item[k]].x), r1 = _mm256_load_pd(&rec[item[k + 1]].x);
    const __m256d r2 = _mm256_load_pd(&rec[item[k + 2]].x), r3 = _mm256_load_pd(&rec[item[k + 3]].x);
    const __m256d t0 = _mm256_unpacklo_pd(r0, r1),
                  t1 = _mm256_unpackhi_pd(r0, r1);  // x0 x1 z0 z1, y0 y1 q0 q1
    const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
    const __m256d qx = _mm256_permute2f128_pd(t0, t2, 0x20), qz = _mm256_permute2f128_pd(t0, t2, 0x31);
    const __m256d qy = _mm256_permute2f128_pd(t1, t3, 0x20), rr = _mm256_permute2f128_pd(t1, t3, 0x31);
    const __m256d ox = _mm256_sub_pd(qx, vpx), oy = _mm256_sub_pd(qy, vpy), oz = _mm256_sub_pd(qz, vpz);
    const __m256d bb = _mm256_sub_pd(vpz, qz);  // (c − p)·(0, 0, −1)
    const __m256d c2 = _mm256_sub_pd(
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(ox, ox), _mm256_mul_pd(oy, oy)), _mm256_mul_pd(oz, oz)),
        rr);
    const __m256d disc = _mm256_sub_pd(_mm256_mul_pd(bb, bb), c2);
    const __m256d ok = _mm256_and_pd(
        _mm256_and_pd(_mm256_cmp_pd(c2, zero, _CMP_GT_OQ), _mm256_cmp_pd(disc, zero, _CMP_GE_OQ)),
        _mm256_cmp_pd(bb, zero, _CMP_GT_OQ));
    const __m256d t = _mm256_div_pd(c2, _mm256_add_pd(bb, _mm256_sqrt_pd(disc)));  // smaller root
    const __m256d tm = _mm256_blendv_pd(vinf, t, ok);
    const __m256d lt = _mm256_cmp_pd(tm, vbest, _CMP_LT_OQ);
    vbest = _mm256_blendv_pd(vbest, tm, lt);
    vpos = _mm256_blendv_pd(vpos, pos, lt);
    pos = _mm256_add_pd(pos, four);
  }
  // The nearest lane, ties to the earlier position (as the two-lane loop): without branches.
  const __m256d m1 = _mm256_min_pd(vbest, _mm256_permute_pd(vbest, 0x5));
  const __m256d m = _mm256_min_pd(m1, _mm256_permute2f128_pd(m1, m1, 0x1));
  const __m256d big = _mm256_set1_pd(4.0e9);
  const __m256d pp = _mm256_blendv_pd(big, vpos, _mm256_cmp_pd(vbest, m, _CMP_EQ_OQ));
  const __m256d p1 = _mm256_min_pd(pp, _mm256_permute_pd(pp, 0x5));
  const __m256d pm = _mm256_min_pd(p1, _mm256_permute2f128_pd(p1, p1, 0x1));
  const double at = _mm256_cvtsd_f64(pm);
  if (at >= 0.0) {
    best = _mm256_cvtsd_f64(m);
    best_slot = item[static_cast<std::size_t>(at)];
  }
}
}  // namespace
#endif

inline bool SphereGrid::clip_down(const Vec3& p, const Vec3& inv_d, double t_max, bool on_sphere,
                                  double& t1) const {
  // The segment's end as first_hit_slot finds it (its clipping for a start outside the bounds).
  t1 = t_max;
  if (on_sphere || bounds_.contains(p)) return true;
  double t0;
  if (!clip_to_box_inv(bounds_, p, inv_d, t0, t1)) return false;
  t0 = std::max(t0, 0.0);
  t1 = std::min(t1, t_max);
  return t0 <= t1;
}

inline std::int64_t SphereGrid::resolve_down(const PixelBlock& h, double best, std::int64_t best_slot,
                                             double t1, const Vec3& p, const Vec3& d, const Vec3& inv_d,
                                             double t_max, std::int64_t skip, double& t_hit,
                                             bool on_sphere) const {
  // Nothing listed is entered above the covering sphere's floor (the ray started inside or below
  // it, or skips it): a sphere not listed may be the first hit, so walk the grid.
  if (best > p.z - h.floor) [[unlikely]]
    return first_hit_slot(p, d, inv_d, t_max, skip, t_hit, on_sphere);
  if (best_slot >= 0 && best <= t1 && best >= 0.0) {
    t_hit = best;
    return best_slot;
  }
  return -1;
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2"))) std::int64_t SphereGrid::first_hit_down_vertical(const Vec3& p, const Vec3& d,
                                                                                 const Vec3& inv_d,
                                                                                 double t_max,
                                                                                 double& t_hit) const {
  // first_hit_down with skip = −1, on_sphere = false and the AVX2 candidate test.
  double t1;
  if (!clip_down(p, inv_d, t_max, false, t1)) return -1;
  const PixelBlock& h = pixel_at(p);
  double best = inf;
  std::int64_t best_slot = -1;
  test_candidates_down_avx2(pixel_list(h), 0, h.count, rec_.data(), p, best, best_slot);
  return resolve_down(h, best, best_slot, t1, p, d, inv_d, t_max, -1, t_hit, false);
}
#else
std::int64_t SphereGrid::first_hit_down_vertical(const Vec3& p, const Vec3& d, const Vec3& inv_d,
                                                 double t_max, double& t_hit) const {
  return first_hit_down(p, d, inv_d, t_max, -1, t_hit, false);
}
#endif

std::int64_t SphereGrid::first_hit_down(const Vec3& p, const Vec3& d, const Vec3& inv_d, double t_max,
                                        std::int64_t skip, double& t_hit, bool on_sphere) const {
  if (pix_.empty()) return first_hit_slot(p, d, inv_d, t_max, skip, t_hit, on_sphere);
  if (down_avx2_ && skip < 0 && !on_sphere && d.x == 0.0 && d.y == 0.0 && d.z == -1.0)
    return first_hit_down_vertical(p, d, inv_d, t_max, t_hit);
  double t1;
  if (!clip_down(p, inv_d, t_max, on_sphere, t1)) return -1;
  const PixelBlock& h = pixel_at(p);
  double best = inf;
  std::int64_t best_slot = -1;
  test_candidates_flat(pixel_list(h), 0, h.count, rec_.data(), p, d, skip, best, best_slot);
  return resolve_down(h, best, best_slot, t1, p, d, inv_d, t_max, skip, t_hit, on_sphere);
}

}  // namespace slmsim::laser
