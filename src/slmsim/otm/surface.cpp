#include "slmsim/otm/surface.hpp"

#include <cmath>
#include <map>
#include <numbers>
#include <tuple>

#include "slmsim/core/error.hpp"

namespace slmsim::otm {

SurfacePoints detect_surface(std::span<const Vec3> positions, std::span<const double> volumes, double spacing,
                             const SurfaceSettings& s, double exact_area) {
  const std::span<const Vec3> x = positions;
  const double h = spacing;
  require(h > 0.0, "surface detection: the spacing must be positive");
  require(x.size() == volumes.size(), "surface detection: positions and volumes differ in size");
  const std::size_t n = x.size();
  SurfacePoints out;
  out.surface.assign(n, 0);
  out.normal.assign(n, Eigen::Vector3d::Zero());
  out.area.assign(n, 0.0);
  const double rd = s.radius_factor * h;
  // Cell list with cells of size rd.
  std::map<std::tuple<long, long, long>, std::vector<std::size_t>> cells;
  auto key = [&](const Vec3& p) {
    return std::make_tuple(static_cast<long>(std::floor(p.x / rd)), static_cast<long>(std::floor(p.y / rd)),
                           static_cast<long>(std::floor(p.z / rd)));
  };
  for (std::size_t p = 0; p < n; ++p) cells[key(x[p])].push_back(p);
  for (std::size_t p = 0; p < n; ++p) {
    const auto [ci, cj, ck] = key(x[p]);
    Vec3 sum{0, 0, 0};
    double vs = 0.0;
    for (long di = -1; di <= 1; ++di)
      for (long dj = -1; dj <= 1; ++dj)
        for (long dk = -1; dk <= 1; ++dk) {
          const auto it = cells.find(std::make_tuple(ci + di, cj + dj, ck + dk));
          if (it == cells.end()) continue;
          for (const std::size_t q : it->second) {
            if (q == p || norm2(x[q] - x[p]) > rd * rd) continue;
            sum += volumes[q] * x[q];
            vs += volumes[q];
          }
        }
    Vec3 o{0, 0, 0};
    if (vs > 0.0) o = x[p] - sum / vs;
    if (vs == 0.0 || norm(o) > s.threshold * h) {
      out.surface[p] = 1;
      const Vec3 nn = vs > 0.0 ? normalized(o) : Vec3{0, 0, 1};
      out.normal[p] = Eigen::Vector3d(nn.x, nn.y, nn.z);
      out.area[p] = volumes[p] / h;
      out.raw_area += out.area[p];
      ++out.count;
    }
  }
  if (exact_area > 0.0 && out.raw_area > 0.0) {
    const double f = exact_area / out.raw_area;
    for (auto& a : out.area) a *= f;
  }
  return out;
}

double body_surface_area(const Body& body) {
  constexpr double pi = std::numbers::pi;
  if (body.spheres.empty() && body.boxes.size() == 1) {
    const Vec3 e = body.boxes[0].hi - body.boxes[0].lo;
    return 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x);
  }
  require(body.boxes.empty(), "surface area: only unions of spheres or a single box are supported");
  double area = 0.0;
  for (const auto& s : body.spheres) area += 4.0 * pi * s.radius * s.radius;
  // Subtract the caps inside the other sphere of each overlapping pair (lens).
  for (std::size_t i = 0; i < body.spheres.size(); ++i)
    for (std::size_t j = i + 1; j < body.spheres.size(); ++j) {
      const auto& a = body.spheres[i];
      const auto& b = body.spheres[j];
      const double d = norm(a.centre - b.centre);
      if (d >= a.radius + b.radius) continue;
      require(d > std::abs(a.radius - b.radius), "surface area: one sphere inside another");
      // Cap heights: plane at distance xa from a's centre.
      const double xa = (d * d + a.radius * a.radius - b.radius * b.radius) / (2.0 * d);
      const double ha = a.radius - xa, hb = b.radius - (d - xa);
      area -= 2.0 * pi * a.radius * ha + 2.0 * pi * b.radius * hb;
    }
  return area;
}

}  // namespace slmsim::otm
