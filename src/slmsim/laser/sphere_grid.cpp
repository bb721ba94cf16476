#include "slmsim/laser/sphere_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "slmsim/core/error.hpp"

namespace slmsim::laser {

namespace {
constexpr double inf = std::numeric_limits<double>::infinity();
}

void SphereGrid::build(const AbsorberView& absorbers, double cell_size) {
  absorbers.validate();
  const std::size_t n = absorbers.size();
  require(n < std::numeric_limits<std::uint32_t>::max(), "sphere grid: too many absorbers");
  centres_.assign(absorbers.centres.begin(), absorbers.centres.end());
  radii_.assign(absorbers.radii.begin(), absorbers.radii.end());
  cell_start_.clear();
  item_x_.clear();
  item_y_.clear();
  item_z_.clear();
  item_r2_.clear();
  item_id_.clear();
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
  auto cell_range = [&](std::size_t i, int lo[3], int hi[3]) {
    for (int a = 0; a < 3; ++a) {
      const int na = a == 0 ? nx_ : (a == 1 ? ny_ : nz_);
      lo[a] = std::clamp(static_cast<int>(std::floor((centres_[i][a] - radii_[i] - origin_[a]) * inv_cell_)),
                         0, na - 1);
      hi[a] = std::clamp(static_cast<int>(std::floor((centres_[i][a] + radii_[i] - origin_[a]) * inv_cell_)),
                         0, na - 1);
    }
  };
  // Counting sort into cells (two passes), spheres in index order within a cell.
  std::vector<std::uint32_t> count(ncell + 1, 0);
  int lo[3], hi[3];
  for (std::size_t i = 0; i < n; ++i) {
    cell_range(i, lo, hi);
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x)
          ++count[static_cast<std::size_t>(x) +
                  static_cast<std::size_t>(nx_) *
                      (static_cast<std::size_t>(y) +
                       static_cast<std::size_t>(ny_) * static_cast<std::size_t>(z)) +
                  1];
  }
  for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
  const std::size_t items = count[ncell];
  require(items < std::numeric_limits<std::uint32_t>::max(), "sphere grid: too many cell entries");
  cell_start_ = count;
  item_x_.resize(items);
  item_y_.resize(items);
  item_z_.resize(items);
  item_r2_.resize(items);
  item_id_.resize(items);
  for (std::size_t i = 0; i < n; ++i) {
    cell_range(i, lo, hi);
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const std::size_t c =
              static_cast<std::size_t>(x) +
              static_cast<std::size_t>(nx_) *
                  (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny_) * static_cast<std::size_t>(z));
          const std::uint32_t k = count[c]++;
          item_x_[k] = centres_[i].x;
          item_y_[k] = centres_[i].y;
          item_z_[k] = centres_[i].z;
          item_r2_[k] = radii_[i] * radii_[i];
          item_id_[k] = static_cast<std::uint32_t>(i);
        }
  }
}

std::int64_t SphereGrid::first_hit(const Vec3& p, const Vec3& d, const Vec3& inv_d, double t_max,
                                   std::int64_t skip, double& t_hit, Vec3& centre) const {
  if (cell_start_.empty()) return -1;
  double t0, t1;
  if (!clip_to_box_inv(bounds_, p, inv_d, t0, t1)) return -1;
  t0 = std::max(t0, 0.0);
  t1 = std::min(t1, t_max);
  if (t0 > t1) return -1;
  // Entry cell.
  const Vec3 q = p + d * t0;
  int ix = std::clamp(static_cast<int>((q.x - origin_.x) * inv_cell_), 0, nx_ - 1);
  int iy = std::clamp(static_cast<int>((q.y - origin_.y) * inv_cell_), 0, ny_ - 1);
  int iz = std::clamp(static_cast<int>((q.z - origin_.z) * inv_cell_), 0, nz_ - 1);
  const int sx = d.x > 0.0 ? 1 : -1, sy = d.y > 0.0 ? 1 : -1, sz = d.z > 0.0 ? 1 : -1;
  const double dtx = d.x != 0.0 ? cell_ * std::fabs(inv_d.x) : inf;
  const double dty = d.y != 0.0 ? cell_ * std::fabs(inv_d.y) : inf;
  const double dtz = d.z != 0.0 ? cell_ * std::fabs(inv_d.z) : inf;
  double tnx = d.x != 0.0 ? (origin_.x + (ix + (sx > 0 ? 1 : 0)) * cell_ - p.x) * inv_d.x : inf;
  double tny = d.y != 0.0 ? (origin_.y + (iy + (sy > 0 ? 1 : 0)) * cell_ - p.y) * inv_d.y : inf;
  double tnz = d.z != 0.0 ? (origin_.z + (iz + (sz > 0 ? 1 : 0)) * cell_ - p.z) * inv_d.z : inf;
  const std::size_t sxs = static_cast<std::size_t>(nx_);
  const std::size_t sxy = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  const double* __restrict X = item_x_.data();
  const double* __restrict Y = item_y_.data();
  const double* __restrict Z = item_z_.data();
  const double* __restrict R2 = item_r2_.data();
  const std::uint32_t* __restrict ID = item_id_.data();
  double best = inf;
  std::int64_t best_id = -1;
  std::uint32_t best_k = 0;
  for (;;) {
    const std::size_t cell = static_cast<std::size_t>(ix) + sxs * static_cast<std::size_t>(iy) +
                             sxy * static_cast<std::size_t>(iz);
    const std::uint32_t b = cell_start_[cell], e = cell_start_[cell + 1];
    for (std::uint32_t k = b; k < e; ++k) {
      const double ox = X[k] - p.x, oy = Y[k] - p.y, oz = Z[k] - p.z;
      const double bb = ox * d.x + oy * d.y + oz * d.z;
      const double c2 = ox * ox + oy * oy + oz * oz - R2[k];
      const double disc = bb * bb - c2;
      if (c2 > 0.0 && disc >= 0.0 && bb > 0.0) {
        const double t = c2 / (bb + std::sqrt(disc));  // smaller root, no cancellation
        if (t < best && static_cast<std::int64_t>(ID[k]) != skip) {
          best = t;
          best_id = ID[k];
          best_k = k;
        }
      }
    }
    const double t_exit = std::min(tnx, std::min(tny, tnz));
    if (best <= t_exit || t_exit >= t1) break;
    if (tnx <= tny && tnx <= tnz) {
      ix += sx;
      if (ix < 0 || ix >= nx_) break;
      tnx += dtx;
    } else if (tny <= tnz) {
      iy += sy;
      if (iy < 0 || iy >= ny_) break;
      tny += dty;
    } else {
      iz += sz;
      if (iz < 0 || iz >= nz_) break;
      tnz += dtz;
    }
  }
  if (best_id >= 0 && best <= t1 && best >= 0.0) {
    t_hit = best;
    centre = {X[best_k], Y[best_k], Z[best_k]};
    return best_id;
  }
  return -1;
}

}  // namespace slmsim::laser
