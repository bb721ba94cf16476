// Ray-tracing throughput (rays per second) on random beds of non-overlapping spheres with
// radii 60–70 µm (packing 0.3), for: the raw grid query (first hit, no physics), first hits
// with reflectance/deposition/ledger, full multi-bounce traces (Zohdi n̂ = 2, cut-off 1e-6),
// and reduced-speed stepping (eq. 11, ~20 steps to cross the bed); and the builds of the grid and
// of its down map (both done outside the timed loops of the tracer benchmarks).
//
//   ./build/release/bench/slmsim_bench_laser --benchmark_counters_tabular=true
//   ./build/release/bench/slmsim_bench_laser --benchmark_filter='/1000000/'   # 10^6 spheres
// Args: {sphere count, OpenMP threads}.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <vector>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/rng.hpp"
#include "slmsim/laser/ray_tracer.hpp"
#include "slmsim/laser/sphere_bed.hpp"

using namespace slmsim;
using namespace slmsim::laser;

namespace {

constexpr std::size_t rays_per_iteration = 1 << 16;

struct Bed {
  Box box;
  SphereBed spheres;
};

const Bed& bed(std::size_t count) {
  static std::map<std::size_t, std::unique_ptr<Bed>> cache;
  auto& slot = cache[count];
  if (!slot) {
    slot = std::make_unique<Bed>();
    slot->box = bed_box(count, 65e-6, 0.3, count >= 100000 ? 0.1 : 0.5);
    slot->spheres = random_sphere_bed(count, 60e-6, 70e-6, slot->box, 2024);
  }
  return *slot;
}

BeamState beam_over(const Bed& b) {
  BeamState s;
  s.focal_point = {0.0, 0.0, b.box.hi.z};
  s.radius = 0.4 * b.box.size().x;
  s.power = 1.0;
  s.profile = BeamProfile::gaussian;
  return s;
}

void set_threads(benchmark::State& state) { omp_set_num_threads(static_cast<int>(state.range(1))); }

void report(benchmark::State& state, std::size_t rays) {
  state.SetItemsProcessed(static_cast<std::int64_t>(rays) * state.iterations());
  state.counters["rays/s"] = benchmark::Counter(
      static_cast<double>(rays) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["rays/s/thread"] =
      benchmark::Counter(static_cast<double>(rays) * static_cast<double>(state.iterations()) /
                             static_cast<double>(state.range(1)),
                         benchmark::Counter::kIsRate);
}

// The bare acceleration structure: uniform grid + 3D-DDA + exact intersection, one query per ray.
void BM_GridFirstHitRaw(benchmark::State& state) {
  set_threads(state);
  const Bed& b = bed(static_cast<std::size_t>(state.range(0)));
  SphereGrid grid;
  grid.build(b.spheres.view());
  const BeamState beam = beam_over(b);
  std::vector<Vec3> origins(rays_per_iteration);
  RandomStream rs(1, RngPurpose::misc, 0);
  for (auto& o : origins) {
    const double rho = beam.radius * std::sqrt(rs.uniform()), phi = 2 * constants::pi * rs.uniform();
    o = {rho * std::cos(phi), rho * std::sin(phi), b.box.hi.z + 1e-4};
  }
  {  // coherent order, as the tracer does: rows of 2D bins of the start point
    std::sort(origins.begin(), origins.end(), [&](const Vec3& a, const Vec3& c) {
      const double h = 2 * 65e-6;
      const long ay = std::lround(a.y / h), cy = std::lround(c.y / h);
      return ay != cy ? ay < cy : a.x < c.x;
    });
  }
  const Vec3 d{0, 0, -1};
  const long n = static_cast<long>(origins.size());
  for (auto _ : state) {
    std::int64_t hits = 0;
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : hits)
    for (long i = 0; i < n; ++i) {
      double t;
      hits += grid.first_hit(origins[static_cast<std::size_t>(i)], d, std::numeric_limits<double>::infinity(),
                             -1, t) >= 0;
    }
    benchmark::DoNotOptimize(hits);
  }
  report(state, rays_per_iteration);
}

// Building the grid (what set_absorbers costs whenever the absorbers moved).
void BM_GridBuild(benchmark::State& state) {
  const Bed& b = bed(static_cast<std::size_t>(state.range(0)));
  SphereGrid grid;
  for (auto _ : state) {
    grid.build(b.spheres.view());
    benchmark::DoNotOptimize(grid.item_count());
  }
  state.counters["spheres/s"] = benchmark::Counter(
      static_cast<double>(b.spheres.centres.size()) * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
}

// Building the down map for vertical rays (SphereGrid::build_down_map; the tracer builds it
// once enough vertical rays met the same absorbers, or when asked): its own cost, as the grid's.
void BM_DownMapBuild(benchmark::State& state) {
  const Bed& b = bed(static_cast<std::size_t>(state.range(0)));
  SphereGrid grid;
  grid.build(b.spheres.view());
  for (auto _ : state) {
    grid.build_down_map();
    benchmark::DoNotOptimize(grid.down_map_mean_list());
  }
  state.counters["spheres/s"] = benchmark::Counter(
      static_cast<double>(b.spheres.centres.size()) * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
  state.counters["list"] = grid.down_map_mean_list();
}

// The acceleration structures (grid and down map) are built in the set-up, outside the timed
// loop, as a BVH build is kept out of a query benchmark: their costs are BM_GridBuild and
// BM_DownMapBuild.
void run_tracer(benchmark::State& state, RayTracerSettings s, int steps_to_cross) {
  set_threads(state);
  const Bed& b = bed(static_cast<std::size_t>(state.range(0)));
  s.rays_per_set = rays_per_iteration;
  RayTracer tracer(s);
  tracer.set_absorbers(b.spheres.view());
  tracer.build_down_map();
  std::vector<double> energy(b.spheres.centres.size(), 0.0);
  const BeamState beam = beam_over(b);
  const double step = tracer.domain().size().z / steps_to_cross;
  std::uint64_t set = 0;
  for (auto _ : state) {
    tracer.emit_set(beam, 1e-6, set++);
    if (steps_to_cross <= 0) {
      tracer.propagate(std::numeric_limits<double>::infinity(), energy);
    } else {
      while (tracer.live_rays() > 0) tracer.propagate(step, energy);
    }
    benchmark::DoNotOptimize(energy.data());
  }
  const EnergyLedger& L = tracer.ledger();
  state.counters["hits/ray"] = static_cast<double>(L.hits) / static_cast<double>(L.rays_emitted);
  // Grid queries: one per hit plus the final one that finds nothing (instantaneous mode).
  state.counters["queries/s"] =
      benchmark::Counter(static_cast<double>(rays_per_iteration) * static_cast<double>(state.iterations()) *
                             (1.0 + static_cast<double>(L.hits) / static_cast<double>(L.rays_emitted)),
                         benchmark::Counter::kIsRate);
  state.counters["absorbed"] = L.absorbed / L.emitted;
  state.counters["imbalance"] = std::fabs(L.relative_imbalance());
  report(state, rays_per_iteration);
}

void BM_FirstHit(benchmark::State& state) {
  RayTracerSettings s;
  s.reflectance = ZohdiReflectance{2.0, 1.0};
  s.absorb_first_hit_only = true;
  run_tracer(state, s, 0);
}

void BM_MultiBounce(benchmark::State& state) {
  RayTracerSettings s;
  s.reflectance = ZohdiReflectance{2.0, 1.0};
  run_tracer(state, s, 0);
}

void BM_ReducedSpeed(benchmark::State& state) {
  RayTracerSettings s;
  s.reflectance = ZohdiReflectance{2.0, 1.0};
  s.speed_reduction = 1e4;  // only the step length matters here
  run_tracer(state, s, 20);
}

void args(benchmark::internal::Benchmark* b) {
  for (long n : {1000L, 100000L, 1000000L})
    for (long t : {1L, 2L}) b->Args({n, t});
  b->ArgNames({"spheres", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();
}

}  // namespace

BENCHMARK(BM_GridBuild)
    ->Args({1000})
    ->Args({100000})
    ->Args({1000000})
    ->ArgNames({"spheres"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DownMapBuild)
    ->Args({1000})
    ->Args({100000})
    ->Args({1000000})
    ->ArgNames({"spheres"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GridFirstHitRaw)->Apply(args);
BENCHMARK(BM_FirstHit)->Apply(args);
BENCHMARK(BM_MultiBounce)->Apply(args);
BENCHMARK(BM_ReducedSpeed)->Apply(args);
BENCHMARK_MAIN();
