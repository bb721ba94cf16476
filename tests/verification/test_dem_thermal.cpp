// Verification of the thermal DEM against solutions known in closed form (docs/reference.md §3.5–3.6):
// two-particle relaxation, the eigenmodes of a chain, the latent-heat plateau, the order of the
// trapezoidal and explicit updates, the energy ledger of a whole heated and vaporising bed, and
// bit-identical results for 1 and 2 OpenMP threads.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "../fixtures/materials.hpp"
#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/dem/thermal.hpp"
#include "slmsim/io/particle_file.hpp"

using namespace slmsim;
using namespace slmsim::dem;
using test::constant_material;
using test::table_material;

namespace {

// N equal spheres along x, each touching the next with overlap δ.
Particles chain(std::size_t n, double r, double overlap, const std::vector<double>& temperatures) {
  Particles p;
  for (std::size_t i = 0; i < n; ++i)
    p.add({static_cast<double>(i) * (2 * r - overlap), 0, 0}, r, 8000.0, 200e9, 0.3, 0, false,
          temperatures[i]);
  return p;
}

std::string sci(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", x);
  return buffer;
}

Particles thesis_bed(double temperature) {
  const auto records = io::read_particle_file(std::string(SLMSIM_SCENARIO_DIR) + "/data/thesis_bed_soft.csv");
  Particles p;
  p.reserve(records.size());
  for (const auto& r : records) p.add(r.position, r.radius, 7874.0, 211e9, 0.29, 0, r.wall, temperature);
  return p;
}

}  // namespace

// Two particles with constant properties: ΔΘ decays as exp(−H(1/C₁+1/C₂) t) towards the
// capacity-weighted mean. The converged trapezoidal rule multiplies ΔΘ by exactly
// g = (1 − λΔt/2)/(1 + λΔt/2) per step, which is checked to 1e-9; the continuous solution to 5e-5.
TEST(DemThermalVerification, TwoParticlesRelaxExponentially) {
  const double c = 450.0, k = 80.0, r1 = 25e-6, r2 = 35e-6, overlap = 0.4e-6;
  const double t1 = 900.0, t2 = 300.0;
  for (auto law : {ConductanceLaw::thesis, ConductanceLaw::batchelor_obrien, ConductanceLaw::liggghts}) {
    ThermalParameters prm;
    prm.law = law;
    prm.tolerance = 1e-12;
    ThermalModel model(prm, {constant_material(c, k)});
    Particles p;
    p.add({0, 0, 0}, r1, 8000.0, 200e9, 0.3, 0, false, t1);
    p.add({0, 0, r1 + r2 - overlap}, r2, 8000.0, 200e9, 0.3, 0, false, t2);
    model.initialise(p);
    const double h =
        contact_conductance(law, ContactRadiusModel::intersection, r1, r2, r1 + r2 - overlap, k, k);
    const double c1 = p.mass[0] * c, c2 = p.mass[1] * c;
    const double lambda = h * (1 / c1 + 1 / c2);
    const double t_inf = (c1 * t1 + c2 * t2) / (c1 + c2);
    const double dt = 0.01 / lambda;
    const int steps = 200;  // t = 2/λ
    const std::vector<double> power{0.0, 0.0};
    for (int s = 0; s < steps; ++s) model.step(p, power, dt);
    const double g = (1 - 0.5 * lambda * dt) / (1 + 0.5 * lambda * dt);
    const double diff = p.temperature[0] - p.temperature[1];
    const double discrete = (t1 - t2) * std::pow(g, steps);
    const double continuous = (t1 - t2) * std::exp(-lambda * steps * dt);
    EXPECT_NEAR(diff, discrete, 1e-9 * std::abs(discrete)) << conductance_law_name(law);
    EXPECT_NEAR(diff, continuous, 5e-5 * continuous) << conductance_law_name(law);
    EXPECT_NEAR((c1 * p.temperature[0] + c2 * p.temperature[1]) / (c1 + c2), t_inf, 1e-9);
    RecordProperty(std::string("relative_error_vs_discrete_") + conductance_law_name(law),
                   sci((diff - discrete) / discrete));
    RecordProperty(std::string("relative_error_vs_exp_") + conductance_law_name(law),
                   sci((diff - continuous) / continuous));
  }
}

// A chain of N = 16 equal particles with equal conductances H and insulated ends is the
// semi-discrete 1D heat equation C dΘ/dt = −H L Θ with the path-graph Laplacian L. Its
// eigenmodes are v_m(i) = cos(mπ(i+½)/N) with rates λ_m = (H/C)·2(1 − cos(mπ/N)) (→ the
// continuum rate (H/C)(mπ/N)² of a rod for mπ/N ≪ 1). A mix of modes 1 and 3 must decay mode by
// mode, at the trapezoidal factors g_m exactly (1e-9 K) and at exp(−λ_m t) up to O(Δt²).
TEST(DemThermalVerification, ChainEigenmodesDecayAtDiscreteRates) {
  const std::size_t n = 16;
  const double r = 25e-6, overlap = 0.25e-6, c = 450.0, k = 80.0;
  const double a1 = 50.0, a3 = 20.0, base = 500.0;
  const auto mode = [&](int m, std::size_t i) {
    return std::cos(m * constants::pi * (static_cast<double>(i) + 0.5) / static_cast<double>(n));
  };
  std::vector<double> t0(n);
  for (std::size_t i = 0; i < n; ++i) t0[i] = base + a1 * mode(1, i) + a3 * mode(3, i);
  Particles p = chain(n, r, overlap, t0);
  ThermalParameters prm;
  prm.law = ConductanceLaw::batchelor_obrien;
  prm.tolerance = 1e-12;
  ThermalModel model(prm, {constant_material(c, k)});
  model.initialise(p);
  const double h = contact_conductance(prm.law, prm.contact_radius, r, r, 2 * r - overlap, k, k);
  const double cap = p.mass[0] * c;
  const auto rate = [&](int m) {
    return h / cap * 2.0 * (1.0 - std::cos(m * constants::pi / static_cast<double>(n)));
  };
  const double dt = 0.02 / rate(3);
  const int steps = 400;
  const std::vector<double> power(n, 0.0);
  for (int s = 0; s < steps; ++s) model.step(p, power, dt);
  const auto g = [&](int m) { return std::pow((1 - 0.5 * rate(m) * dt) / (1 + 0.5 * rate(m) * dt), steps); };
  double err_discrete = 0.0, err_continuous = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double discrete = base + a1 * g(1) * mode(1, i) + a3 * g(3) * mode(3, i);
    const double t = steps * dt;
    const double continuous =
        base + a1 * std::exp(-rate(1) * t) * mode(1, i) + a3 * std::exp(-rate(3) * t) * mode(3, i);
    err_discrete = std::max(err_discrete, std::abs(p.temperature[i] - discrete));
    err_continuous = std::max(err_continuous, std::abs(p.temperature[i] - continuous));
  }
  EXPECT_LT(err_discrete, 1e-9);
  EXPECT_LT(err_continuous, 1e-3);                   // O((λΔt)²) of the decayed amplitudes
  EXPECT_GT(std::exp(-rate(3) * steps * dt), 1e-4);  // the test still sees mode 3
  RecordProperty("chain_max_error_discrete_K", sci(err_discrete));
  RecordProperty("chain_max_error_continuous_K", sci(err_continuous));
}

// Latent heat (thesis §1.3, docs/reference.md §3.6): one iron particle heated at constant power. Without
// contacts H_n = H_0 + nPΔt/m, so the time to reach any temperature is t = m[H(Θ) − H(Θ₀)]/P,
// the melting plateau lasts m[L_f + c̄ΔΘ]/P (L_f plus the sensible heat of the smoothing interval),
// and the particle is vaporised and removed with its energy m·H.
TEST(DemThermalVerification, LatentHeatPlateauAndCrossingTimes) {
  const auto iron = material::preset("iron");
  ThermalModel model(ThermalParameters{}, {iron});
  Particles p;
  const double t0 = 300.0, power = 2.0, dt = 1e-7;
  p.add({0, 0, 0}, 25e-6, 7874.0, 211e9, 0.29, 0, false, t0);
  model.initialise(p);
  const double m = p.mass[0], h0 = p.enthalpy[0];
  const double tm_lo = iron.melting_temperature - 0.5 * iron.melting_interval;
  const double tm_hi = iron.melting_temperature + 0.5 * iron.melting_interval;
  const double tb_lo = iron.boiling_temperature - 0.5 * iron.boiling_interval;
  const std::vector<double> targets{1000.0, tm_lo, iron.melting_temperature, tm_hi, 2500.0, tb_lo};
  std::vector<double> crossing(targets.size(), -1.0);
  const std::vector<double> source{power};
  double h_prev = h0;
  long step = 0;
  double max_plateau_excursion = 0.0;
  while (p.size() == 1 && p.state[0] != static_cast<std::uint8_t>(material::Phase::vapour)) {
    model.step(p, source, dt);
    ++step;
    const double h = p.enthalpy[0];
    for (std::size_t j = 0; j < targets.size(); ++j)
      if (crossing[j] < 0.0 && p.temperature[0] >= targets[j]) {
        const double ht = iron.enthalpy(targets[j]);
        crossing[j] = (static_cast<double>(step - 1) + (ht - h_prev) / (h - h_prev)) * dt;
      }
    if (p.state[0] == static_cast<std::uint8_t>(material::Phase::melting))
      max_plateau_excursion =
          std::max(max_plateau_excursion, std::abs(p.temperature[0] - iron.melting_temperature));
    h_prev = h;
    ASSERT_LT(step, 10000000);
  }
  for (std::size_t j = 0; j < targets.size(); ++j) {
    const double exact = m * (iron.enthalpy(targets[j]) - h0) / power;
    EXPECT_NEAR(crossing[j], exact, 1e-9 * exact) << "Θ = " << targets[j];
  }
  const double plateau = crossing[3] - crossing[1];
  const double lf_time = m * iron.latent_heat_fusion / power;
  const double c_bar = 0.5 * (iron.specific_heat(tm_lo) + iron.specific_heat(tm_hi));
  EXPECT_NEAR(plateau, m * (iron.latent_heat_fusion + c_bar * iron.melting_interval) / power, 1e-9 * plateau);
  EXPECT_GE(plateau, lf_time);
  EXPECT_LE(plateau, lf_time * (1.0 + 0.05));  // the interval's sensible heat is 3 % of L_f
  EXPECT_LE(max_plateau_excursion, 0.5 * iron.melting_interval);
  RecordProperty("melting_plateau_s", sci(plateau));
  RecordProperty("m_Lf_over_P_s", sci(lf_time));
  // Vaporised: removed with its energy; the ledger closes.
  const double e = m * p.enthalpy[0];
  const RemovalReport removed = model.remove_vaporised(p);
  EXPECT_EQ(removed.count, 1u);
  EXPECT_DOUBLE_EQ(removed.energy, e);
  EXPECT_EQ(p.size(), 0u);
  const ThermalLedger& l = model.ledger();
  EXPECT_NEAR(l.absorbed, power * dt * static_cast<double>(step), 1e-12 * l.absorbed);
  EXPECT_NEAR(l.balance_error(), 0.0, 1e-9 * l.absorbed);
  EXPECT_NEAR(l.carried_away - m * h0, l.absorbed, 1e-9 * l.absorbed);
}

// Measured order in Δt on a nonlinear problem (k and c linear in Θ, four particles, unequal
// start): p = log2(|Θ_Δt − Θ_Δt/2| / |Θ_Δt/2 − Θ_Δt/4|).
TEST(DemThermalVerification, TrapezoidalSecondOrderEulerFirstOrder) {
  const auto mat = table_material(material::Table({300.0, 1300.0}, {450.0, 750.0}),
                                  material::Table({300.0, 1300.0}, {60.0, 20.0}));
  const std::vector<double> start{1200.0, 400.0, 900.0, 300.0};
  const double r = 25e-6, overlap = 0.5e-6;
  const auto run = [&](ThermalIntegrator integrator, int steps, double t_end) {
    ThermalParameters prm;
    prm.integrator = integrator;
    prm.tolerance = 1e-11;
    ThermalModel model(prm, {mat});
    Particles p = chain(start.size(), r, overlap, start);
    model.initialise(p);
    const std::vector<double> power{0.0, 0.0, 0.0, 0.0};
    for (int s = 0; s < steps; ++s) model.step(p, power, t_end / steps);
    return p.temperature;
  };
  // Time scale C/H at 300 K.
  Particles probe = chain(2, r, overlap, {300.0, 300.0});
  const double h = contact_conductance(ConductanceLaw::thesis, ContactRadiusModel::intersection, r, r,
                                       2 * r - overlap, 60.0, 60.0);
  const double t_end = 0.5 * probe.mass[0] * 450.0 / h;
  const auto distance = [](const std::vector<double>& a, const std::vector<double>& b) {
    double d = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
    return d;
  };
  for (auto integrator : {ThermalIntegrator::trapezoidal, ThermalIntegrator::explicit_euler}) {
    const auto y1 = run(integrator, 10, t_end), y2 = run(integrator, 20, t_end),
               y4 = run(integrator, 40, t_end), y8 = run(integrator, 80, t_end);
    const double order_a = std::log2(distance(y1, y2) / distance(y2, y4));
    const double order_b = std::log2(distance(y2, y4) / distance(y4, y8));
    RecordProperty(std::string("order_") + thermal_integrator_name(integrator), sci(order_b));
    if (integrator == ThermalIntegrator::trapezoidal) {
      EXPECT_GT(order_b, 1.8) << order_a;
      EXPECT_LT(order_b, 2.2) << order_a;
    } else {
      EXPECT_GT(order_b, 0.8) << order_a;
      EXPECT_LT(order_b, 1.2) << order_a;
    }
    std::printf("measured order %s: %.4f (10/20/40) %.4f (20/40/80)\n", thermal_integrator_name(integrator),
                order_a, order_b);
  }
}

namespace {

struct BedRun {
  std::vector<double> enthalpy, temperature;
  ThermalLedger ledger;
  std::size_t removed = 0, size = 0;
  int max_iterations = 0;
};

// The settled thesis bed (1608 iron particles): the 12 highest particles near the centre absorb
// 100 W each, surface losses on for the top layer, vaporised particles removed every step.
BedRun heat_bed(int steps, double dt, bool losses) {
  Particles p = thesis_bed(300.0);
  ThermalParameters prm;
  prm.surface.enabled = losses;
  ThermalModel model(prm, {material::preset("iron")});
  model.initialise(p);
  Vec3 centre{};
  for (const auto& x : p.position) centre += x;
  centre = centre / static_cast<double>(p.size());
  std::vector<std::size_t> order(p.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  // Score: high and central.
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const auto score = [&](std::size_t i) {
      const double dx = p.position[i].x - centre.x, dy = p.position[i].y - centre.y;
      return p.position[i].z - 0.5 * std::sqrt(dx * dx + dy * dy);
    };
    return score(a) > score(b);
  });
  std::set<std::int32_t> heated;
  for (std::size_t j = 0; j < 12; ++j) heated.insert(p.id[order[j]]);
  BedRun out;
  std::vector<double> power;
  for (int s = 0; s < steps; ++s) {
    power.assign(p.size(), 0.0);
    for (std::size_t i = 0; i < p.size(); ++i)
      if (heated.count(p.id[i])) power[i] = 100.0;
    const ThermalStepReport rep = model.step(p, power, dt);
    out.max_iterations = std::max(out.max_iterations, rep.iterations);
    out.removed += model.remove_vaporised(p).count;
  }
  out.enthalpy = p.enthalpy;
  out.temperature = p.temperature;
  out.ledger = model.ledger();
  out.size = p.size();
  return out;
}

}  // namespace

TEST(DemThermalVerification, EnergyLedgerClosesWithSourcesLossesAndVaporisation) {
  const BedRun run = heat_bed(1000, 2e-6, true);  // 2 ms
  const ThermalLedger& l = run.ledger;
  EXPECT_GT(run.removed, 0u);
  EXPECT_GT(l.carried_away, 0.0);
  EXPECT_GT(l.surface_loss, 0.0);
  EXPECT_LT(l.absorbed, 12 * 100.0 * 2e-3);  // heated particles absorb until they vanish
  EXPECT_GT(l.absorbed, 0.25 * 12 * 100.0 * 2e-3);
  const double stored_change = l.stored - l.initial_stored;
  EXPECT_NEAR(stored_change, l.absorbed - l.carried_away - l.surface_loss, 1e-9 * l.absorbed);
  EXPECT_LT(std::abs(l.conducted), 1e-12 * l.absorbed);
  std::printf(
      "bed: absorbed %.6g J, carried away %.6g J (%zu particles), surface loss %.6g J, stored change %.6g J, "
      "conducted %.3g J, balance error %.3g J (relative %.3g), max iterations %d\n",
      l.absorbed, l.carried_away, run.removed, l.surface_loss, stored_change, l.conducted, l.balance_error(),
      l.balance_error() / l.absorbed, run.max_iterations);
  RecordProperty("relative_balance_error", sci(l.balance_error() / l.absorbed));
}

TEST(DemThermalVerification, ThreadCountDeterminism) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const BedRun one = heat_bed(300, 2e-6, true);
  omp_set_num_threads(2);
  const BedRun two = heat_bed(300, 2e-6, true);
  omp_set_num_threads(saved);
  ASSERT_EQ(one.size, two.size);
  EXPECT_EQ(0, std::memcmp(one.enthalpy.data(), two.enthalpy.data(), one.size * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(one.temperature.data(), two.temperature.data(), one.size * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&one.ledger, &two.ledger, sizeof(ThermalLedger)));
}
