#include "slmsim/dem/gear.hpp"

#include "slmsim/core/fpu.hpp"

namespace slmsim::dem {

void predict(Particles& p, double dt) {
  const std::size_t n = p.free_count;
#pragma omp parallel
  {
    flush_subnormals_to_zero();
#pragma omp for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    gear_predict(p.position[i], p.velocity[i], p.acceleration[i], p.jerk[i], p.snap[i], dt);
    gear_predict(p.rotation[i], p.angular_velocity[i], p.angular_acceleration[i], p.angular_jerk[i],
                 p.angular_snap[i], dt);
  }
  }
}

void correct(Particles& p, double dt, const GearCoefficients& k) {
  const std::size_t n = p.free_count;
#pragma omp parallel
  {
    flush_subnormals_to_zero();
#pragma omp for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    gear_correct(p.position[i], p.velocity[i], p.acceleration[i], p.jerk[i], p.snap[i],
                 p.force[i] * p.inverse_mass[i], dt, k);
    gear_correct(p.rotation[i], p.angular_velocity[i], p.angular_acceleration[i], p.angular_jerk[i],
                 p.angular_snap[i], p.torque[i] * p.inverse_inertia[i], dt, k);
  }
  }
}

}  // namespace slmsim::dem
