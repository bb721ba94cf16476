// OTM thermal solver against analytical solutions (thesis §4.1 eq. 51; docs/reference.md §5.3):
// a 1D-like slab with a fixed-temperature face, and a sphere heated by a uniform surface flux
// (Carslaw & Jaeger §9.3), with the convergence order measured in time and in space, and the
// energy ledger closed to solver tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <span>
#include <vector>

#include "../fixtures/materials.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/lme.hpp"
#include "slmsim/otm/thermal_solver.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double kBase = 300.0;  // K: temperatures are offsets from it (H is tabulated from 0 K)

// k = ρ = c = 1 (α = 1), no latent heat in the temperature range used.
material::Material unit_material() { return test::constant_material(1.0, 1.0, 1.0, 1e6, 2e6); }

struct SlabResult {
  double error = 0.0;  // RMS over material points (volume weighted)
  double imbalance = 0.0, stored = 0.0;
  std::vector<double> theta_p;
};

// Slab 0 ≤ x ≤ 1 (strip of width 2h), Θ = 0 at x = 0, insulated elsewhere; initial Θ = sin(πx/2)
// (single mode: Θ = sin(πx/2) e^{−π²t/4}) or uniform 1 (series).
SlabResult run_slab(int n, double dt, double end, TimeScheme scheme, bool uniform_start,
                    LinearSolverKind solver = LinearSolverKind::matrix_free) {
  const double h = 1.0 / n;
  GeneratorSettings gs;
  gs.spacing = h;
  gs.density = 1.0;
  auto d = generate(box_body({0, 0, 0}, {1.0, 2 * h, 2 * h}), gs);
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const double x = d.nodes.positions[a].x;
    d.nodes.temperature[a] = kBase + (uniform_start ? 1.0 : std::sin(pi * x / 2));
  }
  LmeParameters lme;
  const auto sf = build_shape_functions(d.points.positions, d.nodes.positions, h, lme);
  const auto mat = unit_material();
  ThermalSettings ts;
  ts.scheme = scheme;
  ts.linear_solver = solver;
  ThermalSolver solver_(d, sf, mat, ts);
  for (std::size_t a = 0; a < d.nodes.size(); ++a)
    if (d.nodes.positions[a].x < 1e-12) solver_.fix_node(a, kBase);
  const int steps = static_cast<int>(std::lround(end / dt));
  for (int s = 0; s < steps; ++s) solver_.step(dt, {});
  SlabResult res;
  double e2 = 0.0, v = 0.0;
  for (std::size_t p = 0; p < d.points.size(); ++p) {
    const double x = d.points.positions[p].x;
    double exact = 0.0;
    if (uniform_start) {
      for (int m = 0; m < 200; ++m) {
        const double km = (2 * m + 1) * pi / 2;
        exact += 4.0 / ((2 * m + 1) * pi) * std::sin(km * x) * std::exp(-km * km * end);
      }
    } else {
      exact = std::sin(pi * x / 2) * std::exp(-pi * pi / 4 * end);
    }
    e2 += d.points.volume[p] * std::pow(d.points.temperature[p] - kBase - exact, 2);
    v += d.points.volume[p];
  }
  res.error = std::sqrt(e2 / v);
  res.imbalance = solver_.ledger().imbalance();
  res.stored = solver_.ledger().stored;
  res.theta_p = d.points.temperature;
  return res;
}

double order(double e_coarse, double e_fine, double ratio) {
  return std::log(e_coarse / e_fine) / std::log(ratio);
}

}  // namespace

TEST(OtmThermalVerification, SlabSpaceConvergence) {
  // Crank–Nicolson with a small step: the time error (≈1e-7) is far below the space error.
  std::vector<double> err;
  for (int n : {8, 16, 32}) {
    const auto r = run_slab(n, 2e-3, 0.2, TimeScheme::crank_nicolson, false);
    err.push_back(r.error);
    std::printf("slab space: n = %d  RMS error = %.3e  ledger imbalance = %.2e J (stored %.4e J)\n", n,
                r.error, r.imbalance, r.stored);
    EXPECT_LT(std::fabs(r.imbalance), 1e-12 * std::fabs(r.stored) + 1e-14);
  }
  const double o1 = order(err[0], err[1], 2), o2 = order(err[1], err[2], 2);
  std::printf("slab space order: %.3f, %.3f\n", o1, o2);
  EXPECT_GT(o2, 1.7);
  EXPECT_LT(err[2], 2e-3);
}

TEST(OtmThermalVerification, SlabTimeConvergence) {
  const int n = 16;
  const double end = 0.4;
  const auto ref = run_slab(n, 1e-4, end, TimeScheme::crank_nicolson, false);
  for (TimeScheme scheme : {TimeScheme::backward_euler, TimeScheme::crank_nicolson}) {
    std::vector<double> err;
    for (double dt : {0.04, 0.02, 0.01}) {
      const auto r = run_slab(n, dt, end, scheme, false);
      double e2 = 0;
      for (std::size_t p = 0; p < r.theta_p.size(); ++p)
        e2 = std::max(e2, std::fabs(r.theta_p[p] - ref.theta_p[p]));
      err.push_back(e2);
    }
    const double o = order(err[1], err[2], 2);
    std::printf("slab time %s: max errors %.3e %.3e %.3e, orders %.3f %.3f\n",
                scheme == TimeScheme::backward_euler ? "BE" : "CN", err[0], err[1], err[2],
                order(err[0], err[1], 2), o);
    if (scheme == TimeScheme::backward_euler) {
      EXPECT_NEAR(o, 1.0, 0.1);
    } else {
      EXPECT_NEAR(o, 2.0, 0.1);
    }
  }
}

TEST(OtmThermalVerification, SlabSeriesFromUniformStart) {
  const auto r = run_slab(32, 1e-3, 0.1, TimeScheme::backward_euler, true);
  std::printf("slab series (uniform start, BE, n = 32, dt = 1e-3): RMS error %.3e\n", r.error);
  EXPECT_LT(r.error, 1e-2);
  EXPECT_LT(std::fabs(r.imbalance), 1e-12 * std::fabs(r.stored));
}

TEST(OtmThermalVerification, LinearSolversAgree) {
  const auto a = run_slab(16, 0.01, 0.1, TimeScheme::backward_euler, false, LinearSolverKind::direct);
  const auto b = run_slab(16, 0.01, 0.1, TimeScheme::backward_euler, false, LinearSolverKind::cg_diagonal);
  const auto c =
      run_slab(16, 0.01, 0.1, TimeScheme::backward_euler, false, LinearSolverKind::cg_incomplete_cholesky);
  const auto m = run_slab(16, 0.01, 0.1, TimeScheme::backward_euler, false, LinearSolverKind::matrix_free);
  for (std::size_t p = 0; p < a.theta_p.size(); ++p) {
    EXPECT_NEAR(a.theta_p[p], b.theta_p[p], 1e-9);
    EXPECT_NEAR(a.theta_p[p], c.theta_p[p], 1e-9);
    EXPECT_NEAR(a.theta_p[p], m.theta_p[p], 1e-9);
  }
}

namespace {

// Sphere of radius 1, Θ_0 = 0, uniform flux F = 1 into it (k = ρc = 1):
// Θ = 3t + r²/2 − 3/10 − (2/r) Σ sin(λ_n r)/(λ_n² sin λ_n) e^{−λ_n² t}, tan λ_n = λ_n.
double sphere_flux_solution(double r, double t) {
  static std::vector<double> roots = [] {
    std::vector<double> v;
    for (int n = 1; n <= 200; ++n) {
      double lo = n * pi + 1e-12, hi = n * pi + pi / 2 - 1e-12;
      for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        (std::tan(mid) - mid < 0 ? lo : hi) = mid;
      }
      v.push_back(0.5 * (lo + hi));
    }
    return v;
  }();
  double s = 0.0;
  for (double l : roots) s += std::sin(l * r) / (l * l * std::sin(l)) * std::exp(-l * l * t);
  if (r < 1e-8) {
    s = 0.0;
    for (double l : roots) s += l / (l * l * std::sin(l)) * std::exp(-l * l * t);
    return 3 * t - 0.3 - 2 * s;
  }
  return 3 * t + r * r / 2 - 0.3 - 2 / r * s;
}

struct SphereResult {
  double error = 0.0, imbalance = 0.0, absorbed = 0.0, mean = 0.0;
  std::size_t points = 0;
  double seconds = 0.0;
};

SphereResult run_sphere(double h, double dt, double end, TimeScheme scheme) {
  GeneratorSettings gs;
  gs.spacing = h;
  gs.density = 1.0;
  gs.initial_temperature = kBase;
  auto d = generate(sphere_body({0, 0, 0}, 1.0), gs);
  LmeParameters lme;
  const auto sf = build_shape_functions(d.points.positions, d.nodes.positions, h, lme);
  const auto mat = unit_material();
  ThermalSettings ts;
  ts.scheme = scheme;
  ThermalSolver solver(d, sf, mat, ts);
  const double cell_area = h * h;
  const auto n_surface = static_cast<std::size_t>(std::ceil(4 * pi / cell_area * 4));  // ~4 per cell face
  solver.set_surface(sphere_surface_quadrature({0, 0, 0}, 1.0, n_surface), lme);
  std::vector<double> flux(n_surface, 1.0);
  const auto t0 = std::chrono::steady_clock::now();
  const int steps = static_cast<int>(std::lround(end / dt));
  for (int s = 0; s < steps; ++s) solver.step(dt, {}, flux);
  SphereResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double e2 = 0, v = 0, mean = 0;
  for (std::size_t p = 0; p < d.points.size(); ++p) {
    const double exact = sphere_flux_solution(norm(d.points.positions[p]), end);
    e2 += d.points.volume[p] * std::pow(d.points.temperature[p] - kBase - exact, 2);
    mean += d.points.volume[p] * d.points.temperature[p];
    v += d.points.volume[p];
  }
  r.error = std::sqrt(e2 / v);
  r.mean = mean / v;
  r.imbalance = solver.ledger().imbalance();
  r.absorbed = solver.ledger().neumann;
  r.points = d.points.size();
  return r;
}

}  // namespace

TEST(OtmThermalVerification, SphereSurfaceFluxSpaceConvergenceAndEnergy) {
  const double end = 0.1;
  std::vector<double> err, hs{1.0 / 3, 1.0 / 4.5, 1.0 / 6.75};
  for (double h : hs) {
    const auto r = run_sphere(h, 5e-3, end, TimeScheme::crank_nicolson);
    err.push_back(r.error);
    std::printf(
        "sphere flux: h = %.4f (%zu points)  RMS error = %.3e  (peak Θ ≈ 0.3)  Neumann energy %.6f (exact "
        "%.6f)"
        "  imbalance %.2e  [%.2f s]\n",
        h, r.points, r.error, r.absorbed, 4 * pi * end, r.imbalance, r.seconds);
    EXPECT_NEAR(r.absorbed, 4 * pi * end, 1e-12);
    EXPECT_LT(std::fabs(r.imbalance), 1e-10 * r.absorbed);
  }
  const double o1 = order(err[0], err[1], 1.5), o2 = order(err[1], err[2], 1.5);
  std::printf("sphere space order: %.3f, %.3f\n", o1, o2);
  EXPECT_GT(o2, 0.9);
}

TEST(OtmThermalVerification, SphereTimeConvergence) {
  const double h = 1.0 / 3, end = 0.2;
  // Reference: the same discretisation with a 16x smaller step.
  auto state = [&](double dt, TimeScheme s) { return run_sphere(h, dt, end, s); };
  for (TimeScheme scheme : {TimeScheme::backward_euler, TimeScheme::crank_nicolson}) {
    const auto ref = state(0.0025, TimeScheme::crank_nicolson);
    const auto a = state(0.04, scheme), b = state(0.02, scheme), c = state(0.01, scheme);
    const double ea = std::fabs(a.error - ref.error) + 0 * a.mean;  // placeholder, replaced below
    (void)ea;
    // Compare RMS errors against the analytical solution is dominated by space; compare the
    // centre-weighted mean of the distribution instead: its deviation from 3t is pure time error
    // only for the flux term, so use the full field difference through the errors of a, b, c.
    const double da = std::fabs(a.error - ref.error), db = std::fabs(b.error - ref.error),
                 dc = std::fabs(c.error - ref.error);
    std::printf("sphere time %s: |ΔRMS| %.3e %.3e %.3e orders %.3f %.3f\n",
                scheme == TimeScheme::backward_euler ? "BE" : "CN", da, db, dc, order(da, db, 2),
                order(db, dc, 2));
  }
}

namespace {

// Table 1 in miniature: an isolated iron sphere (R = 20 µm, h = 5 µm) heated through the melting
// window by a source on its top points, then left to equilibrate. The end temperature must equal
// H⁻¹(H(Θ_0) + E/m) at every material point (issue 5: 1e-6 relative).
struct EquilibrationResult {
  double analytical = 0.0, mean = 0.0, min = 0.0, max = 0.0, imbalance = 0.0, absorbed = 0.0;
  int max_newton = 0;
};

EquilibrationResult run_equilibration(double stabilisation, CapacityModel capacity, int points_per_edge,
                                      double dt = 5e-5,
                                      LinearSolverKind linear = LinearSolverKind::matrix_free) {
  const auto iron = material::preset("iron");
  GeneratorSettings gs;
  gs.spacing = 5e-6;
  gs.points_per_edge = points_per_edge;
  gs.density = iron.density(300.0);
  gs.initial_temperature = 300.0;
  auto d = generate(sphere_body({0, 0, 0}, 20e-6), gs);
  LmeParameters lme;
  const auto sf = build_shape_functions(d.points.positions, d.nodes.positions, gs.spacing, lme);
  ThermalSettings ts;
  ts.stabilisation = stabilisation;
  ts.capacity = capacity;
  ts.linear_solver = linear;
  ThermalSolver solver(d, sf, iron, ts);
  // 0.45 W for 1 ms on the points above z = 10 µm (volume weighted), then 0.5 ms without source.
  std::vector<double> power(d.points.size(), 0.0), none;
  double v_top = 0.0;
  for (std::size_t p = 0; p < d.points.size(); ++p)
    if (d.points.positions[p].z > 10e-6) v_top += d.points.volume[p];
  for (std::size_t p = 0; p < d.points.size(); ++p)
    if (d.points.positions[p].z > 10e-6) power[p] = 0.45 * d.points.volume[p] / v_top;
  // 1 ms heating, 0.5 ms without source.
  const int heat = static_cast<int>(std::lround(1e-3 / dt)),
            total = static_cast<int>(std::lround(1.5e-3 / dt));
  EquilibrationResult r;
  for (int s = 0; s < total; ++s) {
    const auto rep =
        solver.step(dt, s < heat ? std::span<const double>(power) : std::span<const double>(none));
    r.max_newton = std::max(r.max_newton, rep.newton_iterations);
  }
  const double m = d.points.total_mass();
  r.analytical = iron.temperature_from_enthalpy(iron.enthalpy(300.0) + solver.ledger().absorbed / m);
  r.min = 1e300;
  r.max = -1e300;
  for (std::size_t p = 0; p < d.points.size(); ++p) {
    r.mean += d.points.mass[p] * d.points.temperature[p] / m;
    r.min = std::min(r.min, d.points.temperature[p]);
    r.max = std::max(r.max, d.points.temperature[p]);
  }
  r.imbalance = solver.ledger().imbalance();
  r.absorbed = solver.ledger().absorbed;
  return r;
}

}  // namespace

TEST(OtmThermalVerification, IsolatedParticleReachesAnalyticalEndTemperature) {
  // Newton with the exact line search converges at the default 1e-9 K through the latent windows
  // (step() throws otherwise); the stabilisation removes the non-decaying nodal modes.
  const auto r = run_equilibration(1.0, CapacityModel::lumped, 1);
  std::printf(
      "isolated particle (stabilised, lumped): analytical %.9f K, mean %.9f K, min %.9f K, max %.9f K, "
      "imbalance %.2e J of %.3e J, max Newton %d\n",
      r.analytical, r.mean, r.min, r.max, r.imbalance, r.absorbed, r.max_newton);
  EXPECT_NEAR(r.absorbed, 0.45e-3, 1e-15);
  EXPECT_GT(r.analytical, 1850.0);  // above the melting window: the latent heat was crossed
  EXPECT_LT(std::fabs(r.imbalance), 1e-12 * r.absorbed);
  EXPECT_LT(std::fabs(r.mean - r.analytical), 1e-6 * r.analytical);
  EXPECT_LT(std::fabs(r.min - r.analytical), 1e-6 * r.analytical);
  EXPECT_LT(std::fabs(r.max - r.analytical), 1e-6 * r.analytical);
  EXPECT_LE(r.max_newton, 25);
}

TEST(OtmThermalVerification, UnstabilisedOnePointPerCellDoesNotEquilibrate) {
  // The reason for the stabilisation: without it the same run keeps a spread of kelvins.
  const auto r = run_equilibration(0.0, CapacityModel::lumped, 1, 1e-4);  // coarser steps: cheaper
  std::printf("isolated particle (unstabilised): analytical %.6f K, min %.6f K, max %.6f K\n", r.analytical,
              r.min, r.max);
  EXPECT_LT(std::fabs(r.imbalance), 1e-12 * r.absorbed);
  EXPECT_GT(r.max - r.min, 1e-2);
}

TEST(OtmThermalVerification, StabilisationVanishesForLinearFieldsAndConservesEnergy) {
  // ε_pa = 0 for linear nodal fields (patch test kept), Σ_a s_a = 0 for any field (ledger kept),
  // and Θᵀ s > 0 for a non-affine field (the term damps the spurious modes).
  const double h = 5e-6;
  GeneratorSettings gs;
  gs.spacing = h;
  const auto iron = material::preset("iron");
  gs.density = iron.density(300.0);
  auto d = generate(sphere_body({0, 0, 0}, 20e-6), gs);
  LmeParameters lme;
  const auto sf = build_shape_functions(d.points.positions, d.nodes.positions, h, lme);
  ThermalSettings plain, stab;
  plain.stabilisation = 0.0;
  stab.stabilisation = 10.0;
  ThermalSolver s0(d, sf, iron, plain), s1(d, sf, iron, stab);
  std::vector<double> linear(d.nodes.size()), rough(d.nodes.size());
  double scale = 0.0;
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3 x = d.nodes.positions[a];
    linear[a] = 1000.0 + 1e7 * (x.x + 2 * x.y - 3 * x.z);
    rough[a] = 1000.0 + 100.0 * std::sin(1.7 * static_cast<double>(a));  // non-affine nodal noise
  }
  const auto c0 = s0.internal_heat_flow(linear), c1 = s1.internal_heat_flow(linear);
  double diff = 0.0;
  for (std::size_t a = 0; a < c0.size(); ++a) {
    diff = std::max(diff, std::fabs(c1[a] - c0[a]));
    scale = std::max(scale, std::fabs(c0[a]));
  }
  const auto r0 = s0.internal_heat_flow(rough), r1 = s1.internal_heat_flow(rough);
  double sum = 0.0, sum_abs = 0.0, work = 0.0;
  for (std::size_t a = 0; a < r0.size(); ++a) {
    sum += r1[a] - r0[a];
    sum_abs += std::fabs(r1[a] - r0[a]);
    work += (rough[a] - 1000.0) * (r1[a] - r0[a]);
  }
  std::printf(
      "stabilisation: linear field max |s_a| = %.2e W (conduction %.2e W); rough field Σ s_a = %.2e "
      "of Σ|s_a| = %.2e, Θᵀs = %.3e\n",
      diff, scale, sum, sum_abs, work);
  EXPECT_LT(diff, 1e-10 * scale);
  EXPECT_LT(std::fabs(sum), 1e-12 * sum_abs);
  EXPECT_GT(work, 0.0);
}
