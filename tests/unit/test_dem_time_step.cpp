// dem::stable_time_step: the Hertz contact time of the smallest pair at the free-fall speed, divided
// by the steps per contact, checked against an independent integration of the Hertz collision.
#include <gtest/gtest.h>

#include <cmath>

#include "slmsim/core/constants.hpp"
#include "slmsim/dem/time_step.hpp"
#include "slmsim/material/material.hpp"

using namespace slmsim;

namespace {

/// Duration of an undamped Hertz collision m x'' = −(4/3) E* √R* x^{3/2}, x(0) = 0, x'(0) = v,
/// by classical Runge–Kutta with n steps per estimated contact time (x > 0 until it ends).
double integrated_contact_time(double m, double R, double E, double v) {
  const double k = 4.0 / 3.0 * E * std::sqrt(R);
  auto acc = [&](double x) { return x > 0.0 ? -k * std::pow(x, 1.5) / m : 0.0; };
  const double guess = 3.0 * std::pow(m * m / (R * E * E * v), 0.2);
  const double h = guess / 200000.0;
  double x = 0.0, u = v, t = 0.0;
  for (;;) {
    const double k1x = u, k1u = acc(x);
    const double k2x = u + 0.5 * h * k1u, k2u = acc(x + 0.5 * h * k1x);
    const double k3x = u + 0.5 * h * k2u, k3u = acc(x + 0.5 * h * k2x);
    const double k4x = u + h * k3u, k4u = acc(x + h * k3x);
    const double xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
    const double un = u + h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
    if (t > 0.0 && xn <= 0.0) return t + h * x / (x - xn);  // linear interpolation of the exit
    x = xn;
    u = un;
    t += h;
  }
}

}  // namespace

TEST(DemTimeStep, IsTheIntegratedHertzContactTimeOverTheStepsPerContact) {
  const material::Material iron = material::preset("iron");
  const double r = 10e-6, height = 2e-3, g = 9.81;
  for (double scale : {1.0, 1e-3}) {
    for (double steps : {20.0, 50.0}) {
      const double dt = dem::stable_time_step(iron, scale, r, height, g, steps);
      const double E = iron.youngs_modulus(iron.reference_temperature) * scale;
      const double nu = iron.poisson_ratio;
      const double m = iron.density(iron.reference_temperature) * 4.0 / 3.0 * constants::pi * r * r * r;
      const double v = std::sqrt(2.0 * g * height);  // 0.198 m/s > the 0.05 m/s floor
      const double tc = integrated_contact_time(0.5 * m, 0.5 * r, E / (2.0 * (1.0 - nu * nu)), v);
      EXPECT_NEAR(dt * steps / tc, 1.0, 2e-4) << "scale " << scale << ", steps " << steps;
    }
  }
}

TEST(DemTimeStep, ImpactSpeedHasAFloorForShallowContainers) {
  const material::Material iron = material::preset("iron");
  // Below h = 0.05²/(2g) = 0.127 mm the free-fall speed is under 0.05 m/s: the floor holds the step.
  const double a = dem::stable_time_step(iron, 1.0, 10e-6, 1e-5, 9.81, 50.0);
  const double b = dem::stable_time_step(iron, 1.0, 10e-6, 1e-4, 9.81, 50.0);
  EXPECT_EQ(a, b);
  const double c = dem::stable_time_step(iron, 1.0, 10e-6, 1e-2, 9.81, 50.0);
  EXPECT_LT(c, a);  // faster impacts, shorter contacts
}
