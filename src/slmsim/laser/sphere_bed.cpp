#include "slmsim/laser/sphere_bed.hpp"

#include <cmath>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/core/rng.hpp"

namespace slmsim::laser {

Box bed_box(std::size_t count, double r_mean, double packing_fraction, double height_ratio) {
  require(packing_fraction > 0.0 && packing_fraction < 0.5, "bed packing fraction must lie in (0, 0.5)");
  const double solid = static_cast<double>(count) * 4.0 / 3.0 * constants::pi * r_mean * r_mean * r_mean;
  const double volume = solid / packing_fraction;
  const double L = std::cbrt(volume / height_ratio);
  Box b;
  b.lo = {-0.5 * L, -0.5 * L, 0.0};
  b.hi = {0.5 * L, 0.5 * L, L * height_ratio};
  return b;
}

SphereBed random_sphere_bed(std::size_t count, double r_min, double r_max, const Box& box,
                            std::uint64_t seed) {
  require(r_min > 0.0 && r_max >= r_min, "bed radii: need 0 < r_min <= r_max");
  const Vec3 size = box.size();
  require(!box.empty() && size.x > 2 * r_max && size.y > 2 * r_max && size.z > 2 * r_max,
          "bed box too small");
  const double h = 2.0 * r_max;
  const int nx = std::max(1, static_cast<int>(size.x / h)), ny = std::max(1, static_cast<int>(size.y / h)),
            nz = std::max(1, static_cast<int>(size.z / h));
  const double hx = size.x / nx, hy = size.y / ny, hz = size.z / nz;  // cells ≥ 2 r_max
  std::vector<std::int64_t> head(static_cast<std::size_t>(nx) * ny * nz, -1);
  std::vector<std::int64_t> next;
  SphereBed bed;
  bed.centres.reserve(count);
  bed.radii.reserve(count);
  next.reserve(count);
  RandomStream rs(seed, RngPurpose::placement, 0);
  const std::size_t max_attempts = 200 * count + 1000;
  std::size_t attempts = 0;
  while (bed.centres.size() < count) {
    require(++attempts <= max_attempts, "random sphere bed: box too full for the requested count");
    const double r = rs.uniform(r_min, r_max);
    const Vec3 c{rs.uniform(box.lo.x + r, box.hi.x - r), rs.uniform(box.lo.y + r, box.hi.y - r),
                 rs.uniform(box.lo.z + r, box.hi.z - r)};
    const int ix = std::min(nx - 1, static_cast<int>((c.x - box.lo.x) / hx));
    const int iy = std::min(ny - 1, static_cast<int>((c.y - box.lo.y) / hy));
    const int iz = std::min(nz - 1, static_cast<int>((c.z - box.lo.z) / hz));
    bool ok = true;
    for (int z = std::max(0, iz - 1); ok && z <= std::min(nz - 1, iz + 1); ++z)
      for (int y = std::max(0, iy - 1); ok && y <= std::min(ny - 1, iy + 1); ++y)
        for (int x = std::max(0, ix - 1); ok && x <= std::min(nx - 1, ix + 1); ++x)
          for (std::int64_t j = head[static_cast<std::size_t>(z * ny + y) * static_cast<std::size_t>(nx) +
                                     static_cast<std::size_t>(x)];
               j >= 0; j = next[static_cast<std::size_t>(j)]) {
            const double rr = r + bed.radii[static_cast<std::size_t>(j)];
            if (norm2(c - bed.centres[static_cast<std::size_t>(j)]) < rr * rr) {
              ok = false;
              break;
            }
          }
    if (!ok) continue;
    const std::size_t cell =
        static_cast<std::size_t>(iz * ny + iy) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(ix);
    next.push_back(head[cell]);
    head[cell] = static_cast<std::int64_t>(bed.centres.size());
    bed.centres.push_back(c);
    bed.radii.push_back(r);
  }
  return bed;
}

}  // namespace slmsim::laser
