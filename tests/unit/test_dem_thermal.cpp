// Unit tests of the thermal DEM (src/slmsim/dem/thermal.hpp, conduction.hpp):
// conductance laws against hand values (docs/reference.md §3.5), parameter checks, the stable-step
// guard, phases and vaporisation, surface losses (§3.7) and the temperature-dependent stiffness.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "../fixtures/materials.hpp"
#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/dem/thermal.hpp"

using namespace slmsim;
using namespace slmsim::dem;
using test::constant_material;

namespace {

// Two spheres on the x axis with overlap δ.
Particles pair(double r1, double r2, double overlap, double t1, double t2, double rho = 8000.0) {
  Particles p;
  p.add({0, 0, 0}, r1, rho, 200e9, 0.3, 0, false, t1);
  p.add({r1 + r2 - overlap, 0, 0}, r2, rho, 200e9, 0.3, 0, false, t2);
  return p;
}

}  // namespace

TEST(DemThermalConductance, HandValuesFromPhysicsReference) {
  // docs/reference.md §3.5: Fe, R = 25 µm, δ = 0.01 R, k = 80 W/(m K).
  const double r = 25e-6, d = 2 * r - 0.01 * r, k = 80.0;
  const double a_geo = std::sqrt(contact_radius_squared(ContactRadiusModel::intersection, r, r, d));
  const double a_hertz = std::sqrt(contact_radius_squared(ContactRadiusModel::hertz, r, r, d));
  EXPECT_NEAR(a_geo, 2.497e-6, 0.0005e-6);
  EXPECT_NEAR(a_hertz, 1.768e-6, 0.0005e-6);
  // Exact closed forms: a_geo² = R δ − δ²/4 for equal spheres, a_Hertz² = R δ/2.
  const double delta = 2 * r - d;
  EXPECT_NEAR(a_geo * a_geo, r * delta - 0.25 * delta * delta, 1e-12 * a_geo * a_geo);
  EXPECT_NEAR(a_hertz * a_hertz, 0.5 * r * delta, 1e-12 * a_hertz * a_hertz);

  const auto I = ContactRadiusModel::intersection;
  const double h_bo = contact_conductance(ConductanceLaw::batchelor_obrien, I, r, r, d, k, k);
  const double h_lg = contact_conductance(ConductanceLaw::liggghts, I, r, r, d, k, k);
  const double h_rod = contact_conductance(ConductanceLaw::thesis, I, r, r, d, k, k);
  // docs/reference.md §3.5 quotes three digits (H_BO = 3.9950e-4 exactly): 0.2 % tolerance.
  EXPECT_NEAR(h_bo, 4.00e-4, 0.002 * 4.00e-4);
  EXPECT_NEAR(h_lg, 7.08e-4, 0.002 * 7.08e-4);
  EXPECT_NEAR(h_rod, 3.15e-5, 0.002 * 3.15e-5);
  EXPECT_NEAR(h_bo, 2 * k * a_geo, 1e-12 * h_bo);
  EXPECT_NEAR(h_lg, 2 * k * std::sqrt(constants::pi) * a_geo, 1e-12 * h_lg);
  EXPECT_NEAR(h_rod, k * constants::pi * a_geo * a_geo / d, 1e-12 * h_rod);
  // Hertz radius: H_BO with a_Hertz.
  EXPECT_NEAR(contact_conductance(ConductanceLaw::batchelor_obrien, ContactRadiusModel::hertz, r, r, d, k, k),
              2 * k * a_hertz, 1e-12);
}

TEST(DemThermalConductance, UnequalSpheresAndConductivities) {
  const double ri = 20e-6, rj = 35e-6, d = 53e-6;
  const auto I = ContactRadiusModel::intersection;
  // The intersection circle is the same seen from i or j (eq. 40 with i ↔ j).
  EXPECT_NEAR(contact_radius_squared(I, ri, rj, d), contact_radius_squared(I, rj, ri, d), 1e-24);
  // Hand value: l_i = ½(d − (r_j² − r_i²)/d), a² = r_i² − l_i².
  const double li = 0.5 * (d - (rj * rj - ri * ri) / d);
  EXPECT_NEAR(contact_radius_squared(I, ri, rj, d), ri * ri - li * li, 1e-24);
  // Batchelor–O'Brien: resistances 1/(4 k a) in series.
  const double ki = 20.0, kj = 60.0, a = std::sqrt(ri * ri - li * li);
  const double h = contact_conductance(ConductanceLaw::batchelor_obrien, I, ri, rj, d, ki, kj);
  EXPECT_NEAR(1.0 / h, 1.0 / (4 * ki * a) + 1.0 / (4 * kj * a), 1e-9 / h);
  // Thesis: arithmetic mean of the two conductivities (eq. 38, K_ij).
  EXPECT_NEAR(contact_conductance(ConductanceLaw::thesis, I, ri, rj, d, ki, kj),
              0.5 * (ki + kj) * constants::pi * a * a / d, 1e-15);
  // Symmetric in (i, j) up to rounding (each pair is evaluated once, so fluxes stay antisymmetric).
  for (auto law : {ConductanceLaw::thesis, ConductanceLaw::batchelor_obrien, ConductanceLaw::liggghts}) {
    const double hij = contact_conductance(law, I, ri, rj, d, ki, kj);
    EXPECT_NEAR(hij, contact_conductance(law, I, rj, ri, d, kj, ki), 1e-13 * hij);
  }
}

TEST(DemThermalConductance, ZeroWhenApartOrTouching) {
  for (auto law : {ConductanceLaw::thesis, ConductanceLaw::batchelor_obrien, ConductanceLaw::liggghts})
    for (auto model : {ContactRadiusModel::intersection, ContactRadiusModel::hertz}) {
      EXPECT_EQ(contact_conductance(law, model, 1e-5, 2e-5, 1e-5 + 2e-5, 50, 50), 0.0);  // touching: δ = 0
      EXPECT_EQ(contact_conductance(law, model, 1e-5, 2e-5, 3.1e-5, 50, 50), 0.0);
      EXPECT_GT(contact_conductance(law, model, 1e-5, 2e-5, 2.99e-5, 50, 50), 0.0);
    }
}

TEST(DemThermalParameters, BadValuesThrow) {
  const auto bad = [](auto edit) {
    ThermalParameters p;
    edit(p);
    EXPECT_THROW(ThermalModel(p, {constant_material()}), Error);
  };
  bad([](ThermalParameters& p) { p.tolerance = 0.0; });
  bad([](ThermalParameters& p) { p.tolerance = std::nan(""); });
  bad([](ThermalParameters& p) { p.max_iterations = 0; });
  bad([](ThermalParameters& p) { p.stability_limit = 1.5; });
  bad([](ThermalParameters& p) { p.stability_limit = 0.0; });
  bad([](ThermalParameters& p) { p.neighbour_skin = -1e-6; });
  bad([](ThermalParameters& p) { p.surface.convection_coefficient = -1.0; });
  bad([](ThermalParameters& p) { p.surface.emissivity = 1.2; });
  bad([](ThermalParameters& p) { p.surface.ambient_temperature = -5.0; });
  EXPECT_THROW(ThermalModel(ThermalParameters{}, {}), Error);

  ThermalModel model(ThermalParameters{}, {constant_material()});
  Particles p = pair(25e-6, 25e-6, 0.25e-6, 400, 300);
  model.initialise(p);
  const std::vector<double> power{0.0, 0.0};
  EXPECT_THROW(model.step(p, power, 0.0), Error);
  EXPECT_THROW(model.step(p, power, -1e-6), Error);
  EXPECT_THROW(model.step(p, std::vector<double>{1.0}, 1e-7), Error);        // one value per particle
  EXPECT_THROW(model.step(p, std::vector<double>{-1.0, 0.0}, 1e-7), Error);  // negative source
  EXPECT_THROW(model.step(p, std::vector<double>{std::nan(""), 0.0}, 1e-7), Error);
  Particles q = p;
  q.material[1] = 3;  // no such material
  EXPECT_THROW(model.step(q, power, 1e-7), Error);
  EXPECT_THROW(model.initialise(q), Error);
  // A neighbour list built for another particle count.
  spatial::VerletList list;
  Particles three = p;
  three.add({1e-3, 0, 0}, 25e-6, 8000, 200e9, 0.3, 0, false, 300);
  list.build(three.position, three.radius, three.free_count, 0.0);
  EXPECT_THROW(model.step(p, list, power, 1e-7), Error);
  // Surface flags of the wrong size.
  ThermalParameters with_losses;
  with_losses.surface.enabled = true;
  ThermalModel lossy(with_losses, {constant_material()});
  lossy.initialise(p);
  EXPECT_THROW(lossy.step(p, power, 1e-7, std::vector<std::uint8_t>{1}), Error);
}

TEST(DemThermalStability, EstimateAndGuard) {
  ThermalParameters prm;
  prm.law = ConductanceLaw::batchelor_obrien;
  const auto mat = constant_material(500.0, 50.0);
  ThermalModel model(prm, {mat});
  const double r1 = 25e-6, r2 = 15e-6;
  Particles p = pair(r1, r2, 0.3e-6, 400, 300);
  model.initialise(p);
  spatial::VerletList list;
  list.build(p.position, p.radius, p.free_count, 0.0);
  const double h = contact_conductance(prm.law, prm.contact_radius, r1, r2, r1 + r2 - 0.3e-6, 50, 50);
  const double c2 = p.mass[1] * 500.0;  // the smaller particle limits
  const StabilityEstimate est = model.stable_time_step(p, list);
  EXPECT_EQ(est.limiting_particle, 1u);
  EXPECT_NEAR(est.critical_time_step, c2 / h, 1e-12 * c2 / h);
  EXPECT_NO_THROW(model.check_time_step(p, list, 0.9 * c2 / h));
  EXPECT_THROW(model.check_time_step(p, list, 1.1 * c2 / h), Error);

  // The step itself refuses, with a physics error, and leaves the particles unchanged.
  const std::vector<double> power{0.0, 0.0};
  const Particles before = p;
  try {
    model.step(p, list, power, 1.1 * c2 / h);
    FAIL() << "expected a stability error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::physics);
    EXPECT_NE(std::string(e.what()).find("too large"), std::string::npos) << e.what();
  }
  EXPECT_EQ(p.enthalpy, before.enthalpy);
  EXPECT_EQ(p.temperature, before.temperature);
  // Allowed step: runs, and the report's stability number is Δt ΣH/C.
  const ThermalStepReport rep = model.step(p, list, power, 0.5 * c2 / h);
  EXPECT_NEAR(rep.stability_number, 0.5, 1e-12);
  EXPECT_EQ(rep.contacts, 1u);
  EXPECT_GE(rep.iterations, 2);

  // Too few iterations for the tolerance: a clear error.
  ThermalParameters strict = prm;
  strict.max_iterations = 1;
  strict.tolerance = 1e-14;
  ThermalModel impatient(strict, {mat});
  Particles q = pair(r1, r2, 0.3e-6, 400, 300);
  impatient.initialise(q);
  EXPECT_THROW(impatient.step(q, list, power, 0.5 * c2 / h), Error);
}

TEST(DemThermalStates, PhasesFromEnthalpyAndVaporisedRemoval) {
  const auto iron = material::preset("iron");
  ThermalModel model(ThermalParameters{}, {iron});
  Particles p;
  const std::vector<double> temps{300.0, iron.melting_temperature, 2500.0, iron.boiling_temperature, 300.0};
  for (std::size_t i = 0; i < temps.size(); ++i)
    p.add({1e-3 * static_cast<double>(i), 0, 0}, 25e-6, 7874, 211e9, 0.29, 0, false, temps[i]);
  model.initialise(p);
  EXPECT_EQ(p.state[0], static_cast<std::uint8_t>(material::Phase::solid));
  EXPECT_EQ(p.state[1], static_cast<std::uint8_t>(material::Phase::melting));
  EXPECT_EQ(p.state[2], static_cast<std::uint8_t>(material::Phase::liquid));
  EXPECT_EQ(p.state[3], static_cast<std::uint8_t>(material::Phase::evaporating));
  // Particle 3 gets the energy to pass full vaporisation within one step.
  const double dt = 1e-6;
  const double need = p.mass[3] * (iron.vaporised_enthalpy() - p.enthalpy[3]);
  std::vector<double> power(p.size(), 0.0);
  power[3] = 1.5 * need / dt;
  const ThermalStepReport rep = model.step(p, power, dt);
  EXPECT_EQ(rep.vaporised, 1u);
  EXPECT_EQ(p.state[3], static_cast<std::uint8_t>(material::Phase::vapour));
  const PhaseCounts counts = model.phase_counts(p);
  EXPECT_EQ(counts.solid, 2u);
  EXPECT_EQ(counts.melting, 1u);
  EXPECT_EQ(counts.liquid, 1u);
  EXPECT_EQ(counts.vapour, 1u);
  EXPECT_DOUBLE_EQ(p.absorbed_energy[3], power[3] * dt);
  const double m_h = p.mass[3] * p.enthalpy[3];
  const std::int32_t removed_id = p.id[3];
  const RemovalReport r = model.remove_vaporised(p);
  EXPECT_EQ(r.count, 1u);
  EXPECT_DOUBLE_EQ(r.energy, m_h);
  EXPECT_EQ(p.size(), 4u);
  for (auto id : p.id) EXPECT_NE(id, removed_id);
  EXPECT_DOUBLE_EQ(model.ledger().carried_away, m_h);
  EXPECT_NEAR(model.ledger().balance_error(), 0.0, 1e-12 * model.ledger().absorbed);
  // The model's own list follows the new particle count.
  EXPECT_NO_THROW(model.step(p, std::vector<double>(p.size(), 0.0), dt));
}

TEST(DemThermalSurface, TopLayerFlags) {
  Particles p;
  const double r = 25e-6;
  p.add({0, 0, r}, r, 8000, 200e9, 0.3, 0, false, 300);              // 0: under 1
  p.add({0, 0, 3 * r - 1e-7}, r, 8000, 200e9, 0.3, 0, false, 300);   // 1: on top of 0
  p.add({2 * r, 0, r}, r, 8000, 200e9, 0.3, 0, false, 300);          // 2: beside 0, free above
  p.add({0.5 * r, 3 * r, r}, r, 8000, 200e9, 0.3, 0, false, 300);    // 3: under 4, off-centre
  p.add({0.0, 3 * r, 2.9 * r}, r, 8000, 200e9, 0.3, 0, false, 300);  // 4
  const auto flags = top_layer(p);
  EXPECT_EQ(flags, (std::vector<std::uint8_t>{0, 1, 1, 0, 1}));
}

TEST(DemThermalSurface, LossesMatchConvectionAndRadiation) {
  ThermalParameters prm;
  prm.surface.enabled = true;
  prm.surface.convection_coefficient = 40.0;
  prm.surface.emissivity = 0.3;
  prm.surface.ambient_temperature = 363.0;
  prm.tolerance = 1e-12;
  ThermalModel model(prm, {constant_material()});
  Particles p;
  const double r = 25e-6, t0 = 1500.0;
  p.add({0, 0, 0}, r, 8000, 200e9, 0.3, 0, false, t0);
  model.initialise(p);
  const double dt = 1e-7;
  const double loss =
      constants::pi * r * r *
      (40.0 * (t0 - 363.0) + 0.3 * constants::stefan_boltzmann * (std::pow(t0, 4) - std::pow(363.0, 4)));
  model.step(p, std::vector<double>{0.0}, dt);
  // Trapezoidal: the loss rate barely changes over one short step.
  EXPECT_NEAR(model.ledger().surface_loss, loss * dt, 1e-6 * loss * dt);
  EXPECT_NEAR(p.mass[0] * 500.0 * (t0 - p.temperature[0]), loss * dt, 1e-6 * loss * dt);
  EXPECT_NEAR(model.ledger().balance_error(), 0.0, 1e-14 * model.ledger().stored);  // rounding of Σ m H
  // Losses are off by default.
  ThermalModel plain(ThermalParameters{}, {constant_material()});
  Particles q;
  q.add({0, 0, 0}, r, 8000, 200e9, 0.3, 0, false, t0);
  plain.initialise(q);
  plain.step(q, std::vector<double>{0.0}, dt);
  EXPECT_EQ(q.temperature[0], t0);
  EXPECT_EQ(plain.ledger().surface_loss, 0.0);
}

TEST(DemThermalStaggered, HotParticlesSoften) {
  const auto iron = material::preset("iron");
  Particles p;
  p.add({0, 0, 0}, 25e-6, 7874, 211e9, 0.29, 0, false, 300.0);
  p.add({1e-3, 0, 0}, 25e-6, 7874, 211e9, 0.29, 0, false, 1600.0);
  const std::vector<material::Material> mats{iron};
  update_compliance_from_temperature(p, mats);
  const double nu2 = 1.0 - 0.29 * 0.29;
  EXPECT_DOUBLE_EQ(p.compliance[0], nu2 / 211e9);
  EXPECT_DOUBLE_EQ(p.compliance[1], nu2 / 60e9);
  EXPECT_GT(p.compliance[1], 3.0 * p.compliance[0]);
  p.material[1] = 2;
  EXPECT_THROW(update_compliance_from_temperature(p, mats), Error);
}

TEST(DemThermalNeighbours, PairsWithinTheSkinCarryNoHeat) {
  // 0–1 touch, 2 is a skin neighbour of 1 only: identical results with and without the skin.
  const auto run = [](double skin) {
    ThermalParameters prm;
    prm.neighbour_skin = skin;
    ThermalModel model(prm, {constant_material()});
    Particles p;
    const double r = 25e-6;
    p.add({0, 0, 0}, r, 8000, 200e9, 0.3, 0, false, 900);
    p.add({2 * r - 0.3e-6, 0, 0}, r, 8000, 200e9, 0.3, 0, false, 300);
    p.add({4 * r + 1e-6, 0, 0}, r, 8000, 200e9, 0.3, 0, false, 600);
    model.initialise(p);
    ThermalStepReport rep;
    for (int s = 0; s < 50; ++s) rep = model.step(p, std::vector<double>{0.0, 0.0, 0.0}, 1e-5);
    EXPECT_EQ(rep.contacts, 1u);
    EXPECT_EQ(model.own_neighbours().pair_count(), skin > 0 ? 2u : 1u);
    return p.temperature;
  };
  const auto a = run(0.0), b = run(10e-6);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a[2], 600.0);
  EXPECT_LT(a[0], 900.0);
}
