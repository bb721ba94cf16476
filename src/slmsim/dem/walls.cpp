// The planar walls: the open box, and the wall pipeline of System (pair_pipeline.hpp).
#include <algorithm>

#include "slmsim/dem/pair_pipeline.hpp"

namespace slmsim::dem {

std::vector<PlaneWall> open_box_walls(const Vec3& lo, const Vec3& hi) {
  return {{lo, {0, 0, 1}}, {lo, {1, 0, 0}}, {hi, {-1, 0, 0}}, {lo, {0, 1, 0}}, {hi, {0, -1, 0}}};
}

namespace detail {

// Adds the wall contacts of free particles [i0, i1) to their forces and torques, particle after
// particle, each in wall order; returns their number. Candidates are screened and packed without
// branches (like the pairs) and evaluated kBatch at a time.
std::size_t add_wall_forces(SimdVariant simd, const std::int32_t* __restrict offset,
                            const std::int32_t* __restrict candidates, const std::int32_t* __restrict owners,
                            const double* __restrict eeff, const double* __restrict meff,
                            const PlaneWall* __restrict walls, std::size_t i0, std::size_t i1, Particles& p,
                            const ContactModel::Coefficients& coefficients, double& max_ratio) {
  using W = WallPack;
  alignas(64) double pack[static_cast<std::size_t>(W::field_count) * kBatch];
  std::int32_t owner[kBatch], candidate[kBatch];
  std::size_t count = 0, contacts = 0;
  const auto flush = [&] {
    if (count == 0) return;
    for (std::size_t m = 0; m < count; ++m) {  // the touching ones' particle data
      const auto i = static_cast<std::size_t>(owner[m]);
      double* s = pack + m;
      s[W::radius * kBatch] = p.radius[i];
      const auto e = static_cast<std::size_t>(candidate[m]);
      s[W::eeff * kBatch] = eeff[e];
      s[W::meff * kBatch] = meff[e];
      s[W::vx * kBatch] = p.velocity[i].x;
      s[W::vy * kBatch] = p.velocity[i].y;
      s[W::vz * kBatch] = p.velocity[i].z;
      s[W::wx * kBatch] = p.angular_velocity[i].x;
      s[W::wy * kBatch] = p.angular_velocity[i].y;
      s[W::wz * kBatch] = p.angular_velocity[i].z;
    }
    max_ratio = std::max(max_ratio, evaluate_wall_pack(simd, pack, kBatch, count, coefficients));
    const double* FX = pack + W::fx * kBatch;
    const double* FY = pack + W::fy * kBatch;
    const double* FZ = pack + W::fz * kBatch;
    const double* TX = pack + W::tx * kBatch;
    const double* TY = pack + W::ty * kBatch;
    const double* TZ = pack + W::tz * kBatch;
    for (std::size_t m = 0; m < count; ++m) {
      const auto i = static_cast<std::size_t>(owner[m]);
      p.force[i] += Vec3{FX[m], FY[m], FZ[m]};
      p.torque[i] += Vec3{TX[m], TY[m], TZ[m]};
    }
    contacts += count;
    count = 0;
  };
  const auto end = static_cast<std::size_t>(offset[i1]);
  for (auto e = static_cast<std::size_t>(offset[i0]); e < end;) {
    // One flat loop over the candidates (particle after particle), kBatch at most per batch.
    const std::size_t stop = std::min(end, e + kBatch);
    for (; e < stop; ++e) {
      const std::int32_t i = owners[e];
      const PlaneWall& w = walls[candidates[e]];
      const double dist = dot(p.position[static_cast<std::size_t>(i)] - w.point, w.normal);
      double* s = pack + count;
      s[W::nx * kBatch] = w.normal.x;
      s[W::ny * kBatch] = w.normal.y;
      s[W::nz * kBatch] = w.normal.z;
      s[W::dist * kBatch] = dist;
      owner[count] = i;
      candidate[count] = static_cast<std::int32_t>(e);
      count += dist < p.radius[static_cast<std::size_t>(i)] ? 1 : 0;
    }
    flush();
  }
  return contacts;
}

}  // namespace detail
}  // namespace slmsim::dem
