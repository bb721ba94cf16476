// Ray-tracing source: single-sphere absorption against the closed form (docs/reference.md §1.2),
// exact energy ledger on a random bed, thread-count determinism, reduced speed (eq. 11).
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "slmsim/core/constants.hpp"
#include "slmsim/io/ray_paths.hpp"
#include "slmsim/laser/ray_tracer.hpp"
#include "slmsim/laser/sphere_bed.hpp"

using namespace slmsim;
using namespace slmsim::laser;

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

struct OneSphereCase {
  double n, mu, expected;
};

double run_single_sphere(const ReflectanceModel& model, std::size_t rays, double& emitted) {
  const std::vector<Vec3> c{{1e-5, -2e-5, 3e-5}};
  const std::vector<double> r{65e-6};
  RayTracerSettings s;
  s.rays_per_set = rays;
  s.reflectance = model;
  s.seed = 12345;
  RayTracer tracer(s);
  tracer.set_absorbers({c, r, {}});
  BeamState beam;
  beam.focal_point = c[0];
  beam.radius = r[0];
  beam.profile = BeamProfile::top_hat;
  tracer.emit_set(beam, 1.0, 0);
  std::vector<double> e(1, 0.0);
  tracer.propagate(inf, e);
  EXPECT_EQ(tracer.live_rays(), 0u);
  EXPECT_EQ(tracer.ledger().hits, rays);  // one bounce each: reflected rays leave a lone sphere
  emitted = tracer.ledger().emitted;
  EXPECT_NEAR(e[0], tracer.ledger().absorbed, 1e-12 * e[0]);
  return e[0];
}

Box bed2000_box() { return bed_box(2000, 65e-6, 0.3, 0.5); }

Beam bed_beam(const Box& box, double power) {
  Beam beam;
  beam.power = PowerSchedule::constant(power);
  beam.radius = 0.2 * box.size().x;
  beam.profile = BeamProfile::gaussian;
  beam.path =
      straight_tracks({-0.2 * box.size().x, 0.0, box.hi.z}, {1, 0, 0}, 0.4 * box.size().x, 1.0, power);
  beam.validate();
  return beam;
}

}  // namespace

TEST(LaserRayTracing, SingleSphereAbsorbedFractionMatchesClosedForm) {
  const OneSphereCase cases[] = {{1.5, 1.0, 0.908222},
                                 {2.0, 1.0, 0.839403},
                                 {3.0, 1.0, 0.723797},
                                 {4.0, 1.0, 0.633362},
                                 {2.0, 2.0, 0.926243}};
  const std::size_t N = 200000;
  for (const auto& k : cases) {
    double emitted = 0.0;
    const double absorbed = run_single_sphere(ZohdiReflectance{k.n, k.mu}, N, emitted);
    EXPECT_NEAR(emitted, 1.0, 1e-15);
    const double sigma = std::sqrt(k.expected * (1 - k.expected) / static_cast<double>(N));
    EXPECT_NEAR(absorbed / emitted, k.expected, 3.0 * sigma) << "n = " << k.n << ", mu = " << k.mu;
  }
  // Static reflectance: exactly 1 − R of the energy.
  double emitted = 0.0;
  EXPECT_NEAR(run_single_sphere(StaticReflectance{0.3}, 1000, emitted), 0.7, 1e-13);
}

TEST(LaserRayTracing, RaySetEnergySumsToPowerTimesInterval) {
  const std::vector<Vec3> c{{0, 0, 0}};
  const std::vector<double> r{1e-4};
  for (auto mode : {RayEnergyMode::uniform_positions_weighted, RayEnergyMode::sampled_positions_equal}) {
    RayTracerSettings s;
    s.rays_per_set = 777;
    s.energy_mode = mode;
    s.set_interval = 1e-7;
    RayTracer tracer(s);
    tracer.set_absorbers({c, r, {}});
    BeamState beam;
    beam.radius = 5e-5;
    beam.power = 123.0;
    tracer.emit_set(beam, beam.power * s.set_interval, 4);
    long double sum = 0.0L;
    double rho2 = 0.0;
    for (const Ray& ray : tracer.rays()) {
      sum += ray.energy;
      rho2 += ray.energy * (ray.position.x * ray.position.x + ray.position.y * ray.position.y);
      EXPECT_LE(ray.position.x * ray.position.x + ray.position.y * ray.position.y,
                beam.radius * beam.radius * (1 + 1e-12));
    }
    EXPECT_NEAR(static_cast<double>(sum), 123.0 * 1e-7, 1e-15 * 123e-7);  // to rounding
    EXPECT_NEAR(tracer.ledger().emitted, 123.0 * 1e-7, 1e-15 * 123e-7);
    // Energy-weighted mean ρ² of the truncated Gaussian: R²/2 · (1 − 3e^{-2})/(1 − e^{-2}).
    const double expected = 0.5 * 25e-10 * (1 - 3 * std::exp(-2.0)) / (1 - std::exp(-2.0));
    EXPECT_NEAR(rho2 / static_cast<double>(sum), expected, 0.08 * expected);
  }
}

TEST(LaserRayTracing, LedgerClosesOnRandomBed) {
  const Box box = bed2000_box();
  const SphereBed bed = random_sphere_bed(2000, 60e-6, 70e-6, box, 42);
  for (bool instantaneous : {true, false}) {
    RayTracerSettings s;
    s.rays_per_set = 3000;
    s.set_interval = 2e-7;
    s.reflectance = ZohdiReflectance{2.0, 1.0};
    s.speed_reduction = instantaneous ? 0.0 : 2e4;
    s.seed = 9;
    RayTracer tracer(s);
    tracer.set_absorbers(bed.view());
    const Beam beam = bed_beam(box, 200.0);
    std::vector<double> e(bed.centres.size());
    double deposited = 0.0;
    const double dt = 1e-7;
    for (int k = 0; k < 12; ++k) {
      tracer.advance(beam, k * dt, dt, e);
      for (double x : e) deposited += x;
      const EnergyLedger& L = tracer.ledger();
      EXPECT_LE(std::fabs(L.imbalance()), 1e-12 * L.emitted) << "step " << k;
    }
    const EnergyLedger& L = tracer.ledger();
    EXPECT_NEAR(L.emitted, 200.0 * 2e-7 * 6, 1e-12 * L.emitted);  // sets at 0, 2e-7, ..., 1e-6
    EXPECT_NEAR(deposited, L.absorbed, 1e-12 * L.absorbed);
    EXPECT_GT(L.absorbed, 0.5 * L.emitted);
    EXPECT_GT(L.hits, L.rays_emitted);  // multiple bounces happen
    if (instantaneous) {
      EXPECT_EQ(L.in_flight, 0.0);
    } else {
      EXPECT_GT(L.in_flight, 0.0);
    }
    EXPECT_GT(L.escaped, 0.0);
  }
}

TEST(LaserRayTracing, IdenticalForOneAndTwoThreads) {
  const Box box = bed2000_box();
  const SphereBed bed = random_sphere_bed(2000, 60e-6, 70e-6, box, 43);
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    RayTracerSettings s;
    s.rays_per_set = 5000;
    s.set_interval = 1e-7;
    s.reflectance = FresnelReflectance{2.9, 3.9};
    s.speed_reduction = 3e4;
    RayTracer tracer(s);
    tracer.set_absorbers(bed.view());
    const Beam beam = bed_beam(box, 150.0);
    std::vector<double> total(bed.centres.size(), 0.0), e(bed.centres.size());
    for (int k = 0; k < 6; ++k) {
      tracer.advance(beam, k * 1e-7, 1e-7, e);
      for (std::size_t i = 0; i < e.size(); ++i) total[i] += e[i] * (k + 1);  // order-sensitive fingerprint
    }
    const EnergyLedger L = tracer.ledger();
    total.push_back(L.absorbed);
    total.push_back(L.escaped);
    total.push_back(L.cut_off);
    total.push_back(L.in_flight);
    return total;
  };
  const int saved = omp_get_max_threads();
  const std::vector<double> a = run(1), b = run(2);
  omp_set_num_threads(saved);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "entry " << i;  // bitwise
}

TEST(LaserRayTracing, ReducedSpeedConvergesToInstantaneous) {
  const Box box = bed2000_box();
  const SphereBed bed = random_sphere_bed(2000, 60e-6, 70e-6, box, 44);
  const double dt = 1e-7, pulse = 2e-6;
  auto absorbed_during_pulse = [&](double k_reduce, double& final_absorbed) {
    RayTracerSettings s;
    s.rays_per_set = 400;
    s.set_interval = dt;
    s.reflectance = ZohdiReflectance{3.0, 1.0};
    s.speed_reduction = k_reduce;
    RayTracer tracer(s);
    tracer.set_absorbers(bed.view());
    Beam beam = bed_beam(box, 100.0);
    beam.power = PowerSchedule::pulse(100.0, pulse);
    std::vector<double> e(bed.centres.size());
    int step = 0;
    double during = 0.0;
    for (; step < 20; ++step) tracer.advance(beam, step * dt, dt, e);
    during = tracer.ledger().absorbed;
    for (; tracer.live_rays() > 0 && step < 100000; ++step) tracer.advance(beam, step * dt, dt, e);
    EXPECT_EQ(tracer.live_rays(), 0u);
    final_absorbed = tracer.ledger().absorbed;
    return during;
  };
  double ref_final = 0.0;
  const double ref = absorbed_during_pulse(0.0, ref_final);
  EXPECT_NEAR(ref, ref_final, 1e-12 * ref);
  double previous_error = inf;
  for (double k : {1e5, 1e4, 1e3}) {
    double final_absorbed = 0.0;
    const double during = absorbed_during_pulse(k, final_absorbed);
    // Same rays, same exact geometry: once all rays have ended, the same energy is absorbed.
    EXPECT_NEAR(final_absorbed, ref_final, 1e-9 * ref_final) << "k = " << k;
    const double error = std::fabs(during - ref) / ref;
    EXPECT_LT(error, previous_error) << "k = " << k;
    previous_error = error;
  }
  EXPECT_LT(previous_error, 0.01);
}

TEST(LaserRayTracing, AbsorbFirstHitOnlyAndEnergyCutoff) {
  const Box box = bed2000_box();
  const SphereBed bed = random_sphere_bed(2000, 60e-6, 70e-6, box, 45);
  RayTracerSettings s;
  s.rays_per_set = 2000;
  s.reflectance = from_absorptivity(0.4);
  s.absorb_first_hit_only = true;
  RayTracer tracer(s);
  tracer.set_absorbers(bed.view());
  const Beam beam = bed_beam(box, 100.0);
  std::vector<double> e(bed.centres.size());
  tracer.advance(beam, 0.0, 1e-7, e);
  const EnergyLedger& L = tracer.ledger();
  EXPECT_EQ(L.hits, L.rays_emitted);  // every ray hits the bed once
  EXPECT_NEAR(L.absorbed, 0.4 * L.emitted, 1e-12 * L.emitted);
  EXPECT_NEAR(L.cut_off, 0.6 * L.emitted, 1e-12 * L.emitted);
  EXPECT_LE(std::fabs(L.imbalance()), 1e-12 * L.emitted);

  // A high cut-off fraction ends rays early; the remainder is booked as cut off.
  RayTracerSettings c;
  c.rays_per_set = 2000;
  c.reflectance = StaticReflectance{0.5};
  c.min_energy_fraction = 0.2;  // 1 → 0.5 → 0.25 → 0.125 < 0.2: at most three hits
  RayTracer cut(c);
  cut.set_absorbers(bed.view());
  cut.advance(beam, 0.0, 1e-7, e);
  EXPECT_LE(cut.ledger().hits, 3 * cut.ledger().rays_emitted);
  EXPECT_GT(cut.ledger().cut_off, 0.0);
  EXPECT_LE(std::fabs(cut.ledger().imbalance()), 1e-12 * cut.ledger().emitted);
}

TEST(LaserRayTracing, RecordsRayPathsAndWritesVtp) {
  const Box box = bed2000_box();
  const SphereBed bed = random_sphere_bed(2000, 60e-6, 70e-6, box, 46);
  RayTracerSettings s;
  s.rays_per_set = 50;
  RayTracer tracer(s);
  tracer.record_ray_set(1);
  tracer.set_absorbers(bed.view());
  const Beam beam = bed_beam(box, 100.0);
  std::vector<double> e(bed.centres.size());
  for (int k = 0; k < 3; ++k) tracer.advance(beam, k * 1e-7, 1e-7, e);
  const auto& paths = tracer.recorded_paths();
  ASSERT_EQ(paths.size(), 50u);
  std::size_t points = 0;
  for (const auto& p : paths) {
    EXPECT_GE(p.size(), 2u);
    EXPECT_NEAR(p.front().z, tracer.domain().hi.z, 1e-12);  // starts where the beam enters
    points += p.size();
  }
  const std::string file = testing::TempDir() + "/slmsim_rays.vtp";
  io::write_ray_paths_vtp(file, paths);
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_NE(text.find("<VTKFile type=\"PolyData\""), std::string::npos);
  EXPECT_NE(text.find("NumberOfPoints=\"" + std::to_string(points) + "\""), std::string::npos);
  EXPECT_NE(text.find("NumberOfLines=\"50\""), std::string::npos);
  EXPECT_NE(text.find("</VTKFile>"), std::string::npos);
  std::remove(file.c_str());
}
