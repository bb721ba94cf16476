// Replays the stored reference of the contact law with history (tests/data/
// dem_contact_history_reference.csv, computed from the formulas by
// tests/data/make_dem_contact_history_reference.py, independently of this code) for every
// combination of the parts (tangential viscous/linear/Mindlin × rolling none/constant/EPSD ×
// cohesion none/DMT/JKR × twisting) through the scalar law and through System with each SIMD
// variant (which fall back to the scalar path for such laws), pairs and walls; checks that the
// history is carried across Verlet-list rebuilds and checkpoints, and that with every part off
// the history path is the plain law bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/constants.hpp"
#include "slmsim/dem/contact.hpp"
#include "slmsim/dem/contact_kernel.hpp"
#include "slmsim/dem/system.hpp"
#include "slmsim/source_dir.hpp"

using namespace slmsim;
using namespace slmsim::dem;

namespace {

constexpr double kBox = 0.02;
constexpr double kDt = 1e-7;

struct Case {
  std::string model;
  int wall = -1;
  bool j_static = false;
  double ri, rj, Ei, nui, Ej, nuj, rhoi, rhoj, Ewall, nuwall, dt;
  Vec3 xi, xj, vi, vj, wi, wj;
  law::PairHistory h_in, h_out;
  Vec3 force, torque_i, torque_j;
  double overlap;
  double inv_mi() const { return 1.0 / (rhoi * 4.0 / 3.0 * constants::pi * ri * ri * ri); }
  double inv_mj() const { return j_static ? 0.0 : 1.0 / (rhoj * 4.0 / 3.0 * constants::pi * rj * rj * rj); }
  double ci() const { return (1.0 - nui * nui) / Ei; }
  double cj() const { return (1.0 - nuj * nuj) / Ej; }
  double cwall() const { return (1.0 - nuwall * nuwall) / Ewall; }
  bool fresh() const { return h_in.contact == 0.0; }
};

law::PairHistory history_of(const double* h) {
  law::PairHistory s;
  s.contact = h[0];
  for (int k = 0; k < 3; ++k) s.tangential[k] = h[1 + k], s.rolling[k] = h[4 + k];
  s.twist = h[7];
  return s;
}

std::vector<Case> load_cases() {
  std::ifstream in(std::string(SLMSIM_SOURCE_DIR) + "/tests/data/dem_contact_history_reference.csv");
  EXPECT_TRUE(in.good()) << "tests/data/dem_contact_history_reference.csv not found";
  std::vector<Case> cases;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::stringstream s(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    EXPECT_EQ(cells.size(), 58u) << line;
    if (cells.size() != 58u) continue;
    std::size_t k = 3;
    const auto num = [&] { return std::strtod(cells[k++].c_str(), nullptr); };
    const auto vec = [&] {
      const double x = num(), y = num(), z = num();
      return Vec3{x, y, z};
    };
    const auto hist = [&] {
      double h[8];
      for (double& x : h) x = num();
      return history_of(h);
    };
    Case c;
    c.model = cells[0];
    c.wall = std::stoi(cells[1]);
    c.j_static = cells[2] == "1";
    c.ri = num(), c.rj = num(), c.Ei = num(), c.nui = num(), c.Ej = num(), c.nuj = num();
    c.rhoi = num(), c.rhoj = num(), c.Ewall = num(), c.nuwall = num();
    c.xi = vec(), c.xj = vec(), c.vi = vec(), c.vj = vec(), c.wi = vec(), c.wj = vec();
    c.dt = num();
    c.h_in = hist();
    c.force = vec(), c.torque_i = vec(), c.torque_j = vec();
    c.overlap = num();
    c.h_out = hist();
    cases.push_back(c);
  }
  return cases;
}

// The generator's shared parameters and its model names "tangential-rolling-cohesion[-twist]".
ContactParameters model_parameters(const std::string& name) {
  ContactParameters p;
  p.damping = DampingModel::tsuji, p.restitution = 0.6, p.friction = 0.4, p.tangential_damping_ratio = 0.5;
  p.tangential_stiffness = 50.0, p.tangential_stiffness_ratio = 0.8;
  p.rolling_friction = 0.08, p.rolling_stiffness_factor = 2.25, p.rolling_damping_ratio = 0.3;
  p.work_of_adhesion = 0.05, p.wall_work_of_adhesion = 0.03;
  std::vector<std::string> t;
  std::stringstream s(name);
  std::string part;
  while (std::getline(s, part, '-')) t.push_back(part);
  EXPECT_GE(t.size(), 3u) << name;
  if (t.size() < 3) return p;
  p.tangential = t[0] == "linear"    ? law::Tangential::linear_spring
                 : t[0] == "mindlin" ? law::Tangential::mindlin
                                     : law::Tangential::viscous;
  p.rolling = t[1] == "constant" ? law::Rolling::constant_torque
              : t[1] == "epsd"   ? law::Rolling::epsd
                                 : law::Rolling::none;
  p.cohesion = t[2] == "jkr" ? law::Cohesion::jkr : t[2] == "dmt" ? law::Cohesion::dmt : law::Cohesion::none;
  p.twisting = t.size() > 3 && t[3] == "twist";
  return p;
}

const std::vector<PlaneWall>& box_walls() {
  static const std::vector<PlaneWall> walls = open_box_walls({0, 0, 0}, {kBox, kBox, kBox});
  return walls;
}

void expect_close(const Vec3& got, const Vec3& want, double scale, const std::string& what) {
  const double tol = 1e-9 * scale + 1e-30;
  EXPECT_NEAR(got.x, want.x, tol) << what;
  EXPECT_NEAR(got.y, want.y, tol) << what;
  EXPECT_NEAR(got.z, want.z, tol) << what;
}

void expect_history(const law::PairHistory& got, const law::PairHistory& want, const std::string& what) {
  // The slot keeps the contact radius (JKR's next Newton start); the reference has it from bisection.
  EXPECT_NEAR(got.contact, want.contact, 1e-9 * want.contact) << what << " contact radius";
  const Vec3 gx{got.tangential[0], got.tangential[1], got.tangential[2]};
  const Vec3 wx{want.tangential[0], want.tangential[1], want.tangential[2]};
  const Vec3 gr{got.rolling[0], got.rolling[1], got.rolling[2]};
  const Vec3 wr{want.rolling[0], want.rolling[1], want.rolling[2]};
  expect_close(gx, wx, norm(wx) + 1e-20, what + " xi");
  expect_close(gr, wr, norm(wr) + 1e-20, what + " theta");
  EXPECT_NEAR(got.twist, want.twist, 1e-9 * std::fabs(want.twist) + 1e-20) << what;
}

bool scalar_law(const ContactModel& m, const Case& c, law::PairHistory& h, PairForce& f) {
  if (c.wall < 0)
    return m.sphere_sphere(ContactModel::pair_constants(c.ri, c.rj, c.inv_mi(), c.inv_mj(), c.ci(), c.cj()),
                           c.xi, c.xj, c.vi, c.vj, c.wi, c.wj, c.dt, h, f);
  const PlaneWall& w = box_walls()[static_cast<std::size_t>(c.wall)];
  return m.sphere_plane(c.xi, c.ri, c.vi, c.wi, c.inv_mi(), c.ci(), c.cwall(), w.point, w.normal, c.dt, h, f);
}

std::string label(const Case& c, std::size_t k) {
  return c.model + " case " + std::to_string(k) + (c.wall < 0 ? " (pair)" : " (wall)");
}

std::vector<std::string> model_names(const std::vector<Case>& cases) {
  std::vector<std::string> names;
  for (const auto& c : cases)
    if (names.empty() || names.back() != c.model) names.push_back(c.model);
  return names;
}

}  // namespace

TEST(ContactHistoryReference, DataCoverEveryCombinationOfParts) {
  const auto cases = load_cases();
  ASSERT_EQ(cases.size(), 270u);
  const auto names = model_names(cases);
  EXPECT_EQ(names.size(), 45u);  // 3 tangential × 3 rolling × 3 cohesion, twisting with a spring
  std::map<std::string, int> pairs, walls, fresh, statics;
  for (const auto& c : cases)
    (c.wall < 0 ? pairs : walls)[c.model]++, fresh[c.model] += c.fresh(), statics[c.model] += c.j_static;
  for (const auto& m : names) {
    EXPECT_EQ(pairs[m], 4) << m;
    EXPECT_EQ(walls[m], 2) << m;
    EXPECT_EQ(fresh[m], 3) << m;
    EXPECT_EQ(statics[m], 1) << m;
    EXPECT_TRUE(ContactModel(model_parameters(m)).has_history() || m == "viscous-none-none") << m;
  }
}

TEST(ContactHistoryReference, ScalarLawReproducesForcesAndHistory) {
  const auto cases = load_cases();
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    const ContactModel m(model_parameters(c.model));
    law::PairHistory h = c.h_in;
    PairForce f{};
    ASSERT_TRUE(scalar_law(m, c, h, f)) << label(c, k);
    expect_close(f.force, c.force, norm(c.force), label(c, k) + " force");
    const double ts = std::max(norm(c.torque_i), norm(c.torque_j)) + 1e-9 * c.ri * norm(c.force);
    expect_close(f.torque_i, c.torque_i, ts, label(c, k) + " torque_i");
    if (c.wall < 0) expect_close(f.torque_j, c.torque_j, ts, label(c, k) + " torque_j");
    EXPECT_NEAR(f.overlap, c.overlap, 1e-9 * std::fabs(c.overlap)) << label(c, k);
    expect_history(h, c.h_out, label(c, k));
  }
}

namespace {

struct ModelSystem {
  System system;
  std::vector<std::size_t> case_of;
  std::vector<int> role;
};

ModelSystem model_system(const std::vector<Case>& cases, const std::string& model) {
  ModelSystem s;
  Particles p;
  std::vector<Vec3> v, w;
  const auto add = [&](std::size_t k, int role, bool fixed) {
    const Case& c = cases[k];
    p.add(role == 0 ? c.xi : c.xj, role == 0 ? c.ri : c.rj, role == 0 ? c.rhoi : c.rhoj,
          role == 0 ? c.Ei : c.Ej, role == 0 ? c.nui : c.nuj, 0, fixed);
    v.push_back(role == 0 ? c.vi : c.vj);
    w.push_back(role == 0 ? c.wi : c.wj);
    s.case_of.push_back(k);
    s.role.push_back(role);
  };
  double wall_compliance = 0.0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    if (cases[k].model != model) continue;
    add(k, 0, false);
    if (cases[k].wall < 0 && !cases[k].j_static) add(k, 1, false);
    if (cases[k].wall >= 0) wall_compliance = cases[k].cwall();
  }
  for (std::size_t k = 0; k < cases.size(); ++k)
    if (cases[k].model == model && cases[k].wall < 0 && cases[k].j_static) add(k, 1, true);
  p.velocity = v;
  p.angular_velocity = w;
  s.system = System(std::move(p), ContactModel(model_parameters(model)), box_walls(), wall_compliance,
                    {0, 0, 0}, kDt, 0.3 * 30e-6);
  return s;
}

}  // namespace

// System starts every contact fresh (zero history): its forces are the scalar law's with zero
// history bit for bit, for each SIMD variant, and the reference's for the fresh cases.
TEST(ContactHistoryReference, SystemWithEachSimdVariantReproducesTheScalarLaw) {
  const auto cases = load_cases();
  std::vector<SimdVariant> variants{SimdVariant::baseline};
  if (simd_variant_available(SimdVariant::avx2)) variants.push_back(SimdVariant::avx2);
  for (const std::string& model : model_names(cases)) {
    SCOPED_TRACE(model);
    const ContactModel law(model_parameters(model));
    std::vector<std::vector<Vec3>> forces;
    for (const SimdVariant variant : variants) {
      ModelSystem s = model_system(cases, model);
      s.system.set_simd_variant(variant);
      s.system.evaluate_forces();
      const Particles& p = s.system.particles();
      std::vector<Vec3> force(p.size()), torque(p.size());
      std::size_t touching = 0, wall_touching = 0;
      for (std::size_t i = 0; i < p.free_count; ++i) {
        const Case& c = cases[s.case_of[i]];
        if (s.role[i] != 0) continue;
        law::PairHistory h;
        PairForce f{};
        if (!scalar_law(law, c, h, f)) continue;
        (c.wall < 0 ? touching : wall_touching)++;
        force[i] += f.force, torque[i] += f.torque_i;
        if (c.wall < 0) {
          const auto j = static_cast<std::size_t>(
              std::find_if(s.case_of.begin() + static_cast<std::ptrdiff_t>(i) + 1, s.case_of.end(),
                           [&](std::size_t q) { return q == s.case_of[i]; }) -
              s.case_of.begin());
          if (j < p.free_count) force[j] -= f.force, torque[j] += f.torque_j;
        }
      }
      EXPECT_EQ(s.system.statistics().contacts, touching);
      EXPECT_EQ(s.system.statistics().wall_contacts, wall_touching);
      for (std::size_t i = 0; i < p.free_count; ++i) {
        const Case& c = cases[s.case_of[i]];
        const std::string what = label(c, s.case_of[i]) + (s.role[i] == 0 ? " body i" : " body j");
        EXPECT_EQ(p.force[i], force[i]) << what;
        EXPECT_EQ(p.torque[i], torque[i]) << what;
        if (!c.fresh()) continue;
        const double sign = s.role[i] == 0 ? 1.0 : -1.0;
        expect_close(p.force[i], sign * c.force, norm(c.force), what);
        const Vec3& t = s.role[i] == 0 ? c.torque_i : c.torque_j;
        expect_close(p.torque[i], t, norm(t) + 1e-9 * c.ri * norm(c.force), what);
      }
      forces.push_back(p.force);
    }
    for (std::size_t v = 1; v < forces.size(); ++v) EXPECT_EQ(forces[v], forces[0]);
  }
}

namespace {

// Two JKR-bonded spheres drifting together through space (many list rebuilds with a small skin)
// while they oscillate tangentially against the Mindlin spring and twist, and a third one rolling
// on the floor; `skin` and `split` (checkpoint after that step) vary, the result must not.
System drifting_pair(double skin) {
  ContactParameters cp;
  cp.damping = DampingModel::tsuji, cp.restitution = 0.7, cp.friction = 0.4;
  cp.tangential = law::Tangential::mindlin, cp.twisting = true;
  cp.rolling = law::Rolling::epsd, cp.rolling_friction = 0.05;
  cp.cohesion = law::Cohesion::jkr, cp.work_of_adhesion = 0.2;
  const double r = 15e-6, E = 200e9, nu = 0.3;
  const double c = (1 - nu * nu) / E, eeff = 1 / (2 * c), reff = r / 2;
  // Zero-load JKR overlap: a0³ = 9π w R*²/(2E*).
  const double a0 = std::cbrt(9 * constants::pi * cp.work_of_adhesion * reff * reff / (2 * eeff));
  const double d0 = a0 * a0 / reff - std::sqrt(2 * constants::pi * cp.work_of_adhesion * a0 / eeff);
  Particles p;
  p.add({1e-3, 1e-3, 1e-3}, r, 8000, E, nu, 0, false);
  p.add({1e-3 + 2 * r - d0, 1e-3, 1e-3}, r, 8000, E, nu, 0, false);
  p.add({0.5e-3, 0.5e-3, r * 0.9999}, r, 8000, E, nu, 0, false);
  p.velocity = {{3.0, 1.0, 0.02}, {3.0, 1.0, -0.02}, {0.05, 0, 0}};
  p.angular_velocity = {{300, 0, 0}, {-200, 0, 0}, {0, 0, 0}};
  System s(std::move(p), ContactModel(cp), {{{0, 0, 0}, {0, 0, 1}}}, c, {0, 0, -9.81}, 2e-10, skin);
  s.initialise_accelerations();
  return s;
}

}  // namespace

TEST(ContactHistory, HistoryIsCarriedAcrossListRebuildsAndCheckpoints) {
  const int steps = 4000;
  System wide = drifting_pair(1e-3), narrow = drifting_pair(2e-7);
  for (int k = 0; k < steps; ++k) wide.step(), narrow.step();
  ASSERT_EQ(wide.statistics().contacts, 1u) << "the JKR pair came apart";
  ASSERT_EQ(wide.statistics().wall_contacts, 1u);
  EXPECT_LE(wide.neighbours().builds(), 2u);
  EXPECT_GE(narrow.neighbours().builds(), 20u);
  // The pair has a stretched spring (it would restart at zero if a rebuild lost it).
  ASSERT_EQ(narrow.pair_history().size(), 1u);
  const law::PairHistory& h = narrow.pair_history()[0];
  EXPECT_GT(std::hypot(h.tangential[0], h.tangential[1], h.tangential[2]), 0.0);
  EXPECT_NE(h.twist, 0.0);
  EXPECT_EQ(wide.particles().position, narrow.particles().position);
  EXPECT_EQ(wide.particles().angular_velocity, narrow.particles().angular_velocity);
  // Checkpoint halfway: the resumed system continues bit for bit.
  System first = drifting_pair(2e-7);
  for (int k = 0; k < steps / 2; ++k) first.step();
  BinaryWriter w;
  first.serialize(w);
  System resumed = drifting_pair(2e-7);
  BinaryReader r(w.bytes().data(), w.bytes().size(), "test checkpoint");
  resumed.restore(r);
  for (int k = steps / 2; k < steps; ++k) resumed.step();
  EXPECT_EQ(resumed.particles().position, narrow.particles().position);
  EXPECT_EQ(resumed.particles().angular_velocity, narrow.particles().angular_velocity);
}

// With every part off, the law with history is the plain law bit for bit (so System may keep the
// packed fast path for it, and the two agree).
TEST(ContactHistory, PathWithEveryPartOffIsThePlainLaw) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int model = 0; model < 3; ++model) {
    ContactParameters cp;
    cp.damping = model == 0 ? DampingModel::thesis : model == 1 ? DampingModel::tsuji : DampingModel::none;
    cp.tangential_damping = model == 2 ? 3e-3 : -1.0;
    const ContactModel m(cp);
    ASSERT_FALSE(m.has_history());
    for (int k = 0; k < 200; ++k) {
      const double ri = 20e-6 * (1 + 0.5 * u(rng)), rj = 20e-6 * (1 + 0.5 * u(rng));
      const Vec3 n = normalized(Vec3{u(rng), u(rng), u(rng)});
      const Vec3 xj{0, 0, 0}, xi = (ri + rj) * (1 - 1e-3 * (1 + u(rng))) * n;
      const Vec3 vi{u(rng), u(rng), u(rng)}, vj{u(rng), u(rng), u(rng)};
      const Vec3 wi{1e3 * u(rng), 1e3 * u(rng), 0}, wj{0, 1e3 * u(rng), 1e3 * u(rng)};
      const auto pc = ContactModel::pair_constants(ri, rj, 1e9, 2e9, 4e-12, 5e-12);
      PairForce plain{}, history{};
      law::PairHistory h;
      ASSERT_TRUE(m.sphere_sphere(pc, xi, xj, vi, vj, wi, wj, plain));
      ASSERT_TRUE(m.sphere_sphere(pc, xi, xj, vi, vj, wi, wj, 1e-8, h, history));
      EXPECT_EQ(plain.force + Vec3{}, history.force + Vec3{});  // + 0: −0 and +0 alike
      EXPECT_EQ(plain.torque_i + Vec3{}, history.torque_i + Vec3{});
      EXPECT_EQ(plain.torque_j + Vec3{}, history.torque_j + Vec3{});
    }
  }
}
