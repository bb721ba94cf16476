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
  EXPECT_FALSE(
      m.sphere_sphere({0, 0, ri + rj + 1e-9}, {0, 0, 0}, ri, rj, {}, {}, {}, {}, 1, 1, compl_, compl_, f));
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
  ASSERT_TRUE(m.sphere_sphere({0, 0, 2 * r - 1e-7}, {0, 0, 0}, r, r, {0.1, 0, 0}, {}, {}, {}, 1e8, 1e8,
                              compl_, compl_, f));
  EXPECT_NEAR(std::fabs(f.force.x), 0.3 * std::fabs(f.force.z), 1e-12 * std::fabs(f.force.z));
  EXPECT_LT(f.force.x, 0.0);  // opposes sliding
  // Torque: contact point below i's centre; force −x there gives τ_y = −l F... check τ = r × F
  const double lever = 0.5 * (2 * r - 1e-7);
  EXPECT_NEAR(f.torque_i.y, (-lever) * (-1.0) * 0.0 + (-lever) * f.force.x * (-1.0) * -1.0,
              1e-20 + 1e-12 * std::fabs(f.torque_i.y));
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
  ASSERT_TRUE(m.sphere_sphere({0, 0, 2 * r - 1e-7}, {0, 0, 0}, r, r, {}, {}, {0, 100, 0}, {}, 1e8, 1e8,
                              compl_, compl_, with));
  // ω_i = +y, contact point at −z: surface velocity ω × (−l z) = −l (ω_y ŷ × ẑ) = −l ω_y x̂
  const double lever = 0.5 * (2 * r - 1e-7);
  EXPECT_NEAR(with.force.x, -1.0 * (-lever * 100.0), 1e-15);
  cp.rotation_in_relative_velocity = false;
  ContactModel m2(cp);
  ASSERT_TRUE(m2.sphere_sphere({0, 0, 2 * r - 1e-7}, {0, 0, 0}, r, r, {}, {}, {0, 100, 0}, {}, 1e8, 1e8,
                               compl_, compl_, without));
  EXPECT_EQ(without.force.x, 0.0);
}

TEST(DampingLaws, TsujiAlphaAndThesisRestitutionFit) {
  EXPECT_NEAR(tsuji_alpha(1.0), 1.2728 - 4.2783 + 11.087 - 22.348 + 27.467 - 18.022 + 4.8218, 1e-12);
  EXPECT_NEAR(thesis_damping_restitution(0.1), 0.70735, 1e-5);
  EXPECT_NEAR(thesis_damping_restitution(0.7), 0.02345, 1e-5);
}

#include "slmsim/core/rng.hpp"
#include "slmsim/dem/contact_kernel.hpp"

TEST(ContactKernel, BatchedKernelIsBitIdenticalToScalarLaw) {
  // The vectorised batch (dem::evaluate_contact_pack, used by System) and the scalar
  // ContactModel::sphere_sphere must agree bit for bit, for every damping law and option.
  using P = ContactPack;
  for (int variant = 0; variant < 4; ++variant) {
    ContactParameters cp;
    cp.damping =
        variant == 1 ? DampingModel::tsuji : (variant == 2 ? DampingModel::none : DampingModel::thesis);
    cp.clip_attractive = variant == 3;
    cp.rotation_in_relative_velocity = variant != 2;
    if (variant == 1) cp.tangential_damping = 2e-3;
    const ContactModel model(cp);
    const std::size_t n = 257;
    std::vector<double> pack(static_cast<std::size_t>(P::field_count) * n);
    std::vector<PairForce> expected(n);
    RandomStream rng(42, RngPurpose::misc, static_cast<std::uint64_t>(variant));
    for (std::size_t m = 0; m < n; ++m) {
      const double ri = rng.uniform(60e-6, 70e-6), rj = rng.uniform(60e-6, 70e-6);
      const Vec3 dir = normalized(Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
      const Vec3 xi{1e-4, 2e-4, 3e-4}, xj = xi - (ri + rj) * (1.0 - rng.uniform(1e-6, 1e-3)) * dir;
      const Vec3 vi{rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)};
      const Vec3 vj{rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)};
      const Vec3 wi{rng.uniform(-1e3, 1e3), rng.uniform(-1e3, 1e3), rng.uniform(-1e3, 1e3)};
      const Vec3 wj = m % 7 == 0 ? Vec3{} : Vec3{rng.uniform(-1e3, 1e3), 0.0, rng.uniform(-1e3, 1e3)};
      const double inv_mi = 1.0 / (7874 * 4.19 * ri * ri * ri), inv_mj = 1.0 / (7874 * 4.19 * rj * rj * rj);
      const double ci = 4.3e-12, cj = 4.3e-12;
      ASSERT_TRUE(model.sphere_sphere(xi, xj, ri, rj, vi, vj, wi, wj, inv_mi, inv_mj, ci, cj, expected[m]));
      const auto c = ContactModel::pair_constants(ri, rj, inv_mi, inv_mj, ci, cj);
      const Vec3 d = xi - xj, dv = vi - vj;
      const double in[P::input_count] = {d.x,
                                         d.y,
                                         d.z,
                                         dv.x,
                                         dv.y,
                                         dv.z,
                                         wi.x,
                                         wi.y,
                                         wi.z,
                                         wj.x,
                                         wj.y,
                                         wj.z,
                                         c.radius_sum,
                                         c.reff,
                                         c.eeff,
                                         c.meff,
                                         c.radius_sq_diff,
                                         c.inv_min_radius};
      for (int f = 0; f < P::input_count; ++f) pack[static_cast<std::size_t>(f) * n + m] = in[f];
    }
    evaluate_contact_pack(pack.data(), n, n, model.coefficients());
    for (std::size_t m = 0; m < n; ++m) {
      const auto out = [&](int f) { return pack[static_cast<std::size_t>(f) * n + m]; };
      const PairForce& e = expected[m];
      EXPECT_EQ(out(P::fx), e.force.x) << variant << " " << m;
      EXPECT_EQ(out(P::fy), e.force.y);
      EXPECT_EQ(out(P::fz), e.force.z);
      EXPECT_EQ(out(P::tix), e.torque_i.x);
      EXPECT_EQ(out(P::tiy), e.torque_i.y);
      EXPECT_EQ(out(P::tiz), e.torque_i.z);
      EXPECT_EQ(out(P::tjx), e.torque_j.x);
      EXPECT_EQ(out(P::tjy), e.torque_j.y);
      EXPECT_EQ(out(P::tjz), e.torque_j.z);
    }
  }
}
