#include <gtest/gtest.h>

#include <cmath>

#include "slmsim/dem/contact.hpp"

using namespace slmsim;
using namespace slmsim::dem;

TEST(HertzContact, ForceOverlapLawAndEffectiveProperties) {
  ContactParameters cp;
  cp.damping = DampingModel::none;
  cp.friction = 0.0;
  ContactModel m(cp);
  const double ri = 60e-6, rj = 70e-6, E = 211e9, nu = 0.29;
  const double compl_ = (1 - nu * nu) / E;
  for (double delta : {1e-8, 1e-7, 5e-7}) {
    PairForce f;
    ASSERT_TRUE(m.sphere_sphere({0, 0, ri + rj - delta}, {0, 0, 0}, ri, rj, {}, {}, {}, {}, 1.0, 1.0, compl_,
                                compl_, f));
    const double reff = ri * rj / (ri + rj);
    const double eeff = E / (2 * (1 - nu * nu));  // eq. 21 for equal materials
    EXPECT_NEAR(f.force.z, 4.0 / 3.0 * eeff * std::sqrt(reff) * std::pow(delta, 1.5), 1e-9 * f.force.z);
    EXPECT_NEAR(f.force.x, 0.0, 1e-20);
    EXPECT_NEAR(f.overlap, delta, 1e-18);
  }
  PairForce f;
  EXPECT_FALSE(m.sphere_sphere({0, 0, ri + rj + 1e-9}, {0, 0, 0}, ri, rj, {}, {}, {}, {}, 1, 1, compl_, compl_, f));
}

TEST(HertzContact, TangentialForceIsFrictionLimitedAndTorqueConsistent) {
  ContactParameters cp;
  cp.damping_ratio = 0.5;
  cp.friction = 0.3;
  cp.tangential_damping = 1e9;  // huge: always friction-limited
  ContactModel m(cp);
  const double r = 65e-6, compl_ = 1e-11;
  PairForce f;
  // i above j, sliding in +x.
  ASSERT_TRUE(m.sphere_sphere({0, 0, 2 * r - 1e-7}, {0, 0, 0}, r, r, {0.1, 0, 0}, {}, {}, {}, 1e8, 1e8, compl_,
                              compl_, f));
  EXPECT_NEAR(std::fabs(f.force.x), 0.3 * std::fabs(f.force.z), 1e-12 * std::fabs(f.force.z));
  EXPECT_LT(f.force.x, 0.0);  // opposes sliding
  // Torque: contact point below i's centre; force −x there gives τ_y = −l F... check τ = r × F
  const double lever = 0.5 * (2 * r - 1e-7);
  EXPECT_NEAR(f.torque_i.y, (-lever) * (-1.0) * 0.0 + (-lever) * f.force.x * (-1.0) * -1.0, 1e-20 + 1e-12 * std::fabs(f.torque_i.y));
  // Explicit cross product: r_i = (0,0,-lever), F_t = (fx,0,0): τ = (0, -lever*fx*... )
  const double fx = f.force.x;
  EXPECT_NEAR(f.torque_i.y, -lever * fx, 1e-12 * std::fabs(lever * fx));
  EXPECT_NEAR(f.torque_j.y, -lever * fx, 1e-12 * std::fabs(lever * fx));
}

TEST(HertzContact, RotationEntersRelativeVelocityUnlessDisabled) {
  ContactParameters cp;
  cp.tangential_damping = 1.0;
  cp.friction = 1e9;  // viscous branch
  const double r = 65e-6, compl_ = 1e-11;
  PairForce with, without;
  ContactModel m(cp);
  ASSERT_TRUE(m.sphere_sphere({0, 0, 2 * r - 1e-7}, {0, 0, 0}, r, r, {}, {}, {0, 100, 0}, {}, 1e8, 1e8, compl_,
                              compl_, with));
  // ω_i = +y, contact point at −z: surface velocity ω × (−l z) = −l (ω_y ŷ × ẑ) = −l ω_y x̂
  const double lever = 0.5 * (2 * r - 1e-7);
  EXPECT_NEAR(with.force.x, -1.0 * (-lever * 100.0), 1e-15);
  cp.rotation_in_relative_velocity = false;
  ContactModel m2(cp);
  ASSERT_TRUE(m2.sphere_sphere({0, 0, 2 * r - 1e-7}, {0, 0, 0}, r, r, {}, {}, {0, 100, 0}, {}, 1e8, 1e8, compl_,
                               compl_, without));
  EXPECT_EQ(without.force.x, 0.0);
}

TEST(DampingLaws, TsujiAlphaAndThesisRestitutionFit) {
  EXPECT_NEAR(tsuji_alpha(1.0), 1.2728 - 4.2783 + 11.087 - 22.348 + 27.467 - 18.022 + 4.8218, 1e-12);
  EXPECT_NEAR(thesis_damping_restitution(0.1), 0.70735, 1e-5);
  EXPECT_NEAR(thesis_damping_restitution(0.7), 0.02345, 1e-5);
}
