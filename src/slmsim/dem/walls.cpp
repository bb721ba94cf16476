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
      put_vec3(s, kBatch, W::vx, p.velocity[i]);
      put_vec3(s, kBatch, W::wx, p.angular_velocity[i]);
    }
    max_ratio = std::max(max_ratio, evaluate_wall_pack(simd, pack, kBatch, count, coefficients));
    for (std::size_t m = 0; m < count; ++m) {
      const auto i = static_cast<std::size_t>(owner[m]);
      p.force[i] += get_vec3(pack + m, kBatch, W::fx);
      p.torque[i] += get_vec3(pack + m, kBatch, W::tx);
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
      put_vec3(s, kBatch, W::nx, w.normal);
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
