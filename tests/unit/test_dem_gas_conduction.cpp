// Unit tests of the issue-18 heat paths of the thermal DEM: gas-phase conduction between spheres and
// between a sphere and a plane (dem/gas_conduction.hpp), isothermal plates (substrate, lid), and
// radiation of an isolated sphere through ThermalModel (the flux law of surface/surface_physics.hpp).
// Oracles: numerical quadrature of the column integral, the series identity pair = 2 × plane, the
// trapezoidal decay factor of a two-body exchange, and the closed-form radiative cooling time.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "../fixtures/materials.hpp"
#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/dem/thermal.hpp"
#include "slmsim/surface/surface_physics.hpp"

using namespace slmsim;
using namespace slmsim::dem;
using test::constant_material;

namespace {

// Composite Simpson rule on [a, b] with n (even) intervals.
double simpson(const std::function<double(double)>& f, double a, double b, int n) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f(a + i * h);
  return s * h / 3.0;
}

}  // namespace

TEST(DemGasConduction, PairConductanceMatchesTheColumnIntegralOfEqualSpheres) {
  // Equal spheres: gap(ρ) = d − 2√(R² − ρ²) exactly, columns from the contact edge to the envelopes.
  const double r = 20e-6, kg = 0.0177, jump = 0.4e-6, delta = 0.4;
  for (double s : {-0.02 * r, -1e-3 * r, 0.0, 0.05e-6, 1e-6, 0.1 * r, 0.5 * r}) {
    const double d = 2 * r + s;
    const double rho0 = s < 0 ? std::sqrt(r * r - 0.25 * d * d) : 0.0;
    const double rhoc = std::sqrt(std::min(r * r, (1 + delta) * (1 + delta) * r * r - 0.25 * d * d));
    const auto f = [&](double rho) {
      return 2 * constants::pi * rho * kg / (d - 2 * std::sqrt(std::max(r * r - rho * rho, 0.0)) + jump);
    };
    const double quad = simpson(f, rho0, rhoc, 400000);
    EXPECT_NEAR(gas_conductance_pair(r, r, d, kg, jump, delta), quad, 1e-6 * quad) << "gap " << s;
  }
  // The envelopes part at s = 2δR: no conductance beyond, and it vanishes continuously.
  EXPECT_EQ(gas_conductance_pair(r, r, 2 * r + 2 * delta * r * 1.0001, kg, jump, delta), 0.0);
  EXPECT_LT(gas_conductance_pair(r, r, 2 * r + 2 * delta * r * 0.999, kg, jump, delta),
            1e-3 * gas_conductance_pair(r, r, 2 * r, kg, jump, delta));
  EXPECT_GT(gas_reach(r, delta), 2 * delta * r * 0.9999);
}

TEST(DemGasConduction, PlaneConductanceMatchesItsIntegralAndHalvesThePair) {
  const double r = 30e-6, kg = 0.0259, jump = 0.3e-6, delta = 0.4;
  for (double h : {0.98 * r, r, r + 0.2e-6, 1.2 * r}) {
    const double rho0 = h < r ? std::sqrt(r * r - h * h) : 0.0;
    const double rhoc = std::sqrt(std::min(r * r, (1 + delta) * (1 + delta) * r * r - h * h));
    const auto f = [&](double rho) {
      return 2 * constants::pi * rho * kg / (h - std::sqrt(std::max(r * r - rho * rho, 0.0)) + jump);
    };
    const double quad = simpson(f, rho0, rhoc, 400000);
    EXPECT_NEAR(gas_conductance_plane(r, h, kg, jump, delta), quad, 1e-6 * quad) << h;
    // Two equal spheres at 2h conduct as two sphere-plane halves in series (each with half the jump).
    EXPECT_NEAR(gas_conductance_pair(r, r, 2 * h, kg, 2 * jump, delta),
                0.5 * gas_conductance_plane(r, h, kg, jump, delta), 1e-9 * quad);
  }
}

TEST(DemGasConduction, RarefactionLowersTheConductanceNearContact) {
  // At contact, H ≈ π k_g R ln(R/ℓ) for ℓ ≪ R: halving the pressure doubles ℓ and lowers H; the jump
  // length of argon at 300 K and 1 atm follows from λ ≈ 70 nm (Smoluchowski with α = 0.8:
  // ℓ = 2 · 1.5 · 1.25 · λ / 0.67 = 5.6 λ).
  const GasProperties ar = GasProperties::of(GasKind::argon), n2 = GasProperties::of(GasKind::nitrogen);
  EXPECT_NEAR(ar.mean_free_path(300.0, 101325.0), 70e-9, 3e-9);
  EXPECT_NEAR(n2.mean_free_path(300.0, 101325.0), 66e-9, 3e-9);
  EXPECT_NEAR(ar.jump_length(300.0, 101325.0, 0.8) / ar.mean_free_path(300.0, 101325.0),
              2 * 1.5 * 1.25 / 0.67, 1e-12);
  EXPECT_NEAR(ar.mean_free_path(300.0, 0.5 * 101325.0), 2 * ar.mean_free_path(300.0, 101325.0), 1e-15);
  const double r = 20e-6;
  const double h1 = gas_conductance_pair(r, r, 2 * r, 0.0177, ar.jump_length(300, 101325, 0.8), 0.4);
  const double h2 = gas_conductance_pair(r, r, 2 * r, 0.0177, ar.jump_length(300, 101325 / 100.0, 0.8), 0.4);
  EXPECT_LT(h2, 0.5 * h1);  // 1 kPa: ℓ ≈ 40 µm > R, the near-contact gas conducts far less
  // Conductivity of the gases at 300 K (VDI Heat Atlas / Incropera tables: argon 0.0177, N₂ 0.0259).
  EXPECT_NEAR(ar.conductivity(300.0), 0.0177, 1e-12);
  EXPECT_NEAR(ar.conductivity(1000.0), 0.0427, 0.002);
  EXPECT_NEAR(n2.conductivity(1000.0), 0.0667, 0.002);
}

TEST(DemGasConduction, TwoSeparatedParticlesExchangeHeatThroughTheGasOnly) {
  // A 2 µm gap: no solid contact; ΔΘ decays by the trapezoidal factor with H_gas at the mean
  // temperature (constant here: equal capacities keep the mean fixed).
  const material::Material m = constant_material(500.0, 15.0);
  const double r = 25e-6, gap = 2e-6;
  ThermalParameters prm;
  prm.law = ConductanceLaw::batchelor_obrien;
  prm.gas.enabled = true;
  Particles p;
  p.add({0, 0, 0}, r, 8000.0, 200e9, 0.3, 0, false, 400.0);
  p.add({2 * r + gap, 0, 0}, r, 8000.0, 200e9, 0.3, 0, false, 300.0);
  ThermalModel model(prm, {m});
  model.initialise(p);
  const GasProperties ar = GasProperties::of(GasKind::argon);
  const double hg = gas_conductance_pair(r, r, 2 * r + gap, ar.conductivity(350.0),
                                         ar.jump_length(350.0, 101325.0, 0.8), 0.4);
  ASSERT_GT(hg, 0.0);
  const double c = p.mass[0] * 500.0, lambda = 2 * hg / c, dt = 0.02 / lambda;
  const std::vector<double> power(2, 0.0);
  const int steps = 100;
  for (int s = 0; s < steps; ++s) model.step(p, power, dt);
  const double g = (1 - 0.5 * lambda * dt) / (1 + 0.5 * lambda * dt);
  EXPECT_NEAR((p.temperature[0] - p.temperature[1]) / 100.0, std::pow(g, steps), 1e-8);
  EXPECT_NEAR(0.5 * (p.temperature[0] + p.temperature[1]), 350.0, 1e-8);
  EXPECT_NEAR(model.ledger().balance_error(), 0.0, 1e-12 * std::abs(model.ledger().stored));
  // Without the gas the two do not exchange heat at all.
  prm.gas.enabled = false;
  ThermalModel dry(prm, {m});
  Particles q = p;
  dry.initialise(q);
  const double before = q.temperature[0];
  dry.step(q, power, dt);
  EXPECT_NEAR(q.temperature[0], before, 1e-9);
}

TEST(DemGasConduction, ParticleCoolsIntoAnIsothermalPlate) {
  // One sphere resting on a substrate at 300 K with an overlap of 0.5 % of r: H = 4a k k_p/(k + k_p)
  // (Batchelor–O'Brien with the plate as an infinite sphere) plus the gas lens; ΔΘ decays by the
  // trapezoidal factor, and the ledger books the heat as the plate's.
  const material::Material m = constant_material(500.0, 15.0);
  const double r = 25e-6, h = r - 0.005 * r;
  for (bool gas : {false, true}) {
    ThermalParameters prm;
    prm.law = ConductanceLaw::batchelor_obrien;
    prm.gas.enabled = gas;
    prm.plates.push_back({0.0, true, 300.0, 30.0});
    Particles p;
    p.add({0, 0, h}, r, 8000.0, 200e9, 0.3, 0, false, 500.0);
    ThermalModel model(prm, {m});
    model.initialise(p);
    const double a = std::sqrt(r * r - h * h);
    double hp = 4 * a * 15.0 * 30.0 / 45.0;
    // the gas lens at the mean of particle and plate temperatures changes as the particle cools;
    // test the pure-contact case exactly and the gas case through its ledger and direction only.
    const GasProperties ar = GasProperties::of(GasKind::argon);
    const double hg =
        gas_conductance_plane(r, h, ar.conductivity(400.0), ar.jump_length(400.0, 101325.0, 0.8), 0.4);
    if (gas) hp += hg;
    const double c = p.mass[0] * 500.0, lambda = hp / c, dt = 0.01 / lambda;
    const std::vector<double> power(1, 0.0);
    model.step(p, power, dt);
    const double g = (1 - 0.5 * lambda * dt) / (1 + 0.5 * lambda * dt);
    // First step: H_gas is taken at the step's start, the mean of 500 K and 300 K, as computed here.
    EXPECT_NEAR((p.temperature[0] - 300.0) / 200.0, g, 1e-12) << gas;
    for (int s = 0; s < 50; ++s) model.step(p, power, dt);
    EXPECT_LT(p.temperature[0], 500.0);
    EXPECT_GT(p.temperature[0], 300.0);
    const auto& L = model.ledger();
    EXPECT_NEAR(L.plates, L.stored - L.initial_stored, 1e-12 * std::abs(L.stored));
    EXPECT_NEAR(model.plate_energy(0), L.plates, 1e-12 * std::abs(L.plates));
    EXPECT_LT(model.plate_power(0), 0.0);  // heat flows into the plate
    EXPECT_NEAR(L.balance_error(), 0.0, 1e-12 * std::abs(L.stored));
  }
}

TEST(DemGasConduction, IsolatedSphereCoolsAlongTheLumpedRadiationSolution) {
  // Radiation alone from the whole sphere (4πR², h = 0): the elapsed time at the end must equal the
  // closed-form t(Θ) of C dΘ/dt = −εσA(Θ⁴ − Θ_a⁴) (surface::radiative_cooling_time).
  const material::Material m = constant_material(500.0, 15.0);
  const double r = 50e-6, eps = 0.4, ta = 300.0, t0 = 2000.0;
  ThermalParameters prm;
  prm.surface.enabled = true;
  prm.surface.convection_coefficient = 0.0;
  prm.surface.emissivity = eps;
  prm.surface.ambient_temperature = ta;
  prm.surface.area = LossArea::sphere;
  Particles p;
  p.add({0, 0, 0}, r, 8000.0, 200e9, 0.3, 0, false, t0);
  ThermalModel model(prm, {m});
  model.initialise(p);
  const double c = p.mass[0] * 500.0, area = 4 * constants::pi * r * r;
  const std::vector<double> power(1, 0.0);
  const double dt = 2e-4;
  const int steps = 3000;  // 0.6 s: from 2000 K to about 1100 K
  for (int s = 0; s < steps; ++s) model.step(p, power, dt);
  const double elapsed = steps * dt;
  const double exact = surface::radiative_cooling_time(c, eps, area, ta, t0, p.temperature[0]);
  EXPECT_LT(p.temperature[0], 1200.0);
  EXPECT_NEAR(exact / elapsed, 1.0, 2e-5);  // trapezoidal, second order: measured error below
  const auto& L = model.ledger();
  EXPECT_NEAR(L.surface_loss, -(L.stored - L.initial_stored), 1e-12 * std::abs(L.stored));
  // The projected area (πR²) of the default radiates a quarter as much.
  prm.surface.area = LossArea::top_projection;
  ThermalModel quarter(prm, {m});
  Particles q;
  q.add({0, 0, 0}, r, 8000.0, 200e9, 0.3, 0, false, t0);
  quarter.initialise(q);
  for (int s = 0; s < steps; ++s) quarter.step(q, power, dt);
  EXPECT_NEAR(surface::radiative_cooling_time(c, eps, area / 4, ta, t0, q.temperature[0]) / elapsed, 1.0,
              2e-5);
}

TEST(DemGasConduction, LedgerClosesWithEveryHeatPath) {
  // A small pile on a substrate under a lid, heated, with gas, losses, plates and contacts.
  const material::Material m = constant_material(500.0, 15.0);
  ThermalParameters prm;
  prm.law = ConductanceLaw::batchelor_obrien;
  prm.gas.enabled = true;
  prm.gas.gas = GasKind::nitrogen;
  prm.surface.enabled = true;
  prm.surface.ambient_temperature = 290.0;  // below the pile: a loss
  prm.plates.push_back({0.0, true, 300.0, 15.0});
  prm.plates.push_back({71e-6, false, 350.0, 15.0});
  Particles p;
  const double r = 20e-6;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      p.add({i * 39.5e-6, j * 39.5e-6, 19.9e-6}, r, 8000.0, 200e9, 0.3, 0, false, 300.0 + 10 * i);
      p.add({i * 39.5e-6 + 19.8e-6, j * 39.5e-6 + 19.8e-6, 19.9e-6 + 30e-6}, r, 8000.0, 200e9, 0.3, 0, false,
            320.0);
    }
  ThermalModel model(prm, {m});
  model.initialise(p);
  std::vector<double> power(p.size(), 0.0);
  power[4] = 0.05;
  for (int s = 0; s < 200; ++s) model.step(p, power, 2e-6);
  const auto& L = model.ledger();
  EXPECT_GT(std::abs(L.plates), 0.0);
  EXPECT_GT(L.surface_loss, 0.0);
  EXPECT_NEAR(model.plate_energy(0) + model.plate_energy(1), L.plates, 1e-9 * std::abs(L.absorbed));
  EXPECT_NEAR(L.balance_error(), 0.0, 1e-12 * L.absorbed);
  // With an external list that misses the gas reach, the step refuses.
  spatial::VerletList tight;
  tight.build(p.position, p.radius, p.free_count, 0.0);
  EXPECT_THROW(model.step(p, tight, power, 2e-6), Error);
}

TEST(DemGasConduction, ParameterChecks) {
  ThermalParameters prm;
  prm.gas.accommodation = 0.0;
  EXPECT_THROW(prm.validate(), Error);
  prm.gas.accommodation = 0.8;
  prm.gas.pressure = -1.0;
  EXPECT_THROW(prm.validate(), Error);
  prm.gas.pressure = 101325.0;
  prm.plates.push_back({0.0, true, -5.0, 10.0});
  EXPECT_THROW(prm.validate(), Error);
}
