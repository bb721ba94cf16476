// The scalar contact path of System for a law with history or range (contact_law_history.hpp):
// the packed AVX2 kernels carry no history, so such a law is evaluated contact after contact here,
// on both SIMD variants alike (docs/dem_contact.md, "Fast path").
#include <algorithm>

#include "slmsim/dem/pair_pipeline.hpp"

namespace slmsim::dem::detail {

void process_pair_chunk_history(const ContactModel& model, const PairChunk& chunk, const std::int32_t* pair,
                                const double* range, double dt, law::PairHistory* history, bool commit,
                                std::size_t& contacts, double& max_ratio) {
  const auto& [first, second, constants, begin, end, x, v, w, lo, window, nfree, acc] = chunk;
  for (std::size_t q = begin; q < end; ++q) {
    const auto i = static_cast<std::size_t>(first[q]), j = static_cast<std::size_t>(second[q]);
    const ContactModel::PairConstants& c = constants[q];
    law::PairHistory& slot = history[pair[q]];
    law::PairHistory trial = slot;
    PairForce f;
    const bool touching = model.sphere_sphere(c, range[q], x[i], x[j], v[i], v[j], w[i], w[j], dt, trial, f);
    if (commit) slot = trial;
    if (!touching) continue;
    double* ai = acc + 6 * (i - lo);
    double* aj = acc + 6 * (j < nfree ? j - lo : window);
    add_to(ai, f.force);
    add_to(aj, -f.force);
    add_to(ai + 3, f.torque_i);
    add_to(aj + 3, f.torque_j);
    ++contacts;
    max_ratio = std::max(max_ratio, f.overlap * c.inv_min_radius);
  }
}

std::size_t add_wall_forces_history(const ContactModel& model, const std::int32_t* offset,
                                    const std::int32_t* candidates, const double* range,
                                    const PlaneWall* walls, std::size_t wall_count, double wall_compliance,
                                    std::size_t i0, std::size_t i1, Particles& p, double dt,
                                    law::PairHistory* history, bool commit, double& max_ratio) {
  std::size_t contacts = 0;
  for (std::size_t i = i0; i < i1; ++i)
    for (auto e = static_cast<std::size_t>(offset[i]); e < static_cast<std::size_t>(offset[i + 1]); ++e) {
      const auto k = static_cast<std::size_t>(candidates[e]);
      const PlaneWall& wall = walls[k];
      law::PairHistory& slot = history[i * wall_count + k];
      law::PairHistory trial = slot;
      PairForce f;
      const bool touching = model.sphere_plane(range[e], p.position[i], p.radius[i], p.velocity[i],
                                               p.angular_velocity[i], p.inverse_mass[i], p.compliance[i],
                                               wall_compliance, wall.point, wall.normal, dt, trial, f);
      if (commit) slot = trial;
      if (!touching) continue;
      p.force[i] += f.force;
      p.torque[i] += f.torque_i;
      ++contacts;
      max_ratio = std::max(max_ratio, f.overlap / p.radius[i]);
    }
  return contacts;
}

}  // namespace slmsim::dem::detail
