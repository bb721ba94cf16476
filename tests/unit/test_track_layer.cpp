// kind = "track": the powder layer cut, the body's volume, point owners and the track measures
// (scenarios/track/layer.hpp, analysis.hpp; docs/track.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "slmsim/otm/discretisation.hpp"
#include "slmsim/scenarios/track/analysis.hpp"
#include "slmsim/scenarios/track/layer.hpp"

using namespace slmsim;
using namespace slmsim::scenarios::track;

namespace {
io::ParticleRecord rec(std::int64_t id, double x, double y, double z, double r, bool wall = false) {
  io::ParticleRecord p;
  p.id = id;
  p.position = {x, y, z};
  p.radius = r;
  p.wall = wall;
  return p;
}
}  // namespace

TEST(TrackLayer, CutRemovesWhatARecoaterAndTheTrackBoxLeaveOut) {
  // A bed on the floor z = 1e-6 (shifted to 0), xy centre at (100, 50) um.
  const double u = 1e-6;
  std::vector<io::ParticleRecord> bed{
      rec(10, 100 * u, 50 * u, 16 * u, 15 * u),  // bottom at 1 um, top 31: kept
      rec(11, 130 * u, 50 * u, 41 * u, 15 * u),  // top 56 - 1 = 55 > 40: above the layer
      rec(12, 100 * u, 95 * u, 11 * u, 10 * u),  // |y| = 45 > 40: outside the box
      rec(13, 10 * u, 50 * u, 11 * u, 10 * u),   // x - r = -90 - 10 < -90 (plate half length): outside
      rec(14, 70 * u, 20 * u, 11 * u, 10 * u),   // kept
      rec(15, 0, 0, 0, 5 * u, true),             // a wall particle
      rec(16, 190 * u, 5 * u, 11 * u, 10 * u),   // sets the bed's extent: x 200, y -5 .. 105
  };
  LayerCut cut;
  cut.layer_thickness = 40 * u;
  cut.half_width = 40 * u;
  cut.plate_length = 180 * u;
  cut.plate_width = 200 * u;
  io::TrackLayerCounts n;
  const auto kept = cut_layer(bed, cut, n);
  EXPECT_EQ(n.in_file, 6u);
  EXPECT_EQ(n.walls, 1u);
  EXPECT_EQ(n.above_layer, 1u);
  EXPECT_EQ(n.outside_box, 3u);  // 12, 13 and 16 (x + r = 100 > 90)
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[0].id, 10);
  EXPECT_EQ(kept[1].id, 14);
  // Shift: xy centre of the extent (x 0 .. 200 um, y -5 .. 105 um) to 0, floor (1 um) to z = 0.
  EXPECT_NEAR(kept[0].position.x, 0.0, 1e-15);
  EXPECT_NEAR(kept[0].position.y, 0.0, 1e-15);
  EXPECT_NEAR(kept[0].position.z, 15 * u, 1e-15);
  EXPECT_NEAR(kept[1].position.x, -30 * u, 1e-15);
  EXPECT_NEAR(median_diameter(kept), 25 * u, 1e-15);
}

TEST(TrackLayer, UnionVolumeAndOwnersMatchTheSampledBody) {
  const double u = 1e-6;
  // Two overlapping spheres, one of them cut by the plate top.
  std::vector<io::ParticleRecord> layer{rec(3, 0, 0, 9 * u, 10 * u), rec(7, 16 * u, 0, 12 * u, 8 * u)};
  const otm::Body body = layer_body(layer, 80 * u, 60 * u, 20 * u);
  ASSERT_EQ(body.boxes.size(), 1u);
  const double v = union_volume(body);
  // Independent check: midpoint sampling of the indicator on a fine grid.
  const double d = 0.25 * u;
  double sampled = 0.0;
  for (double z = -20 * u + 0.5 * d; z < 30 * u; z += d)
    for (double y = -30 * u + 0.5 * d; y < 30 * u; y += d)
      for (double x = -40 * u + 0.5 * d; x < 40 * u; x += d)
        if (body.contains({x, y, z})) sampled += d * d * d;
  EXPECT_NEAR(v / sampled, 1.0, 2e-3);
  otm::GeneratorSettings g;
  g.spacing = 4 * u;
  g.volume = v;
  const auto disc = otm::generate(body, g);
  EXPECT_NEAR(disc.points.total_volume() / v, 1.0, 1e-12);  // scaled to the given volume
  const auto owner = point_owners(disc.points.positions, body);
  std::size_t in0 = 0, in1 = 0, plate = 0;
  for (std::size_t p = 0; p < owner.size(); ++p) {
    const Vec3& x = disc.points.positions[p];
    if (owner[p] == 0) {
      ++in0;
      EXPECT_LT(norm(x - layer[0].position), 10 * u + 2 * u);
    } else if (owner[p] == 1) {
      ++in1;
      EXPECT_LT(norm(x - layer[1].position), 8 * u + 2 * u);
    } else {
      ++plate;
      EXPECT_LE(x.z, 0.0);
    }
  }
  EXPECT_GT(in0, in1);
  EXPECT_GT(in1, 10u);
  EXPECT_EQ(plate + in0 + in1, owner.size());
}

TEST(TrackAnalysis, PoolSectionsAndFusedCounts) {
  const double h = 1.0;
  // A bead of fused points on the plate from x = 0 to 4, y in {-1, 0, 1}, z in {0.5, 1.5}; melted
  // plate points below it at z = -0.5 for x = 0..4, y = 0; a gap at x = 2 above the plate.
  std::vector<Vec3> x;
  std::vector<std::uint8_t> fused;
  for (int i = 0; i <= 4; ++i) {
    for (int j = -1; j <= 1; ++j)
      for (double z : {0.5, 1.5})
        if (i != 2) {
          x.push_back({double(i), double(j), z});
          fused.push_back(1);
        }
    x.push_back({double(i), 0.0, -0.5});
    fused.push_back(1);
    x.push_back({double(i), 0.0, -1.5});  // not melted
    fused.push_back(0);
  }
  const std::vector<std::uint8_t> gone(x.size(), 0);
  const auto pool = measure_pool(x, fused, gone, h);
  EXPECT_DOUBLE_EQ(pool.length, 5.0);
  EXPECT_DOUBLE_EQ(pool.width, 3.0);
  EXPECT_DOUBLE_EQ(pool.depth, 1.0);
  EXPECT_DOUBLE_EQ(pool.height, 2.0);
  const auto t = measure_track(x, fused, gone, h, 0.0, 4.0, 1.0, 3.0);
  ASSERT_EQ(t.sections.size(), 5u);
  EXPECT_DOUBLE_EQ(t.sections[0].width, 3.0);
  EXPECT_DOUBLE_EQ(t.sections[0].height, 2.0);
  EXPECT_DOUBLE_EQ(t.sections[0].penetration, 1.0);
  EXPECT_DOUBLE_EQ(t.sections[2].width, 0.0);
  EXPECT_DOUBLE_EQ(t.sections[2].penetration, 1.0);
  EXPECT_EQ(t.continuity.verdict, "beads");  // two bodies, x ∈ [−0.5, 1.5] and [2.5, 4.5]
  ASSERT_EQ(t.continuity.beads.size(), 2u);
  ASSERT_EQ(t.continuity.gaps.size(), 1u);
  EXPECT_DOUBLE_EQ(t.continuity.gaps[0].first, 1.5);
  EXPECT_DOUBLE_EQ(t.continuity.gaps[0].second, 2.5);
  EXPECT_EQ(t.bead_segments, 2);
  EXPECT_DOUBLE_EQ(t.bead_fraction, 0.8);
  EXPECT_NEAR(t.width_mean, 2.4, 1e-12);
  // Particles: owner 0 fully fused, 1 partly, 2 not at all, −1 the plate.
  const std::vector<std::int32_t> owner{0, 0, 1, 1, 2, -1};
  const std::vector<std::uint8_t> f{1, 1, 1, 0, 0, 1};
  const std::vector<double> m{1, 2, 1, 3, 1, 5};
  const auto c = count_fused(owner, 3, f, m);
  EXPECT_EQ(c.fully, 1u);
  EXPECT_EQ(c.partly, 1u);
  EXPECT_EQ(c.none, 1u);
  EXPECT_DOUBLE_EQ(c.fraction[1], 0.25);
}

namespace {
// A bar of fused points one cell above the plate top, x = 0 … n−1 (h = 1), with the plate's fused
// top layer below it; `skip` leaves those x out of the bar.
struct Cloud {
  std::vector<Vec3> x;
  std::vector<std::uint8_t> fused;
  void add(Vec3 p, bool f = true) {
    x.push_back(p);
    fused.push_back(f ? 1 : 0);
  }
};
Cloud bar(int n, std::initializer_list<int> skip = {}) {
  Cloud c;
  for (int i = 0; i < n; ++i) {
    c.add({double(i), 0.0, -0.5});  // the plate's top layer, melted: does not join the bar
    c.add({double(i), 0.0, -1.5}, false);
    if (std::find(skip.begin(), skip.end(), i) == skip.end()) {
      c.add({double(i), 0.0, 0.5});
      c.add({double(i), 1.0, 0.5});
    }
  }
  return c;
}
}  // namespace

TEST(TrackAnalysis, ContinuityIsAConnectionAlongX) {
  const double h = 1.0;
  {  // One body from x = 0 to 9: continuous over [0, 9].
    const Cloud c = bar(10);
    const auto k = bead_bodies(c.x, c.fused, {}, h, 0.0, 9.0);
    EXPECT_EQ(k.verdict, "continuous");
    ASSERT_EQ(k.beads.size(), 1u);
    EXPECT_DOUBLE_EQ(k.beads[0].x_min, -0.5);
    EXPECT_DOUBLE_EQ(k.beads[0].x_max, 9.5);
    EXPECT_EQ(k.beads[0].points, 20u);
    EXPECT_TRUE(k.gaps.empty());
    // The same track asked to reach x = 12: it stops 2.5 h short.
    const auto s = bead_bodies(c.x, c.fused, {}, h, 0.0, 12.0);
    EXPECT_EQ(s.verdict, "beads");
    ASSERT_EQ(s.gaps.size(), 1u);
    EXPECT_DOUBLE_EQ(s.gap_length, 2.5);
  }
  {  // Broken at x = 4, 5 (the melted plate beneath does not join the two parts): two beads, one gap.
    const Cloud c = bar(10, {4, 5});
    const auto k = bead_bodies(c.x, c.fused, {}, h, 0.0, 9.0);
    EXPECT_EQ(k.verdict, "beads");
    ASSERT_EQ(k.beads.size(), 2u);
    EXPECT_DOUBLE_EQ(k.beads[0].x_max, 3.5);
    EXPECT_DOUBLE_EQ(k.beads[1].x_min, 5.5);
    ASSERT_EQ(k.gaps.size(), 1u);
    EXPECT_DOUBLE_EQ(k.gaps[0].first, 3.5);
    EXPECT_DOUBLE_EQ(k.gaps[0].second, 5.5);
    EXPECT_DOUBLE_EQ(k.gap_length, 2.0);
    // The broken cells present but gone (removed as vapour) or not melted: the same two beads.
    Cloud g = bar(10);
    std::vector<std::uint8_t> gone(g.x.size(), 0);
    for (std::size_t p = 0; p < g.x.size(); ++p)
      if (g.x[p].z > 0 && (g.x[p].x == 4.0 || g.x[p].x == 5.0)) gone[p] = 1;
    EXPECT_EQ(bead_bodies(g.x, g.fused, gone, h, 0.0, 9.0).beads.size(), 2u);
    for (std::size_t p = 0; p < g.x.size(); ++p)
      if (gone[p]) g.fused[p] = 0;
    EXPECT_EQ(bead_bodies(g.x, g.fused, {}, h, 0.0, 9.0).beads.size(), 2u);
  }
  {  // Links: an edge neighbour (√2 h) joins, a corner neighbour (√3 h) does not; moved points
     // (±0.2 h) stay joined; a lone point is a satellite, not a bead.
    Cloud c;
    c.add({0, 0, 0.5});
    c.add({1, 1, 0.5});  // edge
    c.add({2, 2, 1.5});  // corner of the previous one
    c.add({3, 2, 1.5});
    c.add({9, 0, 0.5});  // lone
    const auto k = bead_bodies(c.x, c.fused, {}, h, 0.0, 3.0);
    ASSERT_EQ(k.beads.size(), 2u);
    EXPECT_EQ(k.beads[0].points, 2u);
    EXPECT_EQ(k.satellites, 1u);
    Cloud m = bar(10);
    for (std::size_t p = 0; p < m.x.size(); ++p) {
      const double s = (p % 3 == 0 ? 0.2 : p % 3 == 1 ? -0.2 : 0.0) * h;
      m.x[p] += Vec3{s, -s, 0.5 * s};
    }
    EXPECT_EQ(bead_bodies(m.x, m.fused, {}, h, 0.0, 9.0).verdict, "continuous");
  }
  {  // Two bars side by side 2 h apart in y: no gap, two bodies; one reaches from end to end: continuous.
    Cloud c = bar(10);
    const std::size_t n = c.x.size();
    for (std::size_t p = 0; p < n; ++p)
      if (c.x[p].z > 0) c.add(c.x[p] + Vec3{0.0, 3.0, 0.0});
    const auto k = bead_bodies(c.x, c.fused, {}, h, 0.0, 9.0);
    EXPECT_EQ(k.beads.size(), 2u);
    EXPECT_TRUE(k.gaps.empty());
    EXPECT_EQ(k.verdict, "continuous");
    // Each bar broken at a different place: no gap along x, but no body from end to end.
    Cloud b = bar(10, {3});
    for (const Vec3& p : bar(10, {7}).x)
      if (p.z > 0) b.add(p + Vec3{0.0, 3.0, 0.0});
    const auto kb = bead_bodies(b.x, b.fused, {}, h, 0.0, 9.0);
    EXPECT_EQ(kb.beads.size(), 4u);
    EXPECT_TRUE(kb.gaps.empty());
    EXPECT_EQ(kb.verdict, "beads");
  }
  {  // Nothing fused above the plate.
    Cloud c = bar(5);
    for (auto& f : c.fused) f = 0;
    EXPECT_EQ(bead_bodies(c.x, c.fused, {}, h, 0.0, 4.0).verdict, "none");
  }
}

TEST(TrackAnalysis, ContactAngleOfASampledCircularCap) {
  // The section of a circular cap on the plate: chord w, contact angle θ (R = w/(2 sin θ), centre at
  // z = −R cos θ), sampled as lattice cells of edge h whose centres lie inside it, at several offsets of
  // the lattice against the cap; the measured angle against θ.
  auto cap = [](double theta, double w, double h, double offset) {
    const double R = 0.5 * w / std::sin(theta), zc = -R * std::cos(theta);
    std::vector<double> y, z;
    const int n = static_cast<int>(std::ceil(R / h)) + 2;
    for (int i = -n; i < n; ++i)
      for (int k = 0; k < 2 * n; ++k) {
        const double yy = (i + 0.5) * h + offset, zz = (k + 0.5) * h;
        if (yy * yy + (zz - zc) * (zz - zc) <= R * R) {
          y.push_back(yy);
          z.push_back(zz);
        }
      }
    return section_contact_angle(y, z, h, -n * h + offset);
  };
  const double w = 100e-6;
  for (const double deg : {30.0, 45.0, 60.0, 90.0, 120.0, 150.0}) {
    const double theta = deg * std::numbers::pi / 180.0;
    double worst[2] = {0.0, 0.0};
    for (int o = 0; o < 7; ++o)
      for (int r = 0; r < 2; ++r) {
        const double h = w / (r == 0 ? 20.0 : 32.0);
        const double a = cap(theta, w, h, h * o / 7.0);
        ASSERT_TRUE(std::isfinite(a)) << deg << " deg";
        worst[r] = std::max(worst[r], std::abs(a - deg));
      }
    std::printf("cap %.0f deg: worst error %.2f deg at w = 20 h, %.2f deg at w = 32 h\n", deg, worst[0],
                worst[1]);
    EXPECT_LT(worst[0], 5.0) << deg << " deg";
    EXPECT_LT(worst[1], 2.5) << deg << " deg";
  }
  // A bead one cell high has no angle to resolve.
  EXPECT_TRUE(std::isnan(section_contact_angle({0.5, 1.5, 2.5}, {0.5, 0.5, 0.5}, 1.0, 0.0)));
}
