// First-hit throughput on the same sphere bed: slmsim's uniform grid + 3D-DDA versus Embree 3
// (Debian's libembree-dev, RTC_GEOMETRY_TYPE_SPHERE_POINT, rtcIntersect1 per ray), one thread,
// same rays, in one run; prints rays/s of both, the ratio, the build times and how many first
// hits agree. Also the whole ray model of slmsim (emission + first hit + Zohdi + deposit +
// ledger), which must not be slower than Embree's bare query either.
//
// Not part of the CMake build (Embree is optional): bench/laser_embree_compare.sh compiles and runs it.
//   bench/laser_embree_compare.sh [spheres ...]      (default: 1000 100000 1000000)
#include <embree3/rtcore.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <vector>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/rng.hpp"
#include "slmsim/laser/ray_tracer.hpp"
#include "slmsim/laser/sphere_bed.hpp"

using namespace slmsim;
using namespace slmsim::laser;

namespace {

// CPU time of the calling thread: on a shared machine it leaves out the time the thread waits
// for a core (wall time there measures the other jobs as much as this one).
double now() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

template <class F>
double median_seconds(int reps, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const double t0 = now();
    f();
    t.push_back(now() - t0);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> counts;
  for (int i = 1; i < argc; ++i) counts.push_back(static_cast<std::size_t>(std::atol(argv[i])));
  if (counts.empty()) counts = {1000, 100000, 1000000};
  omp_set_num_threads(1);
  constexpr std::size_t nrays = 1 << 16;
  constexpr int reps = 9;
  RTCDevice device = rtcNewDevice("threads=1");
  if (!device) {
    std::fprintf(stderr, "embree: cannot create a device\n");
    return 1;
  }
  std::printf("%-9s %12s %12s %8s %12s %8s %10s %10s %9s\n", "spheres", "grid ray/s", "embree ray/s", "ratio",
              "model ray/s", "ratio", "grid build", "bvh build", "agree");
  for (const std::size_t count : counts) {
    // The bed and the rays of bench_laser.cpp's BM_GridFirstHitRaw.
    const Box box = bed_box(count, 65e-6, 0.3, count >= 100000 ? 0.1 : 0.5);
    const SphereBed bed = random_sphere_bed(count, 60e-6, 70e-6, box, 2024);
    const double beam_radius = 0.4 * box.size().x;
    std::vector<Vec3> origins(nrays);
    RandomStream rs(1, RngPurpose::misc, 0);
    for (auto& o : origins) {
      const double rho = beam_radius * std::sqrt(rs.uniform()), phi = 2 * constants::pi * rs.uniform();
      o = {rho * std::cos(phi), rho * std::sin(phi), box.hi.z + 1e-4};
    }
    std::sort(origins.begin(), origins.end(), [&](const Vec3& a, const Vec3& c) {
      const double h = 2 * 65e-6;
      const long ay = std::lround(a.y / h), cy = std::lround(c.y / h);
      return ay != cy ? ay < cy : a.x < c.x;
    });
    const Vec3 d{0, 0, -1};

    // slmsim grid.
    SphereGrid grid;
    const double grid_build = median_seconds(3, [&] { grid.build(bed.view()); });
    std::vector<std::int64_t> grid_hit(nrays);
    auto run_grid = [&] {
      for (std::size_t i = 0; i < nrays; ++i) {
        double t;
        grid_hit[i] = grid.first_hit(origins[i], d, std::numeric_limits<double>::infinity(), -1, t);
      }
    };

    // Embree: sphere points (x, y, z, r) in float, relative to the bed's lower corner.
    const Vec3 o0 = box.lo;
    RTCScene scene = nullptr;
    const double bvh_build = median_seconds(3, [&] {
      if (scene) rtcReleaseScene(scene);
      scene = rtcNewScene(device);
      rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
      RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                            RTC_FORMAT_FLOAT4, 4 * sizeof(float), count));
      for (std::size_t i = 0; i < count; ++i) {
        const Vec3 c = bed.centres[i] - o0;
        v[4 * i] = static_cast<float>(c.x);
        v[4 * i + 1] = static_cast<float>(c.y);
        v[4 * i + 2] = static_cast<float>(c.z);
        v[4 * i + 3] = static_cast<float>(bed.radii[i]);
      }
      rtcCommitGeometry(geom);
      rtcAttachGeometry(scene, geom);
      rtcReleaseGeometry(geom);
      rtcCommitScene(scene);
    });
    std::vector<std::int64_t> embree_hit(nrays);
    auto run_embree = [&] {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      for (std::size_t i = 0; i < nrays; ++i) {
        RTCRayHit rh;
        const Vec3 o = origins[i] - o0;
        rh.ray.org_x = static_cast<float>(o.x);
        rh.ray.org_y = static_cast<float>(o.y);
        rh.ray.org_z = static_cast<float>(o.z);
        rh.ray.dir_x = 0.0f;
        rh.ray.dir_y = 0.0f;
        rh.ray.dir_z = -1.0f;
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = std::numeric_limits<float>::infinity();
        rh.ray.mask = 0xFFFFFFFFu;
        rh.ray.flags = 0;
        rh.ray.time = 0.0f;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &ctx, &rh);
        embree_hit[i] =
            rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? -1 : static_cast<std::int64_t>(rh.hit.primID);
      }
    };

    // slmsim's whole first-hit model (RayTracer: emission, grid query, Zohdi, deposit, ledger).
    RayTracerSettings s;
    s.rays_per_set = nrays;
    s.reflectance = ZohdiReflectance{2.0, 1.0};
    s.absorb_first_hit_only = true;
    RayTracer tracer(s);
    tracer.set_absorbers(bed.view());
    std::vector<double> energy(count, 0.0);
    BeamState beam;
    beam.focal_point = {0.0, 0.0, box.hi.z};
    beam.radius = beam_radius;
    beam.power = 1.0;
    std::uint64_t set = 0;
    auto run_model = [&] {
      tracer.emit_set(beam, 1e-6, set++);
      tracer.propagate(std::numeric_limits<double>::infinity(), energy);
    };

    // The three timed in turn within each repetition, so that all see the same load.
    std::vector<double> tg, te, tm;
    for (int r = 0; r < reps; ++r) {
      tg.push_back(median_seconds(1, run_grid));
      te.push_back(median_seconds(1, run_embree));
      tm.push_back(median_seconds(1, run_model));
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    const double t_grid = median(tg), t_embree = median(te), t_model = median(tm);
    std::size_t agree = 0;
    for (std::size_t i = 0; i < nrays; ++i) agree += grid_hit[i] == embree_hit[i];

    const double r_grid = nrays / t_grid, r_embree = nrays / t_embree, r_model = nrays / t_model;
    std::printf("%-9zu %12.4g %12.4g %8.2f %12.4g %8.2f %9.3gs %9.3gs %8.4f%%\n", count, r_grid, r_embree,
                r_grid / r_embree, r_model, r_model / r_embree, grid_build, bvh_build,
                100.0 * static_cast<double>(agree) / nrays);
    std::fflush(stdout);
    rtcReleaseScene(scene);
  }
  rtcReleaseDevice(device);
  std::printf(
      "ratio = slmsim / Embree (> 1: slmsim faster); one thread; thread CPU time, median of %d interleaved "
      "runs of %zu rays\n",
      reps, nrays);
  return 0;
}
