// Heat balance of the thermo-mechanical OTM solver (otm/tm_solver.hpp, otm/tm_remap.cpp;
// docs/otm_mechanics.md "Remap after a rebuild", docs/theory.md): the enthalpy remap after an LME
// rebuild on moved nodes conserves the total enthalpy to rounding and keeps a step profile local (the
// far field unchanged to rounding; the former uniform shift of H moved every node); the structural
// heating goes with the c_p table (free thermal expansion: no structural heat; heating at fixed volume:
// the capacity is c_v = c_p − 9α²κΘ/ρ). Iron, 5 µm cells.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/mechanics.hpp"
#include "slmsim/otm/tm_solver.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

constexpr double kH = 5e-6;  // m

Discretisation box(int nx, int ny, int nz) {
  GeneratorSettings gs;
  gs.spacing = kH;
  gs.density = 7874.0;
  gs.initial_temperature = 300.0;
  return generate(box_body({0, 0, 0}, {nx * kH, ny * kH, nz * kH}), gs);
}

TmSettings thermal_settings() {
  TmSettings s;
  s.lme.gamma = 4.0;
  return s;
}

}  // namespace

TEST(OtmHeatBalance, RemapAfterARebuildIsLocalAndConservative) {
  // A bar at 1500 K for x < 7.5 h and 300 K beyond (a step across one cell), nodes displaced
  // non-affinely by up to 0.1 h (a prescribed step, commit()), LME functions rebuilt: the masses M_a
  // change. Points whose old and new supports lie on one side of the step have the same specific
  // enthalpy on both sets of functions, so their nodes must keep their temperatures; the total
  // enthalpy is conserved.
  const auto mat = material::preset("iron");
  auto d = box(16, 2, 2);
  ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), thermal_settings());
  const std::size_t nn = d.nodes.size();
  for (std::size_t a = 0; a < nn; ++a)
    d.nodes.temperature[a] = d.nodes.positions[a].x < 7.5 * kH ? 1500.0 : 300.0;
  const std::vector<double> t0 = d.nodes.temperature;
  const double s0 = solver.stored_heat();
  Eigen::VectorXd x = solver.predictor(1e-3);
  unsigned state = 12345u;
  const auto noise = [&] {
    state = state * 1664525u + 1013904223u;
    return (static_cast<double>(state >> 8) / 16777216.0 - 0.5) * 0.2 * kH;
  };
  for (std::size_t a = 0; a < nn; ++a)
    for (int i = 0; i < 3; ++i) x(4 * static_cast<Eigen::Index>(a) + i) = noise();
  solver.commit(1e-3, x);
  const double s1 = solver.stored_heat();
  // What the former uniform shift would have done: the mismatch with the temperatures kept, spread
  // over all nodes.
  double kept = 0.0, mass = 0.0;
  for (std::size_t a = 0; a < nn; ++a) {
    kept += solver.nodal_mass()[a] * mat.enthalpy(t0[a]);
    mass += solver.nodal_mass()[a];
  }
  const double dh_uniform = (s0 - kept) / mass;
  double far = 0.0, near = 0.0;
  for (std::size_t a = 0; a < nn; ++a) {
    const double x0 = d.nodes.reference_positions[a].x, change = std::abs(d.nodes.temperature[a] - t0[a]);
    if (x0 <= 2 * kH || x0 >= 13 * kH)
      far = std::max(far, change);
    else
      near = std::max(near, change);
  }
  std::printf(
      "[remap] mismatch with temperatures kept %.3e J (%.2e of the stored heat); uniform shift would move "
      "the cold far field by %.3e K; local remap: far field %.2e K, near the step %.3f K; enthalpy error "
      "%.2e\n",
      s0 - kept, (s0 - kept) / s0, dh_uniform / mat.specific_heat(300.0), far, near, (s1 - s0) / s0);
  ASSERT_GT(std::abs(s0 - kept), 1e-6 * s0);  // the rebuild does change the masses across the step
  EXPECT_LT(std::abs(s1 - s0), 1e-13 * s0);
  EXPECT_LT(far, 1e-9);
  EXPECT_GT(near, 1e-3);  // the mismatch is corrected where it arises
}

namespace {

// Uniform heating q (W/kg) of a 4-cell block over 4 steps of 1 µs; returns structural / absorbed and
// the mean temperature at the end.
double structural_fraction(bool constrained, double q, double& theta_end) {
  const auto mat = material::preset("iron");
  auto d = box(4, 4, 4);
  ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), thermal_settings());
  if (constrained)
    for (std::size_t a = 0; a < d.nodes.size(); ++a) solver.fix_displacement(a);
  std::vector<double> power(d.points.size());
  for (std::size_t p = 0; p < power.size(); ++p) power[p] = q * d.points.mass[p];
  for (int k = 0; k < 4; ++k) solver.step(1e-6, power);
  double s = 0.0, m = 0.0;
  for (std::size_t p = 0; p < d.points.size(); ++p) {
    s += d.points.mass[p] * d.points.temperature[p];
    m += d.points.mass[p];
  }
  theta_end = s / m;
  const auto& L = solver.ledger();
  EXPECT_LT(std::abs(L.imbalance()), 1e-10 * L.absorbed);
  return L.structural / L.absorbed;
}

}  // namespace

TEST(OtmHeatBalance, StructuralHeatingGoesWithTheCpTable) {
  // c_p (the material's table) is the capacity at constant pressure: a freely expanding body takes
  // it with no structural term (the former 3αΘU''J̇ alone took c_p − c_v out a second time, ≈ 1.8 % at
  // 300 K); at fixed volume the effective capacity is c_v = c_p − 9α²κΘ/ρ, so the structural term
  // puts 9α²κΘ/(ρ c_p) of the absorbed heat back into the temperature.
  const auto mat = material::preset("iron");
  const double q = 4.6e9;  // W/kg: ≈ 10 K per µs, 300 → 340 K
  double theta_free = 0.0, theta_fixed = 0.0;
  const double free = structural_fraction(false, q, theta_free);
  const double fixed = structural_fraction(true, q, theta_fixed);
  // Expected at fixed volume: with x = 9α²κ(Θ)Θ/(ρ c_p(Θ)) (E(Θ), c_p(Θ) of the tables, ν, α) the
  // absorbed heat is c_v ΔΘ = (1 − x) c_p ΔΘ and the structural term x c_p ΔΘ, so the ratio is
  // −x/(1 − x), averaged over the four step-end temperatures (backward Euler evaluates it there).
  const double nu = mat.poisson_ratio, alpha = mat.thermal_expansion;
  double expected = 0.0;
  for (int k = 1; k <= 4; ++k) {
    const double t = 300.0 + 0.25 * k * (theta_fixed - 300.0);
    const double kappa = mat.youngs_modulus(t) / (3.0 * (1.0 - 2.0 * nu));
    const double x = 9.0 * alpha * alpha * kappa * t / (7874.0 * mat.specific_heat(t));
    expected -= 0.25 * x / (1.0 - x);
  }
  std::printf(
      "[c_p] structural / absorbed: free expansion %.3e (to %.1f K), fixed volume %.5f (expected %.5f)\n",
      free, theta_free, fixed, expected);
  EXPECT_LT(std::abs(free), 2e-4);
  EXPECT_NEAR(fixed, expected, 0.015 * std::abs(expected));
}
