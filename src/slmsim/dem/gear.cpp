#include "slmsim/dem/gear.hpp"

#include <vector>

#include "slmsim/core/fpu.hpp"

namespace slmsim::dem {

void predict(Particles& p, double dt) {
  const std::size_t n3 = 3 * p.free_count;
  if (n3 == 0) return;
#pragma omp parallel if (n3 > 3072)
  {
    flush_subnormals_to_zero();
    predict_flat(&p.position[0].x, &p.velocity[0].x, &p.acceleration[0].x, &p.jerk[0].x, &p.snap[0].x, n3,
                 dt);
    predict_flat(&p.rotation[0].x, &p.angular_velocity[0].x, &p.angular_acceleration[0].x,
                 &p.angular_jerk[0].x, &p.angular_snap[0].x, n3, dt);
  }
}

void correct(Particles& p, double dt, const GearCoefficients& k) {
  const std::size_t n = p.free_count;
  if (n == 0) return;
  std::vector<double> inverse_mass3(3 * n), inverse_inertia3(3 * n);
  for (std::size_t i = 0; i < 3 * n; ++i) {
    inverse_mass3[i] = p.inverse_mass[i / 3];
    inverse_inertia3[i] = p.inverse_inertia[i / 3];
  }
#pragma omp parallel if (n > 1024)
  {
    flush_subnormals_to_zero();
    correct_flat(&p.position[0].x, &p.velocity[0].x, &p.acceleration[0].x, &p.jerk[0].x, &p.snap[0].x,
                 &p.force[0].x, inverse_mass3.data(), 3 * n, dt, k);
    correct_flat(&p.rotation[0].x, &p.angular_velocity[0].x, &p.angular_acceleration[0].x,
                 &p.angular_jerk[0].x, &p.angular_snap[0].x, &p.torque[0].x, inverse_inertia3.data(), 3 * n,
                 dt, k);
  }
}

}  // namespace slmsim::dem

namespace slmsim::dem {

#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void predict_flat(double* __restrict x, double* __restrict v, double* __restrict a, double* __restrict b,
                  const double* __restrict c, std::size_t n, double dt, bool wait) {
  const double h2 = dt * dt / 2.0, h3 = h2 * dt / 3.0, h4 = h3 * dt / 4.0;
  // Same expression trees as gear_predict (Vec3 operators evaluate left to right).
  const auto body = [&](std::size_t d) {
    x[d] += dt * v[d] + h2 * a[d] + h3 * b[d] + h4 * c[d];
    v[d] += dt * a[d] + h2 * b[d] + h3 * c[d];
    a[d] += dt * b[d] + h2 * c[d];
    b[d] += dt * c[d];
  };
#pragma omp for simd schedule(static) nowait
  for (std::size_t d = 0; d < n; ++d) body(d);
  if (wait) {
#pragma omp barrier
  }
}

#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void correct_flat(double* __restrict x, double* __restrict v, double* __restrict a, double* __restrict b,
                  double* __restrict c, const double* __restrict force, const double* __restrict inverse_mass3,
                  std::size_t n, double dt, const GearCoefficients& k, bool wait) {
  const double h2 = dt * dt / 2.0;
  const double k0 = k.c0 * h2, k1 = k.c1 * dt / 2.0, k2 = k.c2, k3 = 3.0 * k.c3 / dt,
               k4 = 12.0 * k.c4 / (dt * dt);
  const auto body = [&](std::size_t d) {
    const double da = force[d] * inverse_mass3[d] - a[d];
    x[d] += k0 * da;
    v[d] += k1 * da;
    a[d] += k2 * da;
    b[d] += k3 * da;
    c[d] += k4 * da;
  };
#pragma omp for simd schedule(static) nowait
  for (std::size_t d = 0; d < n; ++d) body(d);
  if (wait) {
#pragma omp barrier
  }
}

}  // namespace slmsim::dem
