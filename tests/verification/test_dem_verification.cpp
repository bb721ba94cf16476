// DEM verification against analytical solutions (docs/reference.md §3.1–3.4).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "slmsim/core/constants.hpp"
#include "slmsim/dem/contact.hpp"
#include "slmsim/dem/gear.hpp"
#include "slmsim/dem/system.hpp"

using namespace slmsim;
using namespace slmsim::dem;

namespace {

// Damped oscillator ẍ = −ω²x − 2ζωẋ integrated with the Gear scheme; exact solution for x(0)=1, v(0)=0.
double oscillator_error(double zeta, double dt, double t_end) {
  const double w = 2 * constants::pi;
  const auto accel = [&](double x, double v) { return -w * w * x - 2 * zeta * w * v; };
  // Exact solution and its derivatives (underdamped).
  const double wd = w * std::sqrt(1 - zeta * zeta);
  const auto exact = [&](double t, int k) {
    // x(t) = e^{-ζωt}(cos wd t + (ζω/wd) sin wd t); derivatives via complex exponent
    // x = Re(A e^{st}), s = −ζω + i wd, A = 1 − i ζω/wd
    const double sr = -zeta * w, si = wd;
    double ar = 1.0, ai = -zeta * w / wd;
    // multiply A by s^k
    for (int m = 0; m < k; ++m) {
      const double nr = ar * sr - ai * si, ni = ar * si + ai * sr;
      ar = nr;
      ai = ni;
    }
    const double e = std::exp(sr * t);
    return e * (ar * std::cos(si * t) - ai * std::sin(si * t));
  };
  Vec3 x{exact(0, 0), 0, 0}, v{exact(0, 1), 0, 0}, a{exact(0, 2), 0, 0}, b{exact(0, 3), 0, 0},
      c{exact(0, 4), 0, 0};
  const long long steps = std::llround(t_end / dt);
  const auto k = GearCoefficients::velocity_dependent();
  for (long long s = 0; s < steps; ++s) {
    gear_predict(x, v, a, b, c, dt);
    const Vec3 anew{accel(x.x, v.x), 0, 0};
    gear_correct(x, v, a, b, c, anew, dt, k);
  }
  return std::fabs(x.x - exact(steps * dt, 0));
}

}  // namespace

TEST(GearVerification, UndampedOscillatorConvergesWithFifthOrder) {
  // With consistently initialised higher derivatives the global error falls as Δt^5
  // for the undamped oscillator (docs/reference.md §3.1).
  const double T = 5.0;
  const double e1 = oscillator_error(0.0, 1.0 / 200, T);
  const double e2 = oscillator_error(0.0, 1.0 / 400, T);
  const double e3 = oscillator_error(0.0, 1.0 / 800, T);
  const double p1 = std::log2(e1 / e2), p2 = std::log2(e2 / e3);
  EXPECT_NEAR(p1, 5.0, 0.3);
  EXPECT_NEAR(p2, 5.0, 0.3);
}

TEST(GearVerification, DampedOscillatorConvergesWithFourthOrder) {
  const double T = 5.0;
  for (double zeta : {0.1, 0.5}) {
    const double e1 = oscillator_error(zeta, 1.0 / 200, T);
    const double e2 = oscillator_error(zeta, 1.0 / 400, T);
    const double e3 = oscillator_error(zeta, 1.0 / 800, T);
    EXPECT_NEAR(std::log2(e2 / e3), 4.0, 0.35)
        << "zeta " << zeta << " errors " << e1 << " " << e2 << " " << e3;
  }
}

namespace {

struct CollisionResult {
  double restitution;
  double contact_time;
  double max_overlap;
};

// Head-on collision of two equal free spheres (no gravity) through the full System.
CollisionResult collide(const ContactParameters& cp, double v0, double steps_per_contact = 2000) {
  const double r = 65e-6, rho = 7874, E = 211e9, nu = 0.29;
  Particles p;
  p.add({0, 0, 0}, r, rho, E, nu, 0, false);
  p.add({2 * r + 1e-9, 0, 0}, r, rho, E, nu, 0, false);
  p.velocity[0] = {0.5 * v0, 0, 0};
  p.velocity[1] = {-0.5 * v0, 0, 0};
  const double m = p.mass[0];
  const double meff = m / 2, reff = r / 2, eeff = E / (2 * (1 - nu * nu));
  const double tc = hertz_contact_time(meff, reff, eeff, v0);
  const double dt = tc / steps_per_contact;
  System s(std::move(p), ContactModel(cp), {}, 0.0, {0, 0, 0}, dt, 1e-6);
  bool touched = false;
  double t_in = 0, t_out = 0, max_overlap = 0;
  for (long long k = 0; k < 100 * static_cast<long long>(steps_per_contact); ++k) {
    s.step();
    const auto& q = s.particles();
    const double overlap = 2 * r - (q.position[1].x - q.position[0].x);
    if (overlap > 0 && !touched) {
      touched = true;
      t_in = s.time();
    }
    if (touched) max_overlap = std::max(max_overlap, overlap);
    if (touched && overlap <= 0) {
      t_out = s.time();
      break;
    }
  }
  const auto& q = s.particles();
  const double v_after = q.velocity[1].x - q.velocity[0].x;
  return {v_after / v0, t_out - t_in, max_overlap};
}

}  // namespace

TEST(HertzVerification, UndampedCollisionRestitutionContactTimeMaxOverlap) {
  ContactParameters cp;
  cp.damping = DampingModel::none;
  cp.friction = 0.0;
  const double v0 = 0.2;
  const auto res = collide(cp, v0);
  const double r = 65e-6, rho = 7874, E = 211e9, nu = 0.29;
  const double m = rho * 4.0 / 3.0 * constants::pi * r * r * r;
  const double meff = m / 2, reff = r / 2, eeff = E / (2 * (1 - nu * nu));
  EXPECT_NEAR(res.restitution, 1.0, 1e-3);
  EXPECT_NEAR(res.contact_time / hertz_contact_time(meff, reff, eeff, v0), 1.0, 1e-3);
  EXPECT_NEAR(res.max_overlap / hertz_max_overlap(meff, reff, eeff, v0), 1.0, 1e-3);
}

TEST(HertzVerification, DampedRestitutionMatchesTableAndIsVelocityIndependent) {
  // docs/reference.md §3.3 (a): e(ζ) for the thesis damping, no clipping of attractive force.
  const std::vector<std::pair<double, double>> table = {
      {0.05, 0.84170}, {0.1, 0.70735}, {0.3, 0.33516}, {0.5, 0.12788}, {0.7, 0.02345}};
  for (const auto& [zeta, e] : table) {
    ContactParameters cp;
    cp.damping = DampingModel::thesis;
    cp.damping_ratio = zeta;
    cp.friction = 0.0;
    for (double v0 : {0.01, 0.1, 1.0}) {
      const auto res = collide(cp, v0);
      EXPECT_NEAR(res.restitution, e, 1e-3) << "zeta " << zeta << " v0 " << v0;
    }
  }
}

TEST(HertzVerification, TsujiDampingHitsTargetRestitution) {
  for (double e : {0.9, 0.7, 0.5}) {
    ContactParameters cp;
    cp.damping = DampingModel::tsuji;
    cp.restitution = e;
    cp.friction = 0.0;
    EXPECT_NEAR(collide(cp, 0.1).restitution, e, 1e-3) << "target " << e;
  }
}

TEST(TangentialVerification, SlidingSphereReachesRollingAtAnalyticalTime) {
  // A sphere sliding on a plane with v0 and ω0 = 0 starts rolling at t* = 2v0/(7μg), v* = 5v0/7.
  const double r = 65e-6, rho = 7874, E = 211e9, nu = 0.29, mu = 0.3, g = 9.81, v0 = 0.05;
  Particles p;
  p.add({0, 0, r}, r, rho, E, nu, 0, false);
  const double m = p.mass[0];
  const double compl_ = (1 - nu * nu) / E;
  // Start at static equilibrium overlap so the normal force is m g from the first step.
  const double delta0 = std::pow(m * g / (4.0 / 3.0 * (1.0 / (2 * compl_)) * std::sqrt(r)), 2.0 / 3.0);
  p.position[0].z = r - delta0;
  p.velocity[0] = {v0, 0, 0};
  ContactParameters cp;
  cp.damping_ratio = 0.7;
  cp.friction = mu;
  cp.tangential_damping = 50.0;  // large: Coulomb limit
  System s(std::move(p), ContactModel(cp), {{{0, 0, 0}, {0, 0, 1}}}, compl_, {0, 0, -g}, 2e-8, 1e-6);
  s.initialise_accelerations();
  const double t_star = 2 * v0 / (7 * mu * g);
  double t_roll = -1;
  while (s.time() < 2 * t_star) {
    s.step();
    const auto& q = s.particles();
    const double slip = q.velocity[0].x - r * q.angular_velocity[0].y;
    if (t_roll < 0 && std::fabs(slip) < 1e-4 * v0) t_roll = s.time();
  }
  ASSERT_GT(t_roll, 0);
  EXPECT_NEAR(t_roll / t_star, 1.0, 0.01);
  EXPECT_NEAR(s.particles().velocity[0].x / (5.0 / 7.0 * v0), 1.0, 2e-3);
}
