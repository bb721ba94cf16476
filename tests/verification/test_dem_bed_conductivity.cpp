// Verification of the gas-phase conduction of the thermal DEM (issue 18): the effective conductivity
// of a settled bed, measured by a steady heat flux between a hot and a cold isothermal plate
// (dem/bed_conductivity.hpp), against the Zehner–Schlünder correlation at the bed's own packing
// fraction and against published measurements of 316L powder in argon at room temperature
// (0.1–0.3 W/(m K)); docs/thermal_dem.md "Effective conductivity of a bed". The bed is the lower
// part (z + r < 0.9 mm, 389 particles, about 7 layers) of the settled thesis bed (data/thesis_bed.csv, radii
// 60–70 µm); the full bed is the study of the same document.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "../fixtures/materials.hpp"
#include "slmsim/core/constants.hpp"
#include "slmsim/dem/bed_conductivity.hpp"
#include "slmsim/dem/thermal.hpp"
#include "slmsim/io/particle_file.hpp"

using namespace slmsim;
using namespace slmsim::dem;

namespace {

// Zehner & Schlünder (1970) for spheres without contact flattening or radiation (VDI Heat Atlas):
//   k/k_g = 1 − √(1−ε) + 2√(1−ε)/(1 − B/κ) · [ (1 − 1/κ) B/(1 − B/κ)² ln(κ/B) − (B + 1)/2 − (B − 1)/(1 − B/κ)
//   ], κ = k_s/k_g, B = 1.25 ((1 − ε)/ε)^(10/9), ε = 1 − φ the porosity.
double zehner_schluender(double phi, double ks, double kg) {
  const double eps = 1.0 - phi, kappa = ks / kg;
  const double B = 1.25 * std::pow((1.0 - eps) / eps, 10.0 / 9.0);
  const double n = 1.0 - B / kappa;
  const double bracket =
      (1.0 - 1.0 / kappa) * B / (n * n) * std::log(kappa / B) - 0.5 * (B + 1.0) - (B - 1.0) / n;
  return kg * (1.0 - std::sqrt(1.0 - eps) + 2.0 * std::sqrt(1.0 - eps) / n * bracket);
}

material::Material steel_316l_300k() {
  // 316L at room temperature, constant over the ±10 K of the test: ρ 7954 kg/m³, c_p 499 J/(kg K),
  // k 11.9 W/(m K) (Kim; Pichler et al. at 300 K, docs/materials.md §3).
  material::Material m = test::constant_material(499.0, 11.9, 7954.0, 1700.0, 3090.0);
  m.name = "316L at 300 K";
  m.youngs_modulus = material::Table(193e9);
  m.latent_heat_fusion = 2.68e5;
  m.latent_heat_vaporisation = 7.41e6;
  m.finalise();
  return m;
}

Particles lower_thesis_bed(double z_max) {
  const auto records = io::read_particle_file(std::string(SLMSIM_SCENARIO_DIR) + "/data/thesis_bed.csv");
  Particles p;
  for (const auto& r : records)
    if (r.position.z + r.radius < z_max) p.add(r.position, r.radius, 7954.0, 193e9, 0.26, 0, false, 300.0);
  return p;
}

}  // namespace

TEST(DemBedConductivity, ZehnerSchluenderReproducesItsPublishedRange) {
  // Sanity of the oracle itself: steel in argon at φ = 0.5–0.6 gives 0.17–0.3 W/(m K), the range
  // reported for steel powders in argon; k_eff rises with φ and with k_g.
  const double k1 = zehner_schluender(0.50, 11.9, 0.0177), k2 = zehner_schluender(0.60, 11.9, 0.0177);
  EXPECT_GT(k1, 0.15);
  EXPECT_LT(k2, 0.35);
  EXPECT_LT(k1, k2);
  EXPECT_GT(zehner_schluender(0.55, 11.9, 0.0259), zehner_schluender(0.55, 11.9, 0.0177));
}

TEST(DemBedConductivity, SettledBedInArgonAgreesWithZehnerSchluenderAndMeasurements) {
  const Particles bed = lower_thesis_bed(0.9e-3);
  ASSERT_GT(bed.size(), 300u);
  ThermalParameters prm;
  prm.law = ConductanceLaw::thesis;  // the pure-contact law conducts ~nothing: the gas carries the heat
  prm.gas.enabled = true;
  prm.gas.gas = GasKind::argon;
  BedConductivitySettings s;
  s.footprint_area = 1e-3 * 1e-3;  // the thesis container, 1 mm × 1 mm
  s.plate_conductivity = 11.9;
  const material::Material m = steel_316l_300k();
  const BedConductivityResult r = measure_bed_conductivity(bed, prm, m, s);
  const double zs =
      zehner_schluender(r.packing_fraction, 11.9, GasProperties::of(GasKind::argon).conductivity(300.0));
  std::printf(
      "k_eff = %.4f W/(m K), ZS(phi = %.3f) = %.4f, q = %.1f W/m2, grad = %.1f K/m, %lld steps, %.2f s, %zu "
      "in window\n",
      r.conductivity, r.packing_fraction, zs, r.flux, r.gradient, r.steps, r.time, r.window_particles);
  EXPECT_GT(r.packing_fraction, 0.50);
  EXPECT_LT(r.packing_fraction, 0.62);
  // Within the spread of the correlation against beds of spheres (about ±30 %, VDI Heat Atlas D6.3).
  EXPECT_NEAR(r.conductivity / zs, 1.0, 0.30);
  // Published 316L powders in argon at room temperature: 0.1–0.3 W/(m K).
  EXPECT_GT(r.conductivity, 0.10);
  EXPECT_LT(r.conductivity, 0.30);
  // Nitrogen conducts better than argon (k_g 0.0259 against 0.0177 W/(m K)): the bed follows.
  prm.gas.gas = GasKind::nitrogen;
  const BedConductivityResult rn = measure_bed_conductivity(bed, prm, m, s);
  EXPECT_GT(rn.conductivity / r.conductivity, 1.25);
  EXPECT_LT(rn.conductivity / r.conductivity, 1.6);
}

TEST(DemBedConductivity, GasConductionIsBitIdenticalForOneAndTwoThreads) {
  const Particles bed0 = lower_thesis_bed(3.6e-3);  // the whole bed (≥ 512: parallel loops)
  ThermalParameters prm;
  prm.law = ConductanceLaw::batchelor_obrien;
  prm.gas.enabled = true;
  prm.plates = {{0.0, true, 400.0, 15.0}};
  const material::Material m = steel_316l_300k();
  std::vector<double> out[2];
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    Particles p = bed0;
    ThermalModel model(prm, {m});
    model.initialise(p);
    std::vector<double> power(p.size(), 0.0);
    power[100] = 0.01;
    for (int s = 0; s < 20; ++s) model.step(p, power, 1e-3);
    out[threads - 1] = p.temperature;
    out[threads - 1].push_back(model.ledger().plates);
  }
  omp_set_num_threads(2);
  ASSERT_EQ(out[0].size(), out[1].size());
  for (std::size_t i = 0; i < out[0].size(); ++i) ASSERT_EQ(out[0][i], out[1][i]) << i;
}

// The full-size study (docs/thermal_dem.md "Effective conductivity of a bed"): the whole settled thesis
// bed (1608 particles, 3.5 mm deep), argon and nitrogen, two fit windows. Not part of the suite (about a
// minute); run with
//   build/release/tests/slmsim_verification_tests --gtest_also_run_disabled_tests
//     --gtest_filter='DemBedConductivity.DISABLED_FullThesisBedStudy'
TEST(DemBedConductivity, DISABLED_FullThesisBedStudy) {
  const Particles bed = lower_thesis_bed(1.0);
  const material::Material m = steel_316l_300k();
  for (GasKind gas : {GasKind::argon, GasKind::nitrogen})
    for (auto window : {std::pair{0.25, 0.75}, std::pair{0.1, 0.5}}) {
      ThermalParameters prm;
      prm.law = ConductanceLaw::thesis;
      prm.gas.enabled = true;
      prm.gas.gas = gas;
      BedConductivitySettings s;
      s.footprint_area = 1e-6;
      s.plate_conductivity = 11.9;
      s.window_from = window.first;
      s.window_to = window.second;
      const BedConductivityResult r = measure_bed_conductivity(bed, prm, m, s);
      const double kg = GasProperties::of(gas).conductivity(300.0);
      const double zs = zehner_schluender(r.packing_fraction, 11.9, kg);
      std::printf(
          "%s window [%.2f, %.2f]: k_eff = %.4f W/(m K), phi = %.3f, ZS = %.4f (ratio %.3f), %lld steps, "
          "%.1f s, %zu particles in window\n",
          gas_kind_name(gas), window.first, window.second, r.conductivity, r.packing_fraction, zs,
          r.conductivity / zs, r.steps, r.time, r.window_particles);
      EXPECT_NEAR(r.conductivity / zs, 1.0, 0.30);
    }
}
