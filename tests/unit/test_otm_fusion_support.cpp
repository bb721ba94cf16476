// Pieces the fusion scenario relies on (docs/otm_mechanics.md "Fusion scenario"): sliver merging in
// the discretisation keeps volume and mass exact and leaves no point below the threshold; the liquid
// fraction is a C¹ smoothstep (no kink at the solidus and liquidus for Newton); the deposit weighting
// of the laser power keeps the deposited power exact (the thermal ledger closes).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/mechanics.hpp"
#include "slmsim/otm/tm_solver.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

// The body the solver tests heat: an iron sphere of radius 20 µm on a lattice of 8 µm, LME γ = 4,
// and its thermo-mechanical solver with the settings `s` otherwise.
struct IronSphere {
  explicit IronSphere(TmSettings s = {})
      : d(generate(sphere_body({0, 0, 0}, 20e-6), lattice())),
        solver(d, mat, mechanics_parameters(mat), gamma4(s)) {}
  static GeneratorSettings lattice() {
    GeneratorSettings gs;
    gs.spacing = 8e-6;
    return gs;
  }
  static TmSettings gamma4(TmSettings s) {
    s.lme.gamma = 4.0;
    return s;
  }
  const material::Material mat = material::preset("iron");
  Discretisation d;
  ThermoMechanicalSolver solver;
};

TmSettings removing_vaporised() {
  TmSettings s;
  s.remove_vaporised = true;
  return s;
}

// The predictor of a step of dt with the nodes above z = 6 µm set to 3400 K, beyond iron's boiling
// window (a prescribed state for commit()).
Eigen::VectorXd boiling_top(const ThermoMechanicalSolver& solver, const Discretisation& d, double dt) {
  Eigen::VectorXd x = solver.predictor(dt);
  for (std::size_t a = 0; a < d.nodes.size(); ++a)
    if (d.nodes.positions[a].z > 6e-6) x(4 * static_cast<Eigen::Index>(a) + 3) = 3400.0;
  return x;
}

}  // namespace

TEST(OtmFusionSupport, MergingSliversKeepsVolumeAndMassExact) {
  Body body = sphere_body({0.3e-6, -0.2e-6, 0.1e-6}, 20e-6);  // off the lattice: many cut cells
  GeneratorSettings gs;
  gs.spacing = 8e-6;
  const Discretisation plain = generate(body, gs);
  gs.merge_fraction = 0.3;
  const Discretisation merged = generate(body, gs);
  const double cell = gs.spacing * gs.spacing * gs.spacing;
  std::size_t slivers = 0;
  for (double v : plain.points.volume) slivers += v < 0.3 * cell ? 1 : 0;
  ASSERT_GT(slivers, 0u);
  EXPECT_EQ(merged.points.size(), plain.points.size() - slivers);
  for (double v : merged.points.volume) EXPECT_GE(v, 0.3 * cell);
  EXPECT_NEAR(merged.points.total_volume(), plain.points.total_volume(), 1e-13 * plain.points.total_volume());
  EXPECT_NEAR(merged.points.total_mass(), plain.points.total_mass(), 1e-13 * plain.points.total_mass());
  // The mass centroid does not move (merged points sit at their pair's centroid).
  Vec3 c0{0, 0, 0}, c1{0, 0, 0};
  for (std::size_t p = 0; p < plain.points.size(); ++p)
    c0 += plain.points.mass[p] * plain.points.positions[p];
  for (std::size_t p = 0; p < merged.points.size(); ++p)
    c1 += merged.points.mass[p] * merged.points.positions[p];
  EXPECT_LT(norm(c1 - c0) / plain.points.total_mass(), 1e-12 * gs.spacing);
}

TEST(OtmFusionSupport, LiquidFractionIsASmoothstep) {
  MechanicsParameters p;
  const double w = p.liquidus - p.solidus, e = 1e-4 * w;
  // Slopes just inside the window vanish at both ends (C¹), and the middle slope is 3/(2w).
  EXPECT_LT((liquid_fraction(p, p.solidus + e) - liquid_fraction(p, p.solidus)) / e, 1e-3 / w);
  EXPECT_LT((liquid_fraction(p, p.liquidus) - liquid_fraction(p, p.liquidus - e)) / e, 1e-3 / w);
  const double m = 0.5 * (p.solidus + p.liquidus);
  EXPECT_NEAR((liquid_fraction(p, m + e) - liquid_fraction(p, m - e)) / (2 * e), 1.5 / w, 1e-6 / w);
  EXPECT_NEAR(liquid_fraction(p, p.solidus + 0.25 * w), 0.25 * 0.25 * (3 - 0.5), 1e-14);
}

TEST(OtmFusionSupport, DepositWeightingKeepsTheThermalLedgerClosed) {
  // A heated sphere whose top points carry the power: with and without the weighting the absorbed
  // energy is exactly Σ P Δt and the ledger (stored + structural = absorbed, no Dirichlet heat) closes:
  // the weighting changes where the power goes, not how much; and it keeps the fringe nodes cooler.
  double hottest_node[2];
  for (int weighted = 0; weighted < 2; ++weighted) {
    TmSettings s;
    s.deposit_mass_fraction = weighted ? 0.5 : 0.0;
    IronSphere sphere(s);
    const Discretisation& d = sphere.d;
    ThermoMechanicalSolver& solver = sphere.solver;
    std::vector<double> power(d.points.size(), 0.0);
    for (std::size_t p = 0; p < d.points.size(); ++p)
      if (d.points.positions[p].z > 10e-6) power[p] = 1e-2;
    double absorbed = 0.0;
    for (int k = 0; k < 2; ++k) {
      solver.step(1e-6, power);
      for (double P : power) absorbed += P * 1e-6;
    }
    EXPECT_NEAR(solver.ledger().absorbed, absorbed, 1e-12 * absorbed);
    EXPECT_LT(std::abs(solver.ledger().imbalance()), 1e-9 * absorbed);
    EXPECT_EQ(solver.ledger().dirichlet, 0.0);  // no Dirichlet or inactive nodes: the balance is all
    hottest_node[weighted] = *std::max_element(d.nodes.temperature.begin(), d.nodes.temperature.end());
  }
  // What the weighting is for: the lightly loaded fringe nodes no longer run hottest.
  std::printf("hottest node: %.3f K plain, %.3f K weighted\n", hottest_node[0], hottest_node[1]);
  EXPECT_LT(hottest_node[1], hottest_node[0]);
}

TEST(OtmFusionSupport, VaporisedPointsLeaveWithTheirMassEnthalpyAndMomentum) {
  // A sphere moving at a uniform velocity whose top nodes are driven beyond the boiling window (a
  // prescribed step, commit()): the points that are now vapour leave the body. Exactly their mass
  // leaves the nodes; the enthalpy booked as vaporised plus what stays equals the enthalpy of the
  // prescribed state; the momentum left is that of the remaining mass; the points exposed by the
  // removal become surface points; the next (Newton) step runs on the reduced body and the
  // ledger stored = absorbed + Dirichlet − structural − vaporised closes.
  IronSphere sphere(removing_vaporised());
  const material::Material& mat = sphere.mat;
  const Discretisation& d = sphere.d;
  ThermoMechanicalSolver& solver = sphere.solver;
  solver.detect_surface({}, 0.0);
  const std::size_t np = d.points.size(), nn = d.nodes.size();
  const Vec3 v0{0.01, -0.02, 0.005};
  for (auto& v : solver.velocities()) v = v0;
  const double dt = 1e-7;
  const Eigen::VectorXd x = boiling_top(solver, d, dt);
  double prescribed = 0.0;
  for (std::size_t a = 0; a < nn; ++a)
    prescribed += solver.nodal_mass()[a] * mat.enthalpy(x(4 * static_cast<Eigen::Index>(a) + 3));
  const std::vector<std::uint8_t> surface_before = solver.point_mechanics().surface;
  const double total = d.points.total_mass();
  solver.commit(dt, x);
  const std::size_t gone = solver.removed_count();
  ASSERT_GT(gone, 0u);
  ASSERT_LT(gone, np);
  double gone_mass = 0.0;
  std::size_t exposed = 0;
  for (std::size_t p = 0; p < np; ++p) {
    if (solver.removed()[p]) {
      gone_mass += d.points.mass[p];
      EXPECT_EQ(solver.shape().neighbours(p), 0u);
      EXPECT_EQ(solver.point_mechanics().surface[p], 0);
      // It was vapour: its enthalpy at the end of the step had reached the vaporised enthalpy.
      EXPECT_GE(mat.enthalpy(d.points.temperature[p]), mat.vaporised_enthalpy());
    } else {
      EXPECT_LT(mat.enthalpy(d.points.temperature[p]), mat.vaporised_enthalpy() + 1e-9);
      exposed += solver.point_mechanics().surface[p] && !surface_before[p] ? 1 : 0;
    }
  }
  std::size_t interior = 0;
  for (const auto f : surface_before) interior += f ? 0 : 1;
  std::printf("%zu of %zu points vaporised, %zu newly exposed surface points (%zu interior before)\n", gone,
              np, exposed, interior);
  EXPECT_GT(exposed, 0u);
  EXPECT_NEAR(solver.ledger().vaporised_mass, gone_mass, 1e-15 * total);
  double nodal = 0.0;
  for (const double M : solver.nodal_mass()) nodal += M;
  EXPECT_NEAR(nodal, total - gone_mass, 1e-12 * total);
  EXPECT_NEAR(solver.stored_heat() + solver.ledger().vaporised, prescribed, 1e-12 * prescribed);
  const Vec3 p1 = solver.momentum(), p_expected = (total - gone_mass) * v0;
  EXPECT_LT(norm(p1 - p_expected), 1e-12 * norm(p_expected));
  // The next step: Newton on the reduced body, no power; the ledger closes to rounding.
  const double before = solver.ledger().imbalance();
  solver.step(dt);
  EXPECT_LT(std::abs(solver.ledger().imbalance() - before), 1e-10 * solver.ledger().vaporised);
}

TEST(OtmFusionSupport, PowerOnAPointThatHasLeftIsBookedWithIt) {
  // A step split into substeps holds the laser powers of the step: a point that vaporised in the first
  // substep is still given power in the second. That energy was emitted and absorbed (the rays hit the
  // point at the start of the step); it heated matter that has left the body, and leaves with it: the
  // solver books it absorbed and vaporised, so that Σ P Δt over the substeps is all absorbed (the
  // laser's ledger against the solver's closes) and the thermal ledger still closes.
  IronSphere sphere(removing_vaporised());
  const Discretisation& d = sphere.d;
  ThermoMechanicalSolver& solver = sphere.solver;
  const std::size_t np = d.points.size();
  const double dt = 1e-7;
  std::vector<double> power(np, 0.0);
  for (std::size_t p = 0; p < np; ++p)
    if (d.points.positions[p].z > 10e-6) power[p] = 1e-4;  // W
  double given = 0.0;
  for (const double P : power) given += P * dt;
  // Substep 1 (prescribed): the top nodes beyond the boiling window, so the top points vaporise.
  solver.commit(dt, boiling_top(solver, d, dt), power);
  double on_gone = 0.0;
  for (std::size_t p = 0; p < np; ++p)
    if (solver.removed()[p]) {
      EXPECT_EQ(solver.removed()[p], ThermoMechanicalSolver::kVaporised);
      on_gone += power[p] * dt;
    }
  ASSERT_GT(on_gone, 0.0);  // the test needs power on points that have left
  const double vaporised = solver.ledger().vaporised, before = solver.ledger().imbalance();
  EXPECT_NEAR(solver.ledger().absorbed, given, 1e-12 * given);
  // Substep 2 (Newton) with the same powers.
  solver.step(dt, power);
  EXPECT_NEAR(solver.ledger().absorbed, 2.0 * given, 1e-12 * given);
  EXPECT_NEAR(solver.ledger().vaporised - vaporised, on_gone, 1e-12 * vaporised);  // rounding of the sum
  EXPECT_LT(std::abs(solver.ledger().imbalance() - before), 1e-10 * solver.ledger().vaporised);
}

TEST(OtmFusionSupport, DistantLiquidPointsAreEjected) {
  // A liquid block of 2×2×2 cells and, 2.5 h away, a one-cell box: its point has its own 8 nodes, so
  // its LME functions are valid, but it has no neighbour point within 1.5 h (TmSettings::detach_distance):
  // ejected, with exactly its mass and the enthalpy it carried; the block stays.
  const auto mat = material::preset("iron");
  const double h = 8e-6;
  GeneratorSettings gs;
  gs.spacing = h;
  gs.initial_temperature = 2000.0;  // liquid
  Body body = box_body({0, 0, 0}, {2 * h, 2 * h, 2 * h});
  body.boxes.push_back({{4 * h, 0, 0}, {5 * h, h, h}});  // the cell [4h, 5h) × [0, h)²
  for (const double detach : {0.0, 1.5}) {
    Discretisation d = generate(body, gs);
    ASSERT_EQ(d.points.size(), 9u);
    TmSettings s;
    s.lme.gamma = 4.0;
    s.eject_detached = true;
    s.detach_distance = detach;
    ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), s);
    const double before = solver.stored_heat(), total = d.points.total_mass();
    std::size_t lone = 0;
    for (std::size_t p = 0; p < d.points.size(); ++p)
      if (d.points.positions[p].x > 3 * h) lone = p;
    solver.commit(1e-7, solver.predictor(1e-7));
    if (detach == 0.0) {
      EXPECT_EQ(solver.ejected_count(), 0u);
      continue;
    }
    EXPECT_EQ(solver.ejected_count(), 1u);
    EXPECT_EQ(solver.removed()[lone], ThermoMechanicalSolver::kEjected);
    EXPECT_NEAR(solver.ledger().ejected_mass, d.points.mass[lone], 1e-15 * total);
    EXPECT_NEAR(solver.stored_heat() + solver.ledger().ejected, before, 1e-12 * before);
    // Power given to the ejected point afterwards (a later substep) leaves with it (ledger ejected).
    std::vector<double> power(d.points.size(), 0.0);
    power[lone] = 1e-3;
    const double ejected = solver.ledger().ejected, absorbed = solver.ledger().absorbed;
    solver.commit(1e-7, solver.predictor(1e-7), power);
    EXPECT_NEAR(solver.ledger().absorbed - absorbed, 1e-10, 1e-22);
    EXPECT_NEAR(solver.ledger().ejected - ejected, 1e-10, 1e-12 * ejected);  // rounding of the sum
    double nodal = 0.0;
    for (const double M : solver.nodal_mass()) nodal += M;
    EXPECT_NEAR(nodal, total - d.points.mass[lone], 1e-12 * total);
  }
}

TEST(OtmFusionSupport, CheckpointRestoresTheSolverBitIdentically) {
  // serialize() after vaporised points have left and the nodes have been re-seeded; restore() into a
  // solver built from scratch on the same scenario; the next step gives bit-identical states.
  TmSettings s = removing_vaporised();
  s.reseed = NodeReseeding::every_step;
  const auto make = [&] {
    auto sphere = std::make_unique<IronSphere>(s);
    sphere->solver.detect_surface({}, 0.0);
    return sphere;
  };
  const auto sa = make();
  const Discretisation& da = sa->d;
  ThermoMechanicalSolver* a = &sa->solver;
  for (auto& v : a->velocities()) v = Vec3{0.01, -0.02, 0.005};
  const double dt = 1e-7;
  const Eigen::VectorXd x = boiling_top(*a, da, dt);
  for (std::size_t n = 0; n < da.nodes.size(); ++n)
    if (da.nodes.positions[n].z < -15e-6) a->fix_displacement(n);  // kept through the re-seeding
  a->commit(dt, x);
  ASSERT_GT(a->removed_count(), 0u);
  ASSERT_EQ(a->reseed_count(), 1u);
  BinaryWriter w;
  a->serialize(w);
  const auto sb = make();
  const Discretisation& db = sb->d;
  ThermoMechanicalSolver* b = &sb->solver;
  for (std::size_t n = 0; n < db.nodes.size(); ++n)
    if (db.nodes.positions[n].z < -15e-6) b->fix_displacement(n);
  BinaryReader r(w.bytes().data(), w.bytes().size(), "test");
  b->restore(r);
  EXPECT_TRUE(r.at_end());
  const std::vector<double> power(da.points.size(), 1e-3);
  a->step(dt, power);
  b->step(dt, power);
  ASSERT_EQ(da.nodes.size(), db.nodes.size());
  for (std::size_t n = 0; n < da.nodes.size(); ++n) {
    EXPECT_EQ(da.nodes.temperature[n], db.nodes.temperature[n]);
    EXPECT_EQ(norm(da.nodes.positions[n] - db.nodes.positions[n]), 0.0);
  }
  for (std::size_t p = 0; p < da.points.size(); ++p) {
    EXPECT_EQ(norm(da.points.positions[p] - db.points.positions[p]), 0.0);
    EXPECT_EQ(da.points.volume[p], db.points.volume[p]);
  }
  EXPECT_EQ(a->ledger().imbalance(), b->ledger().imbalance());
  EXPECT_EQ(a->ledger().vaporised, b->ledger().vaporised);
  EXPECT_EQ(a->time(), b->time());
  // A truncated checkpoint is an error, not a crash.
  const auto sc = make();
  BinaryReader t(w.bytes().data(), w.bytes().size() / 2, "test");
  EXPECT_THROW(sc->solver.restore(t), slmsim::Error);
}

TEST(OtmFusionSupport, ReseedingAfterARemovalDropsTheNodesOfEmptiedCells) {
  // The lone liquid cell of DistantLiquidPointsAreEjected is ejected and the nodes re-seeded in the
  // same commit: its 8 corner nodes go, so the node count falls (regression: the per-node loop after
  // the rebuild used the old count and wrote past the velocities; ASan run). The next step works.
  const auto mat = material::preset("iron");
  const double h = 8e-6;
  GeneratorSettings gs;
  gs.spacing = h;
  gs.initial_temperature = 2000.0;
  Body body = box_body({0, 0, 0}, {2 * h, 2 * h, 2 * h});
  body.boxes.push_back({{4 * h, 0, 0}, {5 * h, h, h}});
  Discretisation d = generate(body, gs);
  TmSettings s;
  s.lme.gamma = 4.0;
  s.eject_detached = true;
  s.detach_distance = 1.5;
  s.reseed = NodeReseeding::every_step;
  MechanicsParameters mp = mechanics_parameters(mat);
  mp.reference_temperature = 2000.0;  // stress-free at the start (no thermal pressure)
  ThermoMechanicalSolver solver(d, mat, mp, s);
  std::size_t fixed = 0;
  for (std::size_t a = 0; a < d.nodes.size(); ++a)
    if (d.nodes.positions[a].z == 0.0 && d.nodes.positions[a].x <= 2 * h) {
      solver.fix_displacement(a);
      ++fixed;
    }
  const std::size_t before = d.nodes.size();
  solver.commit(1e-7, solver.predictor(1e-7));
  EXPECT_EQ(solver.ejected_count(), 1u);
  EXPECT_EQ(d.nodes.size(), before - 8);
  EXPECT_EQ(solver.velocities().size(), d.nodes.size());
  EXPECT_EQ(solver.nodal_mass().size(), d.nodes.size());
  const TmStepReport rep = solver.step(1e-7);
  EXPECT_TRUE(rep.converged);
  EXPECT_LT(std::abs(solver.ledger().imbalance()), 1e-12 * solver.stored_heat());
  EXPECT_EQ(fixed, 9u);
}
