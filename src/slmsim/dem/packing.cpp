#include "slmsim/dem/packing.hpp"

#include <algorithm>
#include <cmath>

#include "slmsim/core/constants.hpp"

namespace slmsim::dem {

double solid_fraction(const std::vector<Vec3>& x, const std::vector<double>& r, const Vec3& lo,
                      const Vec3& hi, double h) {
  if (x.empty() || !(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z)) return 0.0;
  const double rmax = *std::max_element(r.begin(), r.end());
  // Bin spheres overlapping the box into cells of size 2 rmax.
  const double cell = 2.0 * rmax;
  const long long nx = static_cast<long long>((hi.x - lo.x) / cell) + 1;
  const long long ny = static_cast<long long>((hi.y - lo.y) / cell) + 1;
  const long long nz = static_cast<long long>((hi.z - lo.z) / cell) + 1;
  std::vector<std::vector<int>> bins(static_cast<std::size_t>(nx * ny * nz));
  for (std::size_t i = 0; i < x.size(); ++i) {
    const Vec3 a = x[i] - Vec3{r[i], r[i], r[i]} - lo, b = x[i] + Vec3{r[i], r[i], r[i]} - lo;
    const auto clampi = [](double v, double c, long long n) {
      return std::clamp(static_cast<long long>(std::floor(v / c)), 0LL, n - 1);
    };
    if (b.x < 0 || b.y < 0 || b.z < 0 || a.x > hi.x - lo.x || a.y > hi.y - lo.y || a.z > hi.z - lo.z)
      continue;
    for (long long k = clampi(a.z, cell, nz); k <= clampi(b.z, cell, nz); ++k)
      for (long long j = clampi(a.y, cell, ny); j <= clampi(b.y, cell, ny); ++j)
        for (long long m = clampi(a.x, cell, nx); m <= clampi(b.x, cell, nx); ++m)
          bins[static_cast<std::size_t>((k * ny + j) * nx + m)].push_back(static_cast<int>(i));
  }
  const long long sx = std::max(1LL, static_cast<long long>((hi.x - lo.x) / h));
  const long long sy = std::max(1LL, static_cast<long long>((hi.y - lo.y) / h));
  const long long sz = std::max(1LL, static_cast<long long>((hi.z - lo.z) / h));
  long long inside = 0;
#pragma omp parallel for schedule(static) reduction(+ : inside)
  for (long long k = 0; k < sz; ++k) {
    for (long long j = 0; j < sy; ++j) {
      for (long long m = 0; m < sx; ++m) {
        const Vec3 p{lo.x + (static_cast<double>(m) + 0.5) * (hi.x - lo.x) / static_cast<double>(sx),
                     lo.y + (static_cast<double>(j) + 0.5) * (hi.y - lo.y) / static_cast<double>(sy),
                     lo.z + (static_cast<double>(k) + 0.5) * (hi.z - lo.z) / static_cast<double>(sz)};
        const long long cx = std::min(nx - 1, static_cast<long long>((p.x - lo.x) / cell));
        const long long cy = std::min(ny - 1, static_cast<long long>((p.y - lo.y) / cell));
        const long long cz = std::min(nz - 1, static_cast<long long>((p.z - lo.z) / cell));
        for (int i : bins[static_cast<std::size_t>((cz * ny + cy) * nx + cx)]) {
          if (norm2(p - x[static_cast<std::size_t>(i)]) <=
              r[static_cast<std::size_t>(i)] * r[static_cast<std::size_t>(i)]) {
            ++inside;
            break;
          }
        }
      }
    }
  }
  return static_cast<double>(inside) / static_cast<double>(sx * sy * sz);
}

double surface_height(const std::vector<Vec3>& x, const std::vector<double>& r, const Vec3& lo,
                      const Vec3& hi) {
  if (x.empty()) return lo.z;
  double rmean = 0;
  for (double v : r) rmean += v;
  rmean /= static_cast<double>(r.size());
  const long long nx = std::max(1LL, static_cast<long long>((hi.x - lo.x) / (2 * rmean)));
  const long long ny = std::max(1LL, static_cast<long long>((hi.y - lo.y) / (2 * rmean)));
  std::vector<double> top(static_cast<std::size_t>(nx * ny), lo.z);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const long long cx = std::clamp(
        static_cast<long long>((x[i].x - lo.x) / (hi.x - lo.x) * static_cast<double>(nx)), 0LL, nx - 1);
    const long long cy = std::clamp(
        static_cast<long long>((x[i].y - lo.y) / (hi.y - lo.y) * static_cast<double>(ny)), 0LL, ny - 1);
    auto& t = top[static_cast<std::size_t>(cy * nx + cx)];
    t = std::max(t, x[i].z + r[i]);
  }
  double s = 0;
  for (double t : top) s += t;
  return s / static_cast<double>(top.size());
}

PackingReport packing_report(const std::vector<Vec3>& x, const std::vector<double>& r, const Vec3& lo,
                             const Vec3& hi) {
  PackingReport rep;
  if (x.empty()) return rep;
  const double rmax = *std::max_element(r.begin(), r.end());
  const double rmin = *std::min_element(r.begin(), r.end());
  rep.surface_height = surface_height(x, r, lo, hi);
  double volume = 0;
  for (double v : r) volume += 4.0 / 3.0 * constants::pi * v * v * v;
  rep.overall = volume / ((hi.x - lo.x) * (hi.y - lo.y) * (rep.surface_height - lo.z));
  const Vec3 blo{lo.x + 2 * rmax, lo.y + 2 * rmax, lo.z + 2 * rmax};
  const Vec3 bhi{hi.x - 2 * rmax, hi.y - 2 * rmax, rep.surface_height - 2 * rmax};
  rep.bulk = solid_fraction(x, r, blo, bhi, rmin / 8.0);
  return rep;
}

}  // namespace slmsim::dem
