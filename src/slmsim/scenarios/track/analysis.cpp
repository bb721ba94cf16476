#include "slmsim/scenarios/track/analysis.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <set>

namespace slmsim::scenarios::track {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void mean_std(const std::vector<double>& v, double& mean, double& sd) {
  mean = sd = 0.0;
  if (v.empty()) return;
  for (double a : v) mean += a;
  mean /= static_cast<double>(v.size());
  for (double a : v) sd += (a - mean) * (a - mean);
  sd = std::sqrt(sd / static_cast<double>(v.size()));
}

// Union–find with path halving; the root of a set is its smallest index (deterministic).
std::size_t root(std::vector<std::size_t>& parent, std::size_t a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}
void unite(std::vector<std::size_t>& parent, std::size_t a, std::size_t b) {
  a = root(parent, a);
  b = root(parent, b);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}
}  // namespace

Continuity bead_bodies(const std::vector<Vec3>& x, const std::vector<std::uint8_t>& fused,
                       const std::vector<std::uint8_t>& gone, double h, double x0, double x1, double link) {
  Continuity c;
  std::vector<std::size_t> pts;
  for (std::size_t p = 0; p < x.size(); ++p)
    if (fused[p] && !(!gone.empty() && gone[p]) && x[p].z > 0.0) pts.push_back(p);
  // Sweep along x: only pairs within link·h in x can be linked.
  std::sort(pts.begin(), pts.end(),
            [&](std::size_t a, std::size_t b) { return x[a].x < x[b].x || (x[a].x == x[b].x && a < b); });
  const double reach = link * h, reach2 = reach * reach;
  std::vector<std::size_t> parent(pts.size());
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = i + 1; j < pts.size() && x[pts[j]].x - x[pts[i]].x <= reach; ++j)
      if (norm2(x[pts[j]] - x[pts[i]]) <= reach2) unite(parent, i, j);
  std::vector<Bead> bodies(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Bead& b = bodies[root(parent, i)];
    const double xi = x[pts[i]].x;
    if (b.points == 0) b.x_min = b.x_max = xi;
    b.x_min = std::min(b.x_min, xi);
    b.x_max = std::max(b.x_max, xi);
    ++b.points;
  }
  for (Bead& b : bodies) {
    if (b.points == 1) ++c.satellites;
    if (b.points < 2) continue;
    b.x_min -= 0.5 * h;  // cell faces
    b.x_max += 0.5 * h;
    c.beads.push_back(b);
  }
  std::sort(c.beads.begin(), c.beads.end(), [](const Bead& a, const Bead& b) {
    return a.x_min < b.x_min || (a.x_min == b.x_min && a.x_max < b.x_max);
  });
  // What no bead covers along [x0, x1] (the beads' x extents may overlap).
  double covered = x0;
  auto gap_to = [&](double end) {
    end = std::min(end, x1);
    if (end - covered > 0.5 * h) {
      c.gaps.emplace_back(covered, end);
      c.gap_length += end - covered;
    }
  };
  for (const Bead& b : c.beads) {
    gap_to(b.x_min);
    covered = std::max(covered, b.x_max);
  }
  gap_to(x1);
  // Continuous: one body reaches from the start of the track to its end (other bodies beside it are
  // reported as beads, not as breaks).
  bool spans = false;
  for (const Bead& b : c.beads) spans = spans || (b.x_min <= x0 + 0.5 * h && b.x_max >= x1 - 0.5 * h);
  c.verdict = c.beads.empty() ? "none" : spans ? "continuous" : "beads";
  return c;
}

double section_contact_angle(const std::vector<double>& y, const std::vector<double>& z, double h,
                             double y_lo) {
  std::set<std::pair<long long, long long>> cells;
  long long top_layer = -1;
  for (std::size_t p = 0; p < y.size(); ++p) {
    if (!(z[p] > 0.0)) continue;
    const auto i = static_cast<long long>(std::floor((y[p] - y_lo) / h));
    const auto k = static_cast<long long>(std::floor(z[p] / h));
    cells.insert({i, k});
    top_layer = std::max(top_layer, k);
  }
  if (top_layer < 1) return kNaN;
  // The exposed faces' centres, in cell units about the section's first cell.
  const double i0 = static_cast<double>(cells.begin()->first);
  std::vector<std::array<double, 2>> f;
  for (const auto& [i, k] : cells) {
    const double yc = static_cast<double>(i) - i0 + 0.5, zc = static_cast<double>(k) + 0.5;
    if (!cells.count({i, k + 1})) f.push_back({yc, zc + 0.5});
    if (k > 0 && !cells.count({i, k - 1})) f.push_back({yc, zc - 0.5});
    if (!cells.count({i - 1, k})) f.push_back({yc - 0.5, zc});
    if (!cells.count({i + 1, k})) f.push_back({yc + 0.5, zc});
  }
  // Kåsa: y² + z² + D y + E z + F = 0 in the least-squares sense; centre (−D/2, −E/2).
  Eigen::MatrixXd A(f.size(), 3);
  Eigen::VectorXd b(f.size());
  for (std::size_t m = 0; m < f.size(); ++m) {
    A.row(static_cast<Eigen::Index>(m)) << f[m][0], f[m][1], 1.0;
    b(static_cast<Eigen::Index>(m)) = -(f[m][0] * f[m][0] + f[m][1] * f[m][1]);
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < 3) return kNaN;
  const Eigen::Vector3d s = qr.solve(b);
  const double zc = -0.5 * s(1), yc = -0.5 * s(0), r2 = yc * yc + zc * zc - s(2);
  if (!(r2 > 0.0)) return kNaN;
  return std::acos(std::clamp(-zc / std::sqrt(r2), -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

PoolMeasure measure_pool(const std::vector<Vec3>& x, const std::vector<std::uint8_t>& liquid,
                         const std::vector<std::uint8_t>& gone, double h) {
  PoolMeasure m;
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (std::size_t p = 0; p < x.size(); ++p) {
    if (!liquid[p] || (!gone.empty() && gone[p])) continue;
    ++m.points;
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], x[p][k]);
      hi[k] = std::max(hi[k], x[p][k]);
    }
  }
  if (m.points == 0) return m;
  m.length = hi.x - lo.x + h;
  m.width = hi.y - lo.y + h;
  m.depth = std::max(0.0, -lo.z + 0.5 * h);
  m.height = std::max(0.0, hi.z + 0.5 * h);
  if (lo.z > 0.0) m.depth = 0.0;
  if (hi.z < 0.0) m.height = 0.0;
  return m;
}

TrackMeasure measure_track(const std::vector<Vec3>& x, const std::vector<std::uint8_t>& fused,
                           const std::vector<std::uint8_t>& gone, double h, double x0, double x1, double dx,
                           double half_width) {
  TrackMeasure t;
  const auto nb = static_cast<std::size_t>(std::max(1.0, std::ceil(2.0 * half_width / h - 1e-9)));
  const auto ns = x1 >= x0 ? static_cast<std::size_t>(std::floor((x1 - x0) / dx + 1e-9)) + 1 : 0;
  std::vector<double> widths, heights, depths, angles;
  bool previous = false;
  std::size_t beads = 0;
  for (std::size_t s = 0; s < ns; ++s) {
    Section c;
    c.x = x0 + static_cast<double>(s) * dx;
    c.y.resize(nb);
    c.surface.assign(nb, kNaN);
    c.track_top.assign(nb, kNaN);
    c.fusion_depth.assign(nb, kNaN);
    for (std::size_t b = 0; b < nb; ++b) c.y[b] = -half_width + (static_cast<double>(b) + 0.5) * h;
    double ylo = 1e300, yhi = -1e300, top = -1e300, bottom = 1e300;
    std::vector<double> bead_y, bead_z;  // the fused points above the plate top (the contact angle)
    for (std::size_t p = 0; p < x.size(); ++p) {
      if ((!gone.empty() && gone[p]) || std::abs(x[p].x - c.x) >= 0.5 * h) continue;
      const double fb = std::floor((x[p].y + half_width) / h);
      if (fb < 0 || fb >= static_cast<double>(nb)) continue;
      const auto b = static_cast<std::size_t>(fb);
      const double ztop = x[p].z + 0.5 * h;
      if (!(c.surface[b] >= ztop)) c.surface[b] = ztop;
      if (!fused[p]) continue;
      if (!(c.track_top[b] >= ztop)) c.track_top[b] = ztop;
      if (x[p].z < 0.0) {
        const double depth = -x[p].z + 0.5 * h;
        if (!(c.fusion_depth[b] >= depth)) c.fusion_depth[b] = depth;
        bottom = std::min(bottom, x[p].z);
      } else {
        ylo = std::min(ylo, x[p].y);
        yhi = std::max(yhi, x[p].y);
        top = std::max(top, x[p].z);
        if (x[p].z > 0.0) {
          bead_y.push_back(x[p].y);
          bead_z.push_back(x[p].z);
        }
      }
    }
    const bool bead = top > -1e299;
    c.width = bead ? yhi - ylo + h : 0.0;
    c.height = bead ? top + 0.5 * h : 0.0;
    c.penetration = bottom < 1e299 ? -bottom + 0.5 * h : 0.0;
    c.contact_angle = section_contact_angle(bead_y, bead_z, h, -half_width);
    if (std::isfinite(c.contact_angle)) angles.push_back(c.contact_angle);
    widths.push_back(c.width);
    heights.push_back(c.height);
    depths.push_back(c.penetration);
    if (bead) {
      ++beads;
      if (!previous) ++t.bead_segments;
    }
    previous = bead;
    t.sections.push_back(std::move(c));
  }
  mean_std(widths, t.width_mean, t.width_std);
  mean_std(heights, t.height_mean, t.height_std);
  mean_std(depths, t.penetration_mean, t.penetration_std);
  mean_std(angles, t.contact_angle_mean, t.contact_angle_std);
  t.contact_angle_sections = angles.size();
  t.bead_fraction = ns ? static_cast<double>(beads) / static_cast<double>(ns) : 0.0;
  t.continuity = bead_bodies(x, fused, gone, h, x0, x1);
  return t;
}

FusedCounts count_fused(const std::vector<std::int32_t>& owner, std::size_t particles,
                        const std::vector<std::uint8_t>& fused, const std::vector<double>& mass) {
  FusedCounts c;
  std::vector<double> total(particles, 0.0), melted(particles, 0.0);
  for (std::size_t p = 0; p < owner.size(); ++p) {
    if (owner[p] < 0) continue;
    const auto k = static_cast<std::size_t>(owner[p]);
    total[k] += mass[p];
    if (fused[p]) melted[k] += mass[p];
  }
  c.fraction.resize(particles);
  for (std::size_t k = 0; k < particles; ++k) {
    const double f = total[k] > 0 ? melted[k] / total[k] : 0.0;
    c.fraction[k] = f;
    if (f >= 1.0 - 1e-12)
      ++c.fully;
    else if (f > 0.0)
      ++c.partly;
    else
      ++c.none;
  }
  return c;
}

std::string sections_csv(const TrackMeasure& m) {
  std::string s = "section_x,y,surface_z,track_top_z,fusion_depth,contact_angle_deg\n";
  for (const auto& c : m.sections)
    for (std::size_t b = 0; b < c.y.size(); ++b)
      s += fmt::format("{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.6g}\n", c.x, c.y[b], c.surface[b],
                       c.track_top[b], c.fusion_depth[b], c.contact_angle);
  return s;
}

}  // namespace slmsim::scenarios::track
