#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>

#include "slmsim/dem/contact.hpp"
#include "slmsim/dem/contact_keys.hpp"
#include "slmsim/io/read_dem.hpp"
#include "slmsim/io/suggest.hpp"
#include "slmsim/io/toml_reader.hpp"
#include "slmsim/source_dir.hpp"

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
    evaluate_contact_pack(best_simd_variant(), pack.data(), n, n, model.coefficients());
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

// The [contact] keys are declared once (dem/contact_keys.hpp): docs/scenarios.md's [contact] rows
// name exactly those keys, each with the declared default and line.
TEST(ContactKeys, DocsTableIsTheDeclaration) {
  std::ifstream in(std::string(SLMSIM_SOURCE_DIR) + "/docs/scenarios.md");
  ASSERT_TRUE(in);
  const std::regex row(R"(^\| `contact\.(\w+)` \| (.*?) \| (.*) \|$)");
  std::map<std::string, std::pair<std::string, std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_match(line, m, row)) {
      EXPECT_EQ(rows.count(m[1]), 0u) << "two rows for contact." << m[1];
      rows[m[1]] = {m[2], m[3]};
    }
  }
  std::set<std::string> declared;
  for (const ContactKey& k : contact_keys()) {
    declared.insert(k.key);
    ASSERT_EQ(rows.count(k.key), 1u) << "docs/scenarios.md has no row for contact." << k.key;
    EXPECT_EQ(rows[k.key].first, k.docs_default) << "the default of contact." << k.key;
    EXPECT_EQ(rows[k.key].second, k.docs) << "the line of contact." << k.key;
  }
  for (const auto& [key, cells] : rows)
    EXPECT_EQ(declared.count(key), 1u) << "contact." << key << " is not declared";
}

namespace {
// read_contact on a [contact] table of a powder_bed scenario (the model table's rows of that kind).
ContactParameters read_contact_text(const std::string& text) {
  const toml::table t = io::parse_toml_text("[contact]\n" + text, "contact.toml");
  io::ReadContext context;
  context.kind = "powder_bed";
  io::TomlReader root(&t, "contact.toml", "", nullptr);
  root.set_context(&context);
  auto c = root.table("contact");
  ContactParameters cp;
  cp.poisson_ratio = 0.29;
  io::read_contact(c, cp);
  c.finish();
  return cp;
}
}  // namespace

// The reader takes its defaults from the declarations (both presets), reads a key only with its
// model, and reports a key of another model as valid only with it (the suggest.cpp rows).
TEST(ContactKeys, ReaderFollowsTheDeclarations) {
  const ContactParameters thesis = read_contact_text("");
  EXPECT_EQ(thesis.damping, DampingModel::thesis);
  EXPECT_EQ(thesis.damping_ratio, find_contact_key("damping_ratio")->fallback);
  EXPECT_EQ(thesis.friction, find_contact_key("friction")->fallback);
  EXPECT_EQ(thesis.tangential_damping_ratio, find_contact_key("tangential_damping_ratio")->fallback);
  EXPECT_EQ(thesis.tangential_damping, -1.0);  // not given: the ratio is used
  EXPECT_EQ(thesis.tangential, law::Tangential::viscous);
  EXPECT_EQ(thesis.rolling, law::Rolling::none);
  EXPECT_EQ(thesis.cohesion, law::Cohesion::none);
  const ContactParameters metal = read_contact_text("preset = \"metal_powder\"\n");
  EXPECT_EQ(metal.damping, DampingModel::tsuji);
  EXPECT_EQ(metal.restitution, find_contact_key("restitution")->metal_fallback);
  EXPECT_EQ(metal.friction, find_contact_key("friction")->metal_fallback);
  EXPECT_EQ(metal.tangential, law::Tangential::mindlin);
  EXPECT_DOUBLE_EQ(metal.tangential_stiffness_ratio, 2.0 * (1.0 - 0.29) / (2.0 - 0.29));
  EXPECT_EQ(metal.rolling, law::Rolling::epsd);
  EXPECT_EQ(metal.rolling_friction, find_contact_key("rolling_friction")->metal_fallback);
  EXPECT_EQ(metal.cohesion, law::Cohesion::jkr);
  EXPECT_EQ(metal.work_of_adhesion, find_contact_key("work_of_adhesion")->metal_fallback);
  EXPECT_EQ(metal.wall_work_of_adhesion, metal.work_of_adhesion);
  const ContactParameters given =
      read_contact_text("tangential_damping = 2e-3\ncohesion = \"dmt\"\nwork_of_adhesion = 1e-4\n");
  EXPECT_EQ(given.tangential_damping, 2e-3);
  EXPECT_EQ(given.cohesion, law::Cohesion::dmt);
  EXPECT_EQ(given.wall_work_of_adhesion, 1e-4);
  // A key of a model that is not chosen is refused, naming the model it needs.
  try {
    read_contact_text("rolling_damping_ratio = 0.2\n");
    FAIL() << "a key of an unchosen model was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rolling"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_contact_text("damping_ratio = 1.0\n"), Error);             // the declared check
  EXPECT_THROW(read_contact_text("tangential = \"linear_spring\"\n"), Error);  // needs its stiffness
  EXPECT_THROW(read_contact_text("twisting = true\n"), Error);                 // needs a spring
  // Every declared mode-dependent key is a "valid only with" row.
  for (const ContactKey& k : contact_keys()) {
    const io::ModeKey* m = io::find_mode_key("contact", k.key);
    if (k.mode.empty()) {
      EXPECT_EQ(m, nullptr) << k.key;
    } else {
      ASSERT_NE(m, nullptr) << k.key;
      EXPECT_EQ(m->needs, k.mode);
      EXPECT_EQ(m->values, k.valid_with);
    }
  }
}

// The JKR contact radius warm-started from the last step's radius (the history slot) is the root of
// δ = a²/R* − √(2π w a/E*) as the cold start finds it, to a few units in the last place, from starts
// left and right of the root and far off (1 m: the flag an old checkpoint holds), and the residual of
// the defining relation is at rounding level.
TEST(JkrContactRadius, WarmStartFindsTheColdRoot) {
  const double w = 2e-4, reff = 10e-6, eeff = 1.1e8;
  const double range = law::cohesion_range({law::Cohesion::jkr}, w, reff, eeff);
  ASSERT_GT(range, 0.0);
  double previous = 0.0;
  for (int k = 0; k <= 400; ++k) {
    const double overlap = -0.95 * range + 4e-9 * (0.5 - 0.5 * std::cos(0.05 * k));
    const double cold = law::jkr_contact_radius(w, reff, eeff, overlap);
    const double residual = cold * cold / reff - std::sqrt(2.0 * law::kPi * w * cold / eeff) - overlap;
    EXPECT_LE(std::fabs(residual), 1e-12 * (cold * cold / reff + std::fabs(overlap))) << k;
    for (const double start : {previous, 0.9 * cold, 1.1 * cold, 1.0}) {
      const double warm = law::jkr_contact_radius(w, reff, eeff, overlap, start);
      EXPECT_NEAR(warm, cold, 4e-15 * cold) << "overlap " << overlap << ", start " << start;
    }
    previous = law::jkr_contact_radius(w, reff, eeff, overlap, previous);
  }
}
