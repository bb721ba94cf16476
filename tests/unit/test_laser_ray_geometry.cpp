// Ray geometry: intersection, mirror reflection (thesis eq. 43–48), grid traversal.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "slmsim/core/rng.hpp"
#include "slmsim/laser/ray_tracer.hpp"
#include "slmsim/laser/sphere_bed.hpp"

using namespace slmsim;
using namespace slmsim::laser;

TEST(LaserRayGeometry, IntersectSphere) {
  double t;
  ASSERT_TRUE(intersect_sphere({0, 0, 5}, {0, 0, -1}, {0, 0, 0}, 1.0, t));
  EXPECT_DOUBLE_EQ(t, 4.0);
  EXPECT_FALSE(intersect_sphere({0, 0, 5}, {0, 0, 1}, {0, 0, 0}, 1.0, t));      // behind
  EXPECT_FALSE(intersect_sphere({0, 1.01, 5}, {0, 0, -1}, {0, 0, 0}, 1.0, t));  // miss
  EXPECT_FALSE(intersect_sphere({0, 0, 0.5}, {0, 0, -1}, {0, 0, 0}, 1.0, t));   // starts inside
  ASSERT_TRUE(intersect_sphere({0.6, 0, 5}, {0, 0, -1}, {0, 0, 0}, 1.0, t));
  EXPECT_NEAR(t, 5.0 - 0.8, 1e-15);
}

TEST(LaserRayGeometry, AngleInEqualsAngleOutAndReflectedRayLeaves) {
  RandomStream rs(3, RngPurpose::misc, 0);
  const Vec3 c{1e-4, -2e-4, 3e-4};
  const double r = 6.5e-5;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 p = c + Vec3{rs.uniform(-3, 3), rs.uniform(-3, 3), 4.0} * r;
    const Vec3 target = c + Vec3{rs.uniform(-1, 1), rs.uniform(-1, 1), rs.uniform(-1, 1)} *
                                (0.5 * r);  // inside: |offset| ≤ 0.87 r
    const Vec3 d = normalized(target - p);
    double t;
    ASSERT_TRUE(intersect_sphere(p, d, c, r, t));
    const Vec3 x = p + d * t;
    EXPECT_NEAR(norm(x - c), r, 1e-12 * r);
    const Vec3 n = normalized(x - c);                // eq. 45
    const Vec3 out = reflect(d, n);                  // eq. 44–47
    EXPECT_NEAR(norm(out), 1.0, 1e-14);              // d and n unit
    EXPECT_NEAR(-dot(d, n), dot(out, n), 1e-14);     // angle in = angle out (eq. 48)
    EXPECT_GT(dot(out, n), 0.0);                     // leaves the sphere
    EXPECT_NEAR(dot(cross(d, n), out), 0.0, 1e-14);  // in the plane of incidence
    double t2;
    EXPECT_FALSE(intersect_sphere(x + out * 1e-12, out, c, r, t2));
  }
}

TEST(LaserRayGeometry, GridFirstHitMatchesBruteForce) {
  const Box box = bed_box(3000, 65e-6, 0.3, 0.4);
  const SphereBed bed = random_sphere_bed(3000, 60e-6, 70e-6, box, 11);
  for (double cell : {0.0, 40e-6, 300e-6}) {
    SphereGrid grid;
    grid.build(bed.view(), cell);
    RandomStream rs(5, RngPurpose::misc, 1);
    int hits = 0;
    for (int k = 0; k < 3000; ++k) {
      const Vec3 p{rs.uniform(box.lo.x, box.hi.x), rs.uniform(box.lo.y, box.hi.y),
                   rs.uniform(box.lo.z, box.hi.z + 1e-3)};
      const double cz = rs.uniform(-1, 1), phi = rs.uniform(0, 6.283185307179586);
      const Vec3 d{std::sqrt(1 - cz * cz) * std::cos(phi), std::sqrt(1 - cz * cz) * std::sin(phi), cz};
      const double t_max = k % 3 == 0 ? 2e-4 : std::numeric_limits<double>::infinity();
      const std::int64_t skip = k % 5 == 0 ? 0 : -1;
      double best = std::numeric_limits<double>::infinity();
      std::int64_t best_id = -1;
      for (std::size_t i = 0; i < bed.centres.size(); ++i) {
        double t;
        if (static_cast<std::int64_t>(i) != skip && intersect_sphere(p, d, bed.centres[i], bed.radii[i], t) &&
            t <= t_max && t < best) {
          best = t;
          best_id = static_cast<std::int64_t>(i);
        }
      }
      double t = -1.0;
      const std::int64_t id = grid.first_hit(p, d, t_max, skip, t);
      ASSERT_EQ(id, best_id) << "ray " << k << " cell " << cell;
      if (id >= 0) {
        EXPECT_NEAR(t, best, 1e-15);
        ++hits;
      }
    }
    EXPECT_GT(hits, 500);
  }
}

TEST(LaserRayGeometry, NoTunnellingWithLongSteps) {
  // A single small sphere far below; the ray travels 100 diameters per step.
  const std::vector<Vec3> c{{0, 0, 0}};
  const std::vector<double> r{1e-6};
  RayTracerSettings s;
  s.rays_per_set = 64;
  s.set_interval = 1.0;
  s.speed_reduction = 1.0;
  s.reflectance = StaticReflectance{0.0};
  Box domain;
  domain.lo = {-1e-3, -1e-3, -1e-3};
  domain.hi = {1e-3, 1e-3, 1e-3};
  s.domain = domain;
  RayTracer tracer(s);
  tracer.set_absorbers({c, r, {}});
  BeamState beam;
  beam.radius = 0.9e-6;
  beam.profile = BeamProfile::top_hat;
  beam.focal_point = {0, 0, 0};
  tracer.emit_set(beam, 1.0, 0);
  std::vector<double> e(1, 0.0);
  for (int k = 0; k < 20 && tracer.live_rays() > 0; ++k) tracer.propagate(2e-4, e);  // 100 diameters per step
  EXPECT_EQ(tracer.live_rays(), 0u);
  EXPECT_NEAR(e[0], 1.0, 1e-14);  // every ray hit the sphere and was fully absorbed
  EXPECT_NEAR(tracer.ledger().absorbed, 1.0, 1e-14);
  EXPECT_EQ(tracer.ledger().escaped, 0.0);
}

TEST(LaserRayGeometry, SeveralReflectionsInOneStep) {
  // Two spheres side by side; a ray enters the gap at 45° and bounces between them.
  const std::vector<Vec3> c{{-1.1e-4, 0, 0}, {1.1e-4, 0, 0}};
  const std::vector<double> r{1e-4, 1e-4};
  RayTracerSettings s;
  s.rays_per_set = 1;
  s.speed_reduction = 0.0;
  s.reflectance = StaticReflectance{0.5};
  s.min_energy_fraction = 0.0;
  RayTracer tracer(s);
  tracer.record_ray_set(0);
  tracer.set_absorbers({c, r, {}});
  BeamState beam;
  beam.radius = 1e-9;
  beam.profile = BeamProfile::top_hat;
  beam.direction = normalized(Vec3{0.3, 0, -1});
  beam.focal_point = {-0.25e-4, 0, 0};
  tracer.emit_set(beam, 1.0, 0);
  std::vector<double> e(2, 0.0);
  tracer.propagate(std::numeric_limits<double>::infinity(), e);
  EXPECT_GE(tracer.ledger().hits, 2u);
  EXPECT_GT(e[0], 0.0);
  EXPECT_GT(e[1], 0.0);
  EXPECT_NEAR(tracer.ledger().imbalance(), 0.0, 1e-15);
  ASSERT_EQ(tracer.recorded_paths().size(), 1u);
  EXPECT_EQ(tracer.recorded_paths()[0].size(), tracer.ledger().hits + 2);  // start, hits, exit
}

// The down map (rays along −z) gives the DDA's answer, bit for bit: starts above the bed, on
// its top face, inside it (the map then defers to the DDA), outside its footprint, with a
// skipped sphere and a short segment; also with overlapping spheres (detection spheres).
TEST(LaserRayGeometry, DownMapMatchesGridQuery) {
  const Box box = bed_box(3000, 65e-6, 0.3, 0.4);
  SphereBed bed = random_sphere_bed(3000, 60e-6, 70e-6, box, 11);
  for (int overlap = 0; overlap < 2; ++overlap) {
    if (overlap == 1)
      for (double& r : bed.radii) r *= 1.6;
    for (double cell : {0.0, 40e-6, 300e-6}) {
      SphereGrid grid;
      grid.build(bed.view(), cell);
      grid.build_down_map();
      ASSERT_TRUE(grid.has_down_map());
      const Box& gb = grid.bounds();
      const Vec3 d{0.0, 0.0, -1.0}, inv_d{1.0 / d.x, 1.0 / d.y, 1.0 / d.z};
      RandomStream rs(7, RngPurpose::misc, 2);
      int hits = 0, inside = 0;
      for (int k = 0; k < 20000; ++k) {
        const double margin = k % 7 == 0 ? 2e-4 : 0.0;
        const double z = k % 4 == 0 ? gb.hi.z : k % 4 == 1 ? gb.hi.z + 1e-4 : rs.uniform(gb.lo.z, gb.hi.z);
        const Vec3 p{rs.uniform(gb.lo.x - margin, gb.hi.x + margin),
                     rs.uniform(gb.lo.y - margin, gb.hi.y + margin), z};
        const double t_max = k % 3 == 0 ? 1.5e-4 : std::numeric_limits<double>::infinity();
        const std::int64_t skip = k % 5 == 0 ? static_cast<std::int64_t>(rs.uniform() * 3000.0) : -1;
        double t0 = -1.0, t1 = -1.0;
        const std::int64_t s0 = grid.first_hit_slot(p, d, inv_d, t_max, skip, t0);
        const std::int64_t s1 = grid.first_hit_down(p, d, inv_d, t_max, skip, t1);
        ASSERT_EQ(s1, s0) << "ray " << k << " cell " << cell << " overlap " << overlap;
        if (skip < 0 && grid.has_vertical_kernel()) {  // the AVX2 path, called directly
          double t2 = -1.0;
          ASSERT_EQ(grid.first_hit_down_vertical(p, d, inv_d, t_max, t2), s0) << "ray " << k;
          if (s0 >= 0) {
            ASSERT_EQ(t2, t0) << "ray " << k;
          }
        }
        if (s0 >= 0) {
          ASSERT_EQ(t1, t0) << "ray " << k;
          ++hits;
          inside += z < gb.hi.z;
        }
      }
      EXPECT_GT(hits, 5000);
      EXPECT_GT(inside, 1000);
    }
  }
}

// When the down map is built (at once, lazily, never) changes no result: the ledger and the
// deposits are the same bit for bit, in first-hit and multi-bounce mode.
TEST(LaserRayGeometry, DownMapBuildTimeChangesNothing) {
  const Box box = bed_box(1500, 65e-6, 0.3, 0.4);
  const SphereBed bed = random_sphere_bed(1500, 60e-6, 70e-6, box, 5);
  BeamState beam;
  beam.focal_point = {0.0, 0.0, box.hi.z};
  beam.radius = 0.4 * box.size().x;
  beam.power = 1.0;
  for (const bool first_only : {true, false}) {
    std::vector<std::vector<double>> energy;
    std::vector<EnergyLedger> ledgers;
    for (const double threshold : {0.0, 8.0, std::numeric_limits<double>::infinity()}) {
      RayTracerSettings s;
      s.rays_per_set = 4000;
      s.absorb_first_hit_only = first_only;
      s.down_map_rays_per_absorber = threshold;
      RayTracer tracer(s);
      tracer.set_absorbers(bed.view());
      std::vector<double> e(1500, 0.0), sum(1500, 0.0);
      for (std::uint64_t k = 0; k < 6; ++k) {
        tracer.emit_set(beam, 1e-6, k);
        tracer.propagate(std::numeric_limits<double>::infinity(), e);
        for (std::size_t i = 0; i < e.size(); ++i) sum[i] += e[i];
      }
      EXPECT_EQ(tracer.grid().has_down_map(), threshold < 10.0);
      energy.push_back(sum);
      ledgers.push_back(tracer.ledger());
    }
    for (std::size_t m = 1; m < energy.size(); ++m) {
      EXPECT_EQ(energy[m], energy[0]);
      EXPECT_EQ(ledgers[m].absorbed, ledgers[0].absorbed);
      EXPECT_EQ(ledgers[m].escaped, ledgers[0].escaped);
      EXPECT_EQ(ledgers[m].cut_off, ledgers[0].cut_off);
      EXPECT_EQ(ledgers[m].hits, ledgers[0].hits);
    }
  }
}
