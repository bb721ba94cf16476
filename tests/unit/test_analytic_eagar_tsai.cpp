// The Eagar–Tsai evaluation (analytic/eagar_tsai.hpp) against its closed-form limits.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "slmsim/analytic/eagar_tsai.hpp"

using namespace slmsim::analytic;

namespace {
// 316L-like constants: k = 20 W/(m K), ρc = 8000 × 500 J/(m³ K).
EagarTsaiParameters base() {
  EagarTsaiParameters p;
  p.power = 100.0;
  p.speed = 0.8;
  p.sigma = 25e-6;
  p.conductivity = 20.0;
  p.diffusivity = 20.0 / (8000.0 * 500.0);
  p.ambient = 300.0;
  return p;
}
}  // namespace

TEST(EagarTsai, PointSourceIsRosenthal) {
  EagarTsaiParameters p = base();
  p.sigma = 0.0;
  // Ahead of, beside, below and far behind the source (ξ from −400 to +30 µm).
  const double pts[][3] = {{30e-6, 0, 5e-6},   {0, 20e-6, 0},         {-50e-6, 10e-6, 20e-6},
                           {-400e-6, 0, 1e-6}, {-120e-6, 60e-6, 0.0}, {5e-6, 5e-6, 5e-6}};
  for (const auto& x : pts) {
    QuadratureResult q;
    const double t = eagar_tsai_temperature(p, x[0], x[1], x[2], 1e-11, &q);
    const double r = rosenthal_temperature(p, x[0], x[1], x[2]);
    EXPECT_TRUE(q.converged);
    EXPECT_NEAR((t - p.ambient) / (r - p.ambient), 1.0, 1e-9) << x[0] << " " << x[1] << " " << x[2];
    EXPECT_LE(q.error, 1e-10 * (t - p.ambient));
  }
}

TEST(EagarTsai, SmallSpotConvergesToRosenthalAsSigmaSquared) {
  // At R = 80 µm the Gaussian's correction is O(σ²/R²): halving σ quarters the deviation.
  EagarTsaiParameters p = base();
  const double x = -60e-6, y = 40e-6, z = 30e-6;
  const double r = rosenthal_temperature(p, x, y, z) - p.ambient;
  double previous = 0.0;
  for (double s : {4e-6, 2e-6, 1e-6}) {
    p.sigma = s;
    const double dev = std::abs(eagar_tsai_temperature(p, x, y, z) - p.ambient - r) / r;
    EXPECT_LT(dev, 6e8 * s * s);  // 5.5e8 σ² measured (σ in m)
    if (previous > 0.0) {
      EXPECT_NEAR(previous / dev, 4.0, 0.2);
    }
    previous = dev;
  }
}

TEST(EagarTsai, StationaryLimitOnTheAxis) {
  EagarTsaiParameters p = base();
  p.speed = 0.0;
  for (double z : {0.0, 5e-6, 25e-6, 60e-6, 120e-6}) {
    QuadratureResult q;
    const double t = eagar_tsai_temperature(p, 0.0, 0.0, z, 1e-11, &q);
    const double ref = stationary_gaussian_axis_temperature(p, z);
    EXPECT_TRUE(q.converged);
    EXPECT_NEAR((t - p.ambient) / (ref - p.ambient), 1.0, 1e-9) << z;
  }
  // Centre: ΔT = P/(2√(2π) k σ).
  EXPECT_NEAR(stationary_gaussian_axis_temperature(p, 0.0) - p.ambient,
              p.power / (2.0 * std::sqrt(2.0 * std::numbers::pi) * p.conductivity * p.sigma), 1e-9);
}

TEST(EagarTsai, SymmetryLinearityAndMonotonicity) {
  const EagarTsaiParameters p = base();
  // Symmetric in y; linear in P; decreasing with depth below the peak; ahead colder than behind.
  EXPECT_NEAR(eagar_tsai_temperature(p, -20e-6, 15e-6, 10e-6),
              eagar_tsai_temperature(p, -20e-6, -15e-6, 10e-6), 1e-9);
  EagarTsaiParameters p2 = p;
  p2.power *= 2.0;
  EXPECT_NEAR(eagar_tsai_temperature(p2, -20e-6, 15e-6, 10e-6) - 300.0,
              2.0 * (eagar_tsai_temperature(p, -20e-6, 15e-6, 10e-6) - 300.0), 1e-8);
  double last = 1e30;
  for (double z = 0.0; z < 100e-6; z += 10e-6) {
    const double t = eagar_tsai_temperature(p, -10e-6, 0.0, z);
    EXPECT_LT(t, last);
    last = t;
  }
  EXPECT_GT(eagar_tsai_temperature(p, -60e-6, 0, 0), eagar_tsai_temperature(p, 60e-6, 0, 0));
  // A finite duration gives less heat, and converges to the steady state as it grows.
  EagarTsaiParameters d = p;
  d.duration = 1e-4;
  const double steady = eagar_tsai_temperature(p, -40e-6, 10e-6, 5e-6);
  const double t1 = eagar_tsai_temperature(d, -40e-6, 10e-6, 5e-6);
  d.duration = 1e-2;
  const double t2 = eagar_tsai_temperature(d, -40e-6, 10e-6, 5e-6);
  EXPECT_LT(t1, t2);
  EXPECT_LE(t2, steady);
  EXPECT_NEAR(t2, steady, 1e-3 * (steady - 300.0));
}

TEST(EagarTsai, MeltPoolIsConsistentWithTheField) {
  const EagarTsaiParameters p = base();
  const double tm = 1700.0;
  const MeltPool pool = eagar_tsai_melt_pool(p, tm);
  ASSERT_TRUE(pool.melted);
  const PoolExtent& m = pool.extent;
  // The ends, the widest and the deepest points lie on the isotherm; just beyond them it is solid.
  EXPECT_NEAR(eagar_tsai_temperature(p, m.front, 0, 0), tm, 1e-3);
  EXPECT_NEAR(eagar_tsai_temperature(p, m.rear, 0, 0), tm, 1e-3);
  EXPECT_NEAR(eagar_tsai_temperature(p, m.width_at, 0.5 * m.width, 0), tm, 1e-3);
  EXPECT_NEAR(eagar_tsai_temperature(p, m.depth_at, 0, m.depth), tm, 1e-3);
  for (double dx : {-3e-6, 3e-6}) {
    EXPECT_LT(eagar_tsai_temperature(p, m.width_at + dx, 0.5 * m.width, 0), tm);
    EXPECT_LT(eagar_tsai_temperature(p, m.depth_at + dx, 0, m.depth), tm);
  }
  EXPECT_GT(m.front, 0.0);
  EXPECT_LT(m.rear, pool.peak_at);
  EXPECT_GT(m.length, m.width);  // a moving pool is elongated
  // Stationary source: a round pool, width = length, centred.
  EagarTsaiParameters s = p;
  s.speed = 0.0;
  s.power = 15.0;
  const MeltPool round = eagar_tsai_melt_pool(s, tm);
  ASSERT_TRUE(round.melted);
  const PoolExtent& r = round.extent;
  EXPECT_NEAR(r.width, r.length, 1e-9);
  EXPECT_NEAR(r.front, -r.rear, 1e-9);
  // Depth on the axis: the root of the closed form.
  EXPECT_NEAR(stationary_gaussian_axis_temperature(s, r.depth), tm, 1e-3);
  // Too little power: no pool.
  EagarTsaiParameters cold = p;
  cold.power = 1.0;
  EXPECT_FALSE(eagar_tsai_melt_pool(cold, tm).melted);
}
