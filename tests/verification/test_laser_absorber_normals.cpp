// Ray tracer with per-absorber normals (AbsorberView::normals; docs/laser.md, docs/otm.md "surface
// = indicator"): a ray entering absorber i reflects at the plane through the entry point with
// normal n_i, R is taken at the angle between the ray and n_i, and a ray entering from the inside
// of that plane passes through. Flat slab against (1 − R(0))E, mirrored directions at an inclined
// normal, the energy ledger on a bed with multiple reflections, thread-count determinism.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "slmsim/core/error.hpp"
#include "slmsim/laser/ray_tracer.hpp"
#include "slmsim/laser/sphere_bed.hpp"

using namespace slmsim;
using namespace slmsim::laser;

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

/// One layer of points at z = 0 on a square lattice of spacing h (detection radius h), as the
/// top layer of an OTM slab: 21 × 21 points, all with the same normal.
struct Slab {
  std::vector<Vec3> centres, normals;
  std::vector<double> radii;
  Slab(double h, const Vec3& normal) {
    for (int j = -10; j <= 10; ++j)
      for (int i = -10; i <= 10; ++i) {
        centres.push_back({i * h, j * h, 0.0});
        radii.push_back(h);
        normals.push_back(normal);
      }
  }
  AbsorberView view(bool with_normals = true) const {
    return {centres, radii, {}, with_normals ? std::span<const Vec3>(normals) : std::span<const Vec3>()};
  }
};

/// A vertical top-hat beam of radius 5h onto the slab's centre: one set of `rays` rays, energy 1 J.
RayTracer shoot(const Slab& slab, const ReflectanceModel& model, bool first_only, bool normals,
                std::size_t rays = 4000, bool record = false) {
  RayTracerSettings s;
  s.rays_per_set = rays;
  s.reflectance = model;
  s.absorb_first_hit_only = first_only;
  s.seed = 7;
  RayTracer tracer(s);
  tracer.set_absorbers(slab.view(normals));
  if (record) tracer.record_ray_set(0);
  BeamState beam;
  beam.focal_point = {0.0, 0.0, 0.0};
  beam.direction = {0, 0, -1};
  beam.radius = 5.0 * slab.radii[0];
  beam.profile = BeamProfile::top_hat;
  tracer.emit_set(beam, 1.0, 0);
  std::vector<double> e(slab.centres.size(), 0.0);
  tracer.propagate(inf, e);
  double deposited = 0.0;
  for (double x : e) deposited += x;
  EXPECT_NEAR(deposited, tracer.ledger().absorbed, 1e-14);
  EXPECT_EQ(tracer.live_rays(), 0u);
  return tracer;
}

}  // namespace

// Normals +z, vertical beam: every ray enters the slab's spheres once at normal incidence with respect
// to n, so the slab absorbs exactly (1 − R(0)) E for each model, with or without following the
// reflection (the reflected ray goes straight up and escapes). With the sphere normals (DEM mode)
// the incidence varies over the entry points and the absorbed energy differs.
TEST(LaserAbsorberNormals, FlatSlabAbsorbsOneMinusNormalReflectance) {
  const double h = 4e-6;
  const Slab slab(h, {0, 0, 2.5});  // any length: normalised by the tracer
  const ReflectanceModel models[] = {StaticReflectance{0.25}, ZohdiReflectance{9.0, 1.0},
                                     FresnelReflectance{2.9, 3.0}};
  for (const ReflectanceModel& m : models) {
    const double R0 = reflectance(m, 1.0);
    for (bool first_only : {true, false}) {
      const RayTracer t = shoot(slab, m, first_only, true);
      const EnergyLedger& L = t.ledger();
      std::printf(
          "slab, model %zu, first_only %d: absorbed %.15f J, 1 - R(0) = %.15f, rel. diff %.2e, ledger %.1e\n",
          m.index(), first_only, L.absorbed, 1.0 - R0, (L.absorbed - (1.0 - R0)) / (1.0 - R0),
          L.relative_imbalance());
      EXPECT_NEAR(L.absorbed, 1.0 - R0, 1e-13);
      EXPECT_EQ(L.hits, L.rays_emitted);
      EXPECT_NEAR(first_only ? L.cut_off : L.escaped, R0, 1e-13);
      EXPECT_LE(std::fabs(L.imbalance()), 1e-15);
    }
    if (m.index() != 0) {  // angle-dependent: the sphere normals give another absorption
      const RayTracer dem = shoot(slab, m, true, false);
      std::printf("  the same with the sphere normals: absorbed %.6f J\n", dem.ledger().absorbed);
      EXPECT_GT(std::fabs(dem.ledger().absorbed - (1.0 - R0)), 1e-4);
    }
  }
}

// Normal tilted by 30° in the x–z plane: R is taken at 30°, and the reflected direction is the
// mirror image of the vertical ray at that plane, (sin 60°, 0, cos 60°), not at the sphere.
TEST(LaserAbsorberNormals, InclinedNormalMirrorsTheRay) {
  const double h = 4e-6, a = std::numbers::pi / 6.0;
  const Slab slab(h, {std::sin(a), 0.0, std::cos(a)});
  const ZohdiReflectance z{9.0, 1.0};
  const RayTracer t = shoot(slab, z, false, true, 500, true);
  const EnergyLedger& L = t.ledger();
  EXPECT_NEAR(L.absorbed, 1.0 - z(std::cos(a)), 1e-13);
  EXPECT_EQ(L.hits, L.rays_emitted);  // the mirrored rays climb away from the slab
  const Vec3 expected{std::sin(2 * a), 0.0, std::cos(2 * a)};
  double worst = 0.0;
  ASSERT_EQ(t.recorded_paths().size(), 500u);
  for (const auto& path : t.recorded_paths()) {
    ASSERT_EQ(path.size(), 3u);  // start, hit, exit from the domain
    worst = std::max(worst, norm(normalized(path[2] - path[1]) - expected));
    EXPECT_LT(std::fabs(normalized(path[1] - path[0]).z + 1.0), 1e-12);
  }
  std::printf("inclined normal (30 deg): max |d_reflected - (sin 60, 0, cos 60)| = %.2e\n", worst);
  EXPECT_LT(worst, 1e-12);
}

// Normals −z (pointing into the slab from above): every ray enters from the inside of the planes and
// passes through: nothing is absorbed, no hit is counted, everything escapes.
TEST(LaserAbsorberNormals, RayFromTheInsideOfThePlanePassesThrough) {
  const Slab slab(4e-6, {0, 0, -1});
  const RayTracer t = shoot(slab, StaticReflectance{0.1}, false, true);
  EXPECT_EQ(t.ledger().absorbed, 0.0);
  EXPECT_EQ(t.ledger().hits, 0u);
  EXPECT_NEAR(t.ledger().escaped, 1.0, 1e-14);
}

// Random bed with random outward-ish normals, reflections followed (many bounces, pass-throughs),
// a moving Gaussian beam, reduced speed: the ledger closes to rounding at every step and the result is
// bitwise the same for one and two threads.
TEST(LaserAbsorberNormals, LedgerClosesAndThreadCountDoesNotMatter) {
  const Box box = bed_box(1500, 65e-6, 0.3, 0.5);
  const SphereBed bed = random_sphere_bed(1500, 60e-6, 70e-6, box, 11);
  std::vector<Vec3> normals(bed.centres.size());
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const double u = std::sin(12.9898 * static_cast<double>(i)),
                 v = std::cos(78.233 * static_cast<double>(i));
    normals[i] = {u, v, 0.5 + 0.5 * u * v};  // mostly upwards, some pointing down
  }
  const AbsorberView view{bed.centres, bed.radii, {}, normals};
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    RayTracerSettings s;
    s.rays_per_set = 5000;
    s.set_interval = 1e-7;
    s.reflectance = ZohdiReflectance{2.0, 1.0};
    s.speed_reduction = 3e4;
    RayTracer tracer(s);
    tracer.set_absorbers(view);
    Beam beam;
    beam.power = PowerSchedule::constant(150.0);
    beam.radius = 0.2 * box.size().x;
    beam.path =
        straight_tracks({-0.2 * box.size().x, 0.0, box.hi.z}, {1, 0, 0}, 0.4 * box.size().x, 1.0, 150.0);
    beam.validate();
    std::vector<double> total(bed.centres.size(), 0.0), e(bed.centres.size());
    for (int k = 0; k < 6; ++k) {
      tracer.advance(beam, k * 1e-7, 1e-7, e);
      EXPECT_LE(std::fabs(tracer.ledger().imbalance()), 1e-13 * tracer.ledger().emitted) << "step " << k;
      for (std::size_t i = 0; i < e.size(); ++i) total[i] += e[i] * (k + 1);
    }
    const EnergyLedger L = tracer.ledger();
    EXPECT_GT(L.hits, L.rays_emitted);  // multiple reflections
    EXPECT_GT(L.absorbed, 0.0);
    total.insert(total.end(), {L.absorbed, L.escaped, L.cut_off, L.in_flight});
    return total;
  };
  const int saved = omp_get_max_threads();
  const std::vector<double> a = run(1), b = run(2);
  omp_set_num_threads(saved);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "entry " << i;
}

TEST(LaserAbsorberNormals, RejectsBadNormals) {
  Slab slab(1e-6, {0, 0, 1});
  slab.normals[3] = {0, 0, 0};
  RayTracer t(RayTracerSettings{});
  EXPECT_THROW(t.set_absorbers(slab.view()), Error);
  slab.normals.pop_back();
  EXPECT_THROW(t.set_absorbers(slab.view()), Error);
}
