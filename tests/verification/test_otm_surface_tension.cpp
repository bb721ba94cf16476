// Surface tension of liquid OTM bodies (otm/surface.hpp, otm/tm_solver.hpp; docs/reference.md §4.4, §5.5),
// Nanson surface-energy model: Laplace pressure of a drop, a liquid cube relaxing toward a sphere,
// the early coalescence of two overlapping drops (volume conserved), the l = 2 oscillation period
// against Rayleigh's (with the affine mass matrix; the lumped masses' extra inertia is measured). Resolutions
// are coarse (h = a/3, a/2.5) so that each test runs in a few seconds; docs/otm_mechanics.md lists what these
// coarse bodies do at later times (a spurious slow loss of surface energy) and the oracles not yet met.
//
// Scaled units: lengths in a (drop radius), γ = 1, ρ = 1, so pressures are in γ/a and times in the
// capillary time √(ρa³/γ). The dynamics of an isothermal Newtonian drop depend only on the Ohnesorge
// number Oh = η/√(ργa) and on the compressibility number κ_l a/γ, so a test at Oh = 0.02 stands for
// a liquid-iron particle of a ≈ 2 µm (docs/reference.md §4.4: Oh = 0.010 at 25 µm, Oh ∝ a^{-1/2});
// κ_l a/γ = 1000
// keeps the Laplace compression at 0.2 % (liquid iron: κ a/γ ~ 1e6). The liquid is at 2000 K (φ = 1),
// γ(Θ) constant here (its temperature dependence is in the Jacobian test).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "slmsim/core/error.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/mechanics.hpp"
#include "slmsim/otm/surface.hpp"
#include "slmsim/otm/tm_solver.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

constexpr double pi = std::numbers::pi;

MechanicsParameters drop_parameters(double ohnesorge) {
  MechanicsParameters p;
  p.shear_modulus = 0.0;  // fully liquid anyway
  p.bulk_modulus = 1000.0;
  p.liquid_bulk_modulus = 1000.0;  // κ_l a/γ
  p.viscosity = ohnesorge;         // η/√(ργa)
  p.expansion = 0.0;
  p.surface_tension = 1.0;
  p.surface_tension_slope = 0.0;
  return p;
}

struct Drop {
  Discretisation d;
  double exact_area = 0.0;
};

Drop make(const Body& body, double h) {
  GeneratorSettings gs;
  gs.spacing = h;
  gs.density = 1.0;
  gs.initial_temperature = 2000.0;  // K, above the liquidus
  Drop dr{generate(body, gs), body_surface_area(body)};
  return dr;
}

TmSettings drop_settings() {
  TmSettings s;
  s.thermal = false;
  s.lme.gamma = 4.0;
  s.stabilisation = 2.0;  // liquids: hourglass control with μ_eff = η/Δt (docs/otm_mechanics.md)
  s.displacement_tolerance = 1e-8;
  return s;
}

SurfaceSettings single_layer() {
  SurfaceSettings s;
  s.threshold = 0.3;  // the outermost layer of points only (|o| ≥ 0.5h there, ≤ 0.3h one layer in)
  return s;
}

Vec3 centroid(const MaterialPoints& p) {
  Vec3 c{0, 0, 0};
  double m = 0.0;
  for (std::size_t q = 0; q < p.size(); ++q) {
    c += p.mass[q] * p.positions[q];
    m += p.mass[q];
  }
  return c / m;
}

// Principal second moments of the mass distribution (ascending).
Eigen::Vector3d moments(const MaterialPoints& p) {
  const Vec3 c = centroid(p);
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  double m = 0.0;
  for (std::size_t q = 0; q < p.size(); ++q) {
    const Vec3 r = p.positions[q] - c;
    const Eigen::Vector3d v(r.x, r.y, r.z);
    I += p.mass[q] * v * v.transpose();
    m += p.mass[q];
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I / m);
  return es.eigenvalues();
}

// Ratio of the largest to the smallest distance of a surface point from the centroid.
double radius_ratio(const ThermoMechanicalSolver& s, const MaterialPoints& p) {
  const Vec3 c = centroid(p);
  double lo = 1e300, hi = 0.0;
  for (std::size_t q = 0; q < p.size(); ++q)
    if (s.point_mechanics().surface[q]) {
      lo = std::min(lo, norm(p.positions[q] - c));
      hi = std::max(hi, norm(p.positions[q] - c));
    }
  return hi / lo;
}

}  // namespace

TEST(OtmSurfaceTension, LaplacePressureOfADrop) {
  // Drop of radius a = 1 (h = a/3, 160 points) relaxed quasi-statically at Oh = 1. By the virial of
  // the discrete equilibrium, Σ V_p tr σ_p = −2γ Σ a_p, so the volume-mean pressure is 2γA/(3V):
  // the test checks the whole chain (Nanson areas, calibration, surface stress, solver).
  const auto mat = material::preset("iron");
  Drop dr = make(sphere_body({0, 0, 0}, 1.0), 1.0 / 3.0);
  ThermoMechanicalSolver solver(dr.d, mat, drop_parameters(1.0), drop_settings());
  solver.detect_surface({}, dr.exact_area);
  for (int k = 0; k < 6; ++k) solver.step(0.05);
  const double R = std::cbrt(3.0 * dr.d.points.total_volume() / (4.0 * pi));
  const double p = solver.mean_pressure();
  const double err = p / (2.0 / R) - 1.0;
  std::printf(
      "[laplace] %zu points, mean pressure %.5f gamma/a (2 gamma/R = %.5f), error %.2f %%, kinetic energy "
      "%.1e\n",
      dr.d.points.size(), p, 2.0 / R, 100 * err, solver.kinetic_energy());
  EXPECT_LT(std::abs(err), 0.05);
  // Compression by the Laplace pressure: ΔV/V = −p/κ_l (0.2 %).
  EXPECT_NEAR(dr.d.points.total_volume() / (4.0 * pi / 3.0) - 1.0, -p / 1000.0, 5e-4);
}

TEST(OtmSurfaceTension, LiquidCubeRelaxesTowardASphere) {
  // Cube of edge 2a (h = 0.4a, 125 points) at Oh = 1: corners retract, faces bulge. Measured: the
  // second moment of the mass (per axis) and the max/min surface radius approach the sphere's.
  const auto mat = material::preset("iron");
  Drop dr = make(box_body({0, 0, 0}, {2, 2, 2}), 0.4);
  ThermoMechanicalSolver solver(dr.d, mat, drop_parameters(1.0), drop_settings());
  solver.detect_surface(single_layer(), dr.exact_area);
  const double v0 = dr.d.points.total_volume();
  const double sphere = std::pow(3.0 * v0 / (4.0 * pi), 2.0 / 3.0) / 5.0;  // R²/5
  const double m0 = moments(dr.d.points)(2), r0 = radius_ratio(solver, dr.d.points);
  double e_prev = solver.surface_energy();
  bool decreasing = true;
  for (int k = 0; k < 3; ++k) {
    solver.step(0.15);
    decreasing = decreasing && solver.surface_energy() < e_prev;
    e_prev = solver.surface_energy();
  }
  const Eigen::Vector3d m = moments(dr.d.points);
  const double r1 = radius_ratio(solver, dr.d.points);
  std::printf(
      "[cube] second moment %.4f -> %.4f %.4f %.4f (sphere %.4f), max/min surface radius %.3f -> %.3f, "
      "volume change %.2e\n",
      m0, m(0), m(1), m(2), sphere, r0, r1, dr.d.points.total_volume() / v0 - 1.0);
  EXPECT_TRUE(decreasing);
  EXPECT_LT(m(2) - sphere, 0.25 * (m0 - sphere));  // 3/4 of the excess moment gone at t = 0.45
  EXPECT_GT(m(0) - sphere, -0.1 * (m0 - sphere));  // and not overshot
  EXPECT_LT(m(2) - m(0), 1e-9);                    // cubic symmetry kept
  EXPECT_LT(r1, r0 - 0.1);
  EXPECT_NEAR(dr.d.points.total_volume() / v0, 1.0, 0.01);
}

TEST(OtmSurfaceTension, TwoDropsStartToCoalesceWithVolumeConserved) {
  // Two drops a = 1 with centres 1.6a apart (a lens overlap, h = 0.4a, 248 points) at Oh = 1. Early
  // stage only: the axial second moment falls toward the merged sphere's, the transverse rise, and
  // the volume is conserved within 1 %. (The final radius 2^{1/3} a is not reached in CI time.)
  const auto mat = material::preset("iron");
  Body two;
  two.spheres = {{{-0.8, 0, 0}, 1.0}, {{0.8, 0, 0}, 1.0}};
  Drop dr = make(two, 0.4);
  ThermoMechanicalSolver solver(dr.d, mat, drop_parameters(1.0), drop_settings());
  solver.detect_surface(single_layer(), dr.exact_area);
  const double v0 = dr.d.points.total_volume();
  EXPECT_NEAR(v0, two.volume(), 1e-12 * v0);
  const Eigen::Vector3d m0 = moments(dr.d.points);
  for (int k = 0; k < 4; ++k) solver.step(0.15);
  const Eigen::Vector3d m = moments(dr.d.points);
  const double merged = std::pow(2.0, 2.0 / 3.0) / 5.0 * std::pow(v0 / (8.0 * pi / 3.0), 2.0 / 3.0);  // R²/5
  std::printf(
      "[coalescence] moments (%.4f %.4f %.4f) -> (%.4f %.4f %.4f), merged sphere %.4f, volume change %.2e\n",
      m0(0), m0(1), m0(2), m(0), m(1), m(2), merged, dr.d.points.total_volume() / v0 - 1.0);
  EXPECT_LT(m(2), m0(2) - 0.1);  // the pair shortens along its axis
  EXPECT_GT(m(2), merged);       // but is not yet one sphere
  EXPECT_GT(m(0), m0(0));        // and widens
  EXPECT_NEAR(dr.d.points.total_volume() / v0, 1.0, 0.01);
}

namespace {

// ⟨z² − (x² + y²)/2⟩ about the centroid (mass-weighted): the l = 2 shape measure of a drop whose
// symmetry axis is z (∝ ε a² P₂ amplitude).
double l2_measure(const MaterialPoints& p) {
  const Vec3 c = centroid(p);
  double s = 0.0, m = 0.0;
  for (std::size_t q = 0; q < p.size(); ++q) {
    const Vec3 r = p.positions[q] - c;
    s += p.mass[q] * (r.z * r.z - 0.5 * (r.x * r.x + r.y * r.y));
    m += p.mass[q];
  }
  return s / m;
}

struct Oscillation {
  double period = 0.0;         // from the first two zero crossings of the l = 2 measure after t = 0
  double surface_drift = 0.0;  // max |E_s/E_s(0) − 1| over the run
  double volume_change = 0.0;
  std::size_t points = 0;
};

// Free l = 2 oscillation of a drop a = 1 started from the potential flow v = ε (x, y, −2z) on a
// sphere, Oh = 0.02, Δt = T_R/steps_per_period, 8 points per cell (docs/otm_mechanics.md).
Oscillation oscillate(double h, MassMatrix mass, int steps_per_period, double periods) {
  const auto mat = material::preset("iron");
  GeneratorSettings gs;
  gs.spacing = h;
  gs.points_per_edge = 2;
  gs.density = 1.0;
  gs.initial_temperature = 2000.0;
  const Body body = sphere_body({0, 0, 0}, 1.0);
  Discretisation d = generate(body, gs);
  TmSettings ts = drop_settings();
  ts.mass = mass;
  ThermoMechanicalSolver solver(d, mat, drop_parameters(0.02), ts);
  solver.detect_surface({}, body_surface_area(body), h / 2);
  const double eps = 0.03;
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3 x = d.nodes.positions[a];
    solver.velocities()[a] = eps * Vec3{x.x, x.y, -2.0 * x.z};
  }
  const double rayleigh = 2.0 * pi / std::sqrt(8.0);
  const double dt = rayleigh / steps_per_period;
  const double v0 = d.points.total_volume(), e0 = solver.surface_energy();
  Oscillation out;
  out.points = d.points.size();
  std::vector<double> crossings;
  double s_prev = l2_measure(d.points), t = 0.0;
  const int steps = static_cast<int>(std::ceil(periods * steps_per_period));
  for (int k = 0; k < steps && crossings.size() < 2; ++k) {
    solver.step(dt);
    t += dt;
    const double s = l2_measure(d.points);
    if (k > 0 && (s > 0) != (s_prev > 0)) crossings.push_back(t - dt * s / (s - s_prev));
    s_prev = s;
    out.surface_drift = std::max(out.surface_drift, std::abs(solver.surface_energy() / e0 - 1.0));
  }
  if (crossings.size() >= 2) out.period = crossings[1];  // zero crossings at T/2 and T
  out.volume_change = d.points.total_volume() / v0 - 1.0;
  std::printf(
      "[rayleigh] h = a/%.2g, %zu points, mass matrix %.0f, dt = T/%d: crossings %s, period %.4f "
      "(Rayleigh %.4f, %+.2f %%), surface energy drift %.2e, volume change %.2e\n",
      1.0 / h, out.points, static_cast<double>(mass), steps_per_period, crossings.size() == 2 ? "2" : "<2",
      out.period, rayleigh, 100 * (out.period / rayleigh - 1.0), out.surface_drift, out.volume_change);
  if (crossings.size() == 2)
    std::printf("[rayleigh] half periods %.4f %.4f\n", crossings[0], crossings[1] - crossings[0]);
  return out;
}

}  // namespace

TEST(OtmSurfaceTension, MassMatricesAndTheKineticEnergyOfALinearFlow) {
  // The cause of the long l = 2 period with lumped masses: for the linear field v = L x (the l = 2
  // potential flow), ½ Σ_a M_a |v_a|² = ½ Σ_p m_p [|L x_p|² + Σ_a N_a |L (x_a − x_p)|²]: the spread of the
  // LME functions adds inertia. The consistent and the affine mass give the points' ½ Σ_p m_p |L x_p|².
  const auto mat = material::preset("iron");
  const Body body = sphere_body({0, 0, 0}, 1.0);
  double exact = 0.0, ke[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    GeneratorSettings gs;
    gs.spacing = 0.5;
    gs.points_per_edge = 2;
    gs.density = 1.0;
    gs.initial_temperature = 2000.0;
    Discretisation d = generate(body, gs);
    TmSettings ts = drop_settings();
    ts.mass = static_cast<MassMatrix>(k);
    ThermoMechanicalSolver solver(d, mat, drop_parameters(0.02), ts);
    for (std::size_t a = 0; a < d.nodes.size(); ++a) {
      const Vec3 x = d.nodes.positions[a];
      solver.velocities()[a] = Vec3{x.x, x.y, -2.0 * x.z};
    }
    ke[k] = solver.kinetic_energy();
    if (k == 0) {
      exact = 0.0;
      for (std::size_t p = 0; p < d.points.size(); ++p) {
        const Vec3 x = d.points.positions[p];
        exact += 0.5 * d.points.mass[p] * norm2(Vec3{x.x, x.y, -2.0 * x.z});
      }
    }
  }
  std::printf(
      "[mass] kinetic energy of v = (x, y, -2z): points %.6f, lumped %.6f (%+.1f %%), consistent %.6f, "
      "affine %.6f\n",
      exact, ke[0], 100 * (ke[0] / exact - 1.0), ke[1], ke[2]);
  EXPECT_GT(ke[0] / exact - 1.0, 0.1);  // measured +21 % at h = a/2: the period is ~10 % long
  EXPECT_NEAR(ke[1] / exact, 1.0, 1e-12);
  EXPECT_NEAR(ke[2] / exact, 1.0, 1e-12);
}

TEST(OtmSurfaceTension, RayleighL2PeriodOfADrop) {
  // Rayleigh: ω² = l(l − 1)(l + 2) γ/(ρa³) = 8 for l = 2, T = 2π/√8 = 2.2214 (the viscous shift is
  // 0.06 % at Oh = 0.02). h = a/2, 8 points per cell (408 points), Δt = T/40 (backward Euler lengthens
  // the period by ≈ (ωΔt)²/3 = 0.8 %). Measured: affine mass 2.2263 (+0.22 %), consistent 2.2800
  // (+2.6 %, with spurious fringe-node motion), lumped 2.4826 (+11.8 %); h = a/2.5: +1.4 % (affine).
  const Oscillation o = oscillate(0.5, MassMatrix::affine, 40, 1.3);
  const double rayleigh = 2.0 * pi / std::sqrt(8.0);
  EXPECT_NEAR(o.period / rayleigh, 1.0, 0.02);
  EXPECT_LT(o.surface_drift, 0.02);           // measured 4.5e-3
  EXPECT_NEAR(o.volume_change, -2e-3, 1e-3);  // Laplace compression 2γ/(κ_l a)
}

TEST(OtmSurfaceTension, TwoDropsCoalesceToOneDropAtRest) {
  // scenarios/otm_two_droplets.toml in scaled units, run to rest: two drops a = 1, centres 1.6a apart,
  // h = a/2, 8 points per cell (728 points), Oh = 0.1, κ_l a/γ = 200, affine mass, Δt = 0.1, t = 12
  // (≈ 5 l = 2 periods of the merged drop). After t ≈ 4 surface points leave the hull of their
  // dragged nodes; re-seeding the nodes (TmSettings::reseed = on_failure) carries the run on. The
  // drop of the pair's volume has R = 2^{1/3} a (V/V_2)^{1/3} (V_2: two whole spheres; the lens overlap
  // makes it 0.94 % smaller than 2^{1/3} a). Nodes under 1 % of the mean nodal mass carry no unknowns
  // (with all active, Newton stalls on a fringe node at t ≈ 8–9, docs/theory.md §8). Measured: one
  // re-seeding, R from the moments +0.72 % of the merged sphere, axis ratio 1.0195, volume −0.80 % (the
  // Laplace compression 2γ/(κ_l R) = −0.80 %), kinetic energy 1.4e-3 of the surface energy; ≈ 12 s.
  const auto mat = material::preset("iron");
  Body two;
  two.spheres = {{{-0.8, 0, 0}, 1.0}, {{0.8, 0, 0}, 1.0}};
  GeneratorSettings gs;
  gs.spacing = 0.5;
  gs.points_per_edge = 2;
  gs.density = 1.0;
  gs.initial_temperature = 2000.0;
  Discretisation d = generate(two, gs);
  const std::size_t nodes0 = d.nodes.size();
  MechanicsParameters mp = drop_parameters(0.1);
  mp.liquid_bulk_modulus = 200.0;
  TmSettings ts = drop_settings();
  ts.mass = MassMatrix::affine;
  ts.residual_tolerance = 1e-10;
  ts.reseed = NodeReseeding::on_failure;
  ts.inactive_mass_fraction = 0.01;  // fringe nodes: Newton stalls on them near t ≈ 8–9 otherwise
  ThermoMechanicalSolver solver(d, mat, mp, ts);
  solver.detect_surface({}, body_surface_area(two), gs.spacing / 2);
  const double v0 = d.points.total_volume();
  const double r_merged = std::cbrt(2.0) * std::cbrt(v0 / (8.0 * pi / 3.0));
  // A step whose Newton fails is split in two (the state is untouched by a Newton failure), as the
  // otm_droplet runner does (time.max_halvings).
  int halvings = 0;
  const auto advance = [&](auto&& self, double dt, int depth) -> void {
    try {
      solver.step(dt);
    } catch (const TmStateError&) {
      throw;
    } catch (const Error&) {
      if (depth >= 3) throw;
      ++halvings;
      self(self, 0.5 * dt, depth + 1);
      self(self, 0.5 * dt, depth + 1);
    }
  };
  for (int k = 0; k < 120; ++k) advance(advance, 0.1, 0);
  std::printf("[coalescence to rest] %d halvings\n", halvings);
  const Eigen::Vector3d m = moments(d.points);
  const double r = std::sqrt(5.0 / 3.0 * m.sum()), dv = d.points.total_volume() / v0 - 1.0;
  const double axis = std::sqrt(m(2) / m(0)), ke = solver.kinetic_energy() / solver.surface_energy();
  std::printf(
      "[coalescence to rest] %zu points, %zu -> %zu nodes, %zu re-seedings: R from the moments %.5f (merged "
      "sphere %.5f, %+.2f %%; 2^(1/3) a = %.5f), axis ratio %.4f, volume %+.2f %% (Laplace %+.2f %%), "
      "E_k/E_s "
      "%.1e\n",
      d.points.size(), nodes0, d.nodes.size(), solver.reseed_count(), r, r_merged, 100 * (r / r_merged - 1.0),
      std::cbrt(2.0), axis, 100 * dv, -100 * 2.0 / (200.0 * r_merged), ke);
  EXPECT_GE(solver.reseed_count(), 1u);
  EXPECT_NEAR(r / r_merged, 1.0, 0.01);
  EXPECT_LT(axis, 1.03);
  EXPECT_NEAR(dv, -2.0 / (200.0 * r_merged), 2e-3);  // conserved but for the Laplace compression
  EXPECT_LT(std::abs(dv), 0.01);
  EXPECT_LT(ke, 2e-3);  // at rest
}
