// Beam profile normalisation (thesis eq. 9), power schedules and the beam state.
#include <gtest/gtest.h>

#include <cmath>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/laser/beam.hpp"

using namespace slmsim;
using namespace slmsim::laser;

namespace {
// ∫_0^R f(r) 2π r dr with composite Simpson.
template <class F>
double disc_integral(F f, double R, int n = 2000) {
  const double h = R / n;
  double s = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double r = i * h;
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    s += w * f(r) * 2.0 * constants::pi * r;
  }
  return s * h / 3.0;
}
}  // namespace

TEST(LaserBeam, GaussianRadialDensityIntegratesToOne) {
  for (double R : {1e-5, 5e-5, 1e-3}) {
    const double I = disc_integral([&](double r) { return gaussian_radial_density(r, R); }, R);
    EXPECT_NEAR(I, 1.0, 1e-10) << "R = " << R;
  }
  EXPECT_EQ(gaussian_radial_density(1.0001, 1.0), 0.0);  // truncated at R
  // Peak value 2/(πR²(1−e^{-2})).
  EXPECT_NEAR(gaussian_radial_density(0.0, 1.0), 2.0 / (constants::pi * (1.0 - std::exp(-2.0))), 1e-15);
}

TEST(LaserBeam, TopHatDensityIntegratesToOne) {
  const double I = disc_integral([&](double r) { return top_hat_radial_density(r, 2e-5); }, 2e-5);
  EXPECT_NEAR(I, 1.0, 1e-10);
}

TEST(LaserBeam, ConstantPower) {
  const auto p = PowerSchedule::constant(200.0);
  EXPECT_EQ(p.power(-1.0), 200.0);
  EXPECT_EQ(p.power(5.0), 200.0);
  EXPECT_DOUBLE_EQ(p.energy(1.0, 1.5), 100.0);
  EXPECT_EQ(p.energy(1.0, 0.5), 0.0);
  EXPECT_THROW(PowerSchedule::constant(-1.0), Error);
}

TEST(LaserBeam, PulsePower) {
  const auto p = PowerSchedule::pulse(100.0, 2e-3, 1e-3);
  EXPECT_EQ(p.power(0.5e-3), 0.0);
  EXPECT_EQ(p.power(1e-3), 100.0);
  EXPECT_EQ(p.power(2.9e-3), 100.0);
  EXPECT_EQ(p.power(3e-3), 0.0);  // [start, start + duration)
  EXPECT_NEAR(p.energy(0.0, 10.0), 0.2, 1e-15);
  EXPECT_NEAR(p.energy(2e-3, 10.0), 0.1, 1e-15);
  EXPECT_NEAR(p.energy(1.5e-3, 2.5e-3), 0.1, 1e-15);
  EXPECT_THROW(PowerSchedule::pulse(100.0, 0.0), Error);
}

TEST(LaserBeam, PowerTableIsPiecewiseLinearAndIntegratesExactly) {
  const auto p = PowerSchedule::table({0.0, 1.0, 3.0}, {0.0, 10.0, 30.0});
  EXPECT_DOUBLE_EQ(p.power(0.5), 5.0);
  EXPECT_DOUBLE_EQ(p.power(2.0), 20.0);
  EXPECT_DOUBLE_EQ(p.power(3.0), 30.0);
  EXPECT_EQ(p.power(3.5), 0.0);
  EXPECT_EQ(p.power(-0.1), 0.0);
  EXPECT_DOUBLE_EQ(p.energy(0.0, 3.0), 5.0 + 40.0);
  EXPECT_DOUBLE_EQ(p.energy(0.5, 2.0), 0.5 * (5 + 10) * 0.5 + 0.5 * (10 + 20) * 1.0);
  EXPECT_EQ(p.peak_power(), 30.0);
  // Integral by fine midpoint sum agrees.
  double e = 0.0;
  const int n = 30000;
  for (int i = 0; i < n; ++i) e += p.power((i + 0.5) * 4.0 / n) * 4.0 / n;
  EXPECT_NEAR(e, p.energy(-1.0, 5.0), 1e-3);
  EXPECT_THROW(PowerSchedule::table({0.0, 0.0}, {1.0, 1.0}), Error);
  EXPECT_THROW(PowerSchedule::table({0.0}, {1.0}), Error);
  EXPECT_THROW(PowerSchedule::table({0.0, 1.0}, {1.0, -1.0}), Error);
}

TEST(LaserBeam, StateFollowsPathAndPowerSource) {
  Beam beam;
  beam.power = PowerSchedule::constant(50.0);
  beam.radius = 5e-5;
  beam.direction = {0, 0, -2};
  beam.path = straight_tracks({0, 0, 1e-3}, {1, 0, 0}, 1e-3, 0.5, 80.0);
  beam.validate();
  EXPECT_DOUBLE_EQ(beam.direction.z, -1.0);
  const BeamState s = beam.state(1e-3);
  EXPECT_NEAR(s.focal_point.x, 0.5e-3, 1e-15);
  EXPECT_EQ(s.power, 50.0);  // schedule
  beam.power_source = PowerSource::scan_path;
  EXPECT_EQ(beam.state(1e-3).power, 80.0);
  EXPECT_NEAR(beam.energy(0.0, 10.0), 80.0 * 2e-3, 1e-15);
  Beam bad;
  bad.radius = 0.0;
  EXPECT_THROW(bad.validate(), Error);
  Beam nopath;
  nopath.radius = 1.0;
  nopath.power_source = PowerSource::scan_path;
  EXPECT_THROW(nopath.validate(), Error);
}

TEST(LaserBeam, OrthonormalBasis) {
  for (Vec3 d : {Vec3{0, 0, -1}, Vec3{1, 0, 0}, normalized(Vec3{0.3, -0.4, 0.8})}) {
    Vec3 e1, e2;
    orthonormal_basis(d, e1, e2);
    EXPECT_NEAR(norm(e1), 1.0, 1e-15);
    EXPECT_NEAR(norm(e2), 1.0, 1e-15);
    EXPECT_NEAR(dot(e1, d), 0.0, 1e-15);
    EXPECT_NEAR(dot(e2, d), 0.0, 1e-15);
    EXPECT_NEAR(norm(cross(e1, e2) - d), 0.0, 1e-15);
  }
}
