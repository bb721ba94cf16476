// The conducting substrate plate of the thermal DEM (dem/substrate.hpp; docs/thermal_dem.md
// "Conducting substrate") against two closed forms of the heat equation:
//  - a semi-infinite body under a constant flux q on its surface:
//      Θ(z, t) − Θ₀ = (2q/k) [√(αt/π) e^{−z²/(4αt)} − (z/2) erfc(z / (2√(αt)))],
//    on a deep column (depth ≫ √(αt)), with the order of the error in the cell size;
//  - a slab of depth L, insulated top, bottom held at Θ_b, from a uniform Θ₁: the mean excess
//      (Θ̄ − Θ_b)/(Θ₁ − Θ_b) = Σ_n 8/((2n+1)²π²) exp(−(2n+1)² π² α t / (4L²));
// and the ledger (stored = deposited + bottom), the checkpoint round trip and bad input; coupled to the
// thermal DEM (ThermalPlate::conducting): a heated row of particles on the block books what the particles
// give as what the cells receive, warms the cells under it, and with a block of huge heat capacity
// gives the isothermal plate's result.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "../fixtures/materials.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/dem/substrate.hpp"
#include "slmsim/dem/thermal.hpp"

using namespace slmsim;
using namespace slmsim::dem;
using test::constant_material;

namespace {

SubstrateParameters column(double cell, double depth) {
  SubstrateParameters p;
  p.x0 = 0.0;
  p.x1 = cell;
  p.y0 = 0.0;
  p.y1 = cell;
  p.top = 0.0;
  p.depth = depth;
  p.cell = cell;
  p.conductivity = 16.0;
  p.density = 7950.0;
  p.specific_heat = 500.0;
  return p;
}

// Largest error of the cell temperatures against the semi-infinite closed form, over ΔΘ_surface.
double flux_error(double cell) {
  const SubstrateParameters p = column(cell, 2e-3);
  ConductingSubstrate s(p);
  const double q = 1e7, area = s.dx() * s.dy(), dt = 1e-5, t_end = 2e-3;  // W/m², m², s
  const double alpha = p.conductivity / (p.density * p.specific_heat);
  const int steps = static_cast<int>(std::lround(t_end / dt));
  for (int n = 0; n < steps; ++n) {
    s.deposit(s.top_cell(0.5 * cell, 0.5 * cell), q * area * dt);
    s.step(dt);
  }
  const double r = std::sqrt(alpha * t_end);
  const double surface = 2.0 * q / p.conductivity * r / std::sqrt(std::numbers::pi);
  double err = 0.0;
  for (std::size_t k = 0; k < s.nz(); ++k) {
    double x, y, z;
    s.centre(s.index(0, 0, k), x, y, z);
    const double d = -z;
    const double exact =
        2.0 * q / p.conductivity *
        (r / std::sqrt(std::numbers::pi) * std::exp(-d * d / (4 * r * r)) - 0.5 * d * std::erfc(d / (2 * r)));
    err = std::max(err, std::abs(s.temperature(s.index(0, 0, k)) - p.initial_temperature - exact));
  }
  EXPECT_NEAR(s.ledger().deposited, q * area * t_end, 1e-12 * q * area * t_end);
  EXPECT_NEAR(s.ledger().imbalance(), 0.0, 1e-9 * s.ledger().deposited);
  return err / surface;
}

}  // namespace

TEST(DemSubstrate, ConstantFluxOnASemiInfiniteBodyIsTheClosedForm) {
  const double e10 = flux_error(10e-6), e5 = flux_error(5e-6);
  std::printf("constant flux: max error / surface rise %.3g (10 um cells), %.3g (5 um); ratio %.2f\n", e10,
              e5, e10 / e5);
  EXPECT_LT(e10, 1e-3);      // measured 1.6e-4
  EXPECT_GT(e10 / e5, 3.0);  // second order in the cell size (measured 3.4)
}

TEST(DemSubstrate, SlabOnAHeldBottomCoolsAlongTheSeries) {
  SubstrateParameters p = column(10e-6, 200e-6);
  p.x1 = 30e-6;  // three columns: the sides are insulated, so the field stays one-dimensional
  p.initial_temperature = 500.0;
  p.bottom_temperature = 300.0;
  ConductingSubstrate s(p);
  const double alpha = p.conductivity / (p.density * p.specific_heat), L = p.depth;
  const double capacity = p.density * p.specific_heat * (p.x1 - p.x0) * (p.y1 - p.y0) * L;
  const double dt = 2e-5;
  for (int n = 1; n <= 100; ++n) {
    s.step(dt);
    if (n % 25 != 0) continue;
    const double t = n * dt;
    double series = 0.0;
    for (int m = 0; m < 200; ++m) {
      const double k2 = (2 * m + 1) * (2 * m + 1) * std::numbers::pi * std::numbers::pi;
      series += 8.0 / k2 * std::exp(-k2 * alpha * t / (4 * L * L));
    }
    const double mean = 500.0 + s.ledger().stored / capacity;
    std::printf("slab: t = %.0f us, mean excess %.5f (series %.5f)\n", t * 1e6, (mean - 300.0) / 200.0,
                series);
    EXPECT_NEAR((mean - 300.0) / 200.0, series, 0.002);  // measured ≤ 6e-4
    EXPECT_NEAR(s.ledger().stored, s.ledger().bottom, 1e-9 * std::abs(s.ledger().bottom));
  }
}

TEST(DemSubstrate, CheckpointRoundTripAndBadInput) {
  SubstrateParameters p = column(10e-6, 100e-6);
  p.x1 = 40e-6;
  ConductingSubstrate a(p), b(p);
  for (int n = 0; n < 5; ++n) {
    a.deposit(a.top_cell(15e-6, 5e-6), 1e-6);
    a.step(1e-5);
  }
  BinaryWriter w;
  a.serialize(w);
  BinaryReader r(w.bytes().data(), w.bytes().size(), "test");
  b.restore(r);
  for (ConductingSubstrate* s : {&a, &b}) {
    s->deposit(s->top_cell(-1.0, 1.0), 2e-6);  // beyond the extent: the nearest column (0, ny − 1)
    s->step(1e-5);
  }
  for (std::size_t c = 0; c < a.cell_count(); ++c) EXPECT_EQ(a.temperature(c), b.temperature(c));
  EXPECT_EQ(a.ledger().stored, b.ledger().stored);
  EXPECT_EQ(a.top_cell(-1.0, 1.0), a.index(0, a.ny() - 1, 0));
  SubstrateParameters bad = p;
  bad.x1 = bad.x0;
  EXPECT_THROW(ConductingSubstrate{bad}, Error);
  bad = p;
  bad.conductivity = 0.0;
  EXPECT_THROW(ConductingSubstrate{bad}, Error);
  SubstrateParameters other = p;
  other.depth = 200e-6;
  ConductingSubstrate c(other);
  BinaryReader r2(w.bytes().data(), w.bytes().size(), "test");
  EXPECT_THROW(c.restore(r2), Error);
}

namespace {

struct Track {
  Particles p;
  ThermalModel model;
};

// Eight spheres (r = 20 µm, overlap 0.5 % r with the plate) in a row along x on a plate at 300 K; the
// third one heated by 0.05 W for 200 steps of 2 µs. conducting: the plate is a 200 µm block of cells
// 10 µm (ρ c scaled by `capacity`); otherwise the isothermal plate.
std::unique_ptr<Track> run_track(bool conducting, double capacity) {
  ThermalParameters prm;
  prm.law = ConductanceLaw::batchelor_obrien;
  ThermalPlate plate{0.0, true, 300.0, 15.0};
  plate.conducting = conducting;
  prm.plates.push_back(plate);
  prm.substrate.depth = 200e-6;
  prm.substrate.cell = 10e-6;
  prm.substrate.conductivity = 15.0;
  prm.substrate.density = 8000.0 * capacity;
  prm.substrate.specific_heat = 500.0;
  Particles p;
  const double r = 20e-6;
  for (int i = 0; i < 8; ++i)
    p.add({i * 39.9e-6, 0.0, r - 0.005 * r}, r, 8000.0, 200e9, 0.3, 0, false, 300.0);
  auto out =
      std::make_unique<Track>(Track{std::move(p), ThermalModel(prm, {constant_material(500.0, 15.0)})});
  out->model.initialise(out->p);
  std::vector<double> power(8, 0.0);
  power[2] = 0.05;
  for (int s = 0; s < 200; ++s) out->model.step(out->p, power, 2e-6);
  return out;
}

}  // namespace

TEST(DemSubstrate, TrackOnAConductingPlateHeatsItAndBooksTheExchange) {
  const auto cond = run_track(true, 1.0), iso = run_track(false, 1.0), stiff = run_track(true, 1e6);
  const ConductingSubstrate* b = cond->model.substrate();
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(iso->model.substrate(), nullptr);
  const ThermalLedger& L = cond->model.ledger();
  // What the particles took from the plate, the cells gave (to rounding); the block's own balance.
  EXPECT_NEAR(b->ledger().deposited, -L.plates, 1e-12 * L.absorbed);
  EXPECT_NEAR(b->ledger().imbalance(), 0.0, 1e-12 * L.absorbed);
  EXPECT_NEAR(L.balance_error(), 0.0, 1e-12 * L.absorbed);
  EXPECT_LT(L.plates, 0.0);  // the bed heats the plate
  // The cell under the heated particle is the warmest of the top layer; the plate warms, so the heated
  // particle ends hotter than on the isothermal plate.
  const std::size_t under = b->top_cell(2 * 39.9e-6, 0.0), far = b->top_cell(7 * 39.9e-6, 0.0);
  double top_max = 0.0;
  for (std::size_t j = 0; j < b->ny(); ++j)
    for (std::size_t i = 0; i < b->nx(); ++i) top_max = std::max(top_max, b->temperature(b->index(i, j, 0)));
  std::printf(
      "track on a conducting plate: cell under the heated particle %.3f K, far %.3f K; heated particle "
      "%.3f K (isothermal plate %.3f K, huge capacity %.3f K)\n",
      b->temperature(under), b->temperature(far), cond->p.temperature[2], iso->p.temperature[2],
      stiff->p.temperature[2]);
  EXPECT_EQ(b->temperature(under), top_max);
  EXPECT_GT(b->temperature(under) - 300.0, 1.0);
  EXPECT_GT(b->temperature(under) - 300.0, 10.0 * (b->temperature(far) - 300.0));
  EXPECT_GT(cond->p.temperature[2], iso->p.temperature[2]);
  // A block of a million times the heat capacity stays at 300 K: the isothermal plate's result.
  for (std::size_t i = 0; i < 8; ++i)
    EXPECT_NEAR(stiff->p.temperature[i], iso->p.temperature[i], 1e-4 * (iso->p.temperature[2] - 300.0));
  // Checkpoint of the block through the model: a restored copy steps identically.
  BinaryWriter w;
  cond->model.serialize_substrate(w);
  const auto again = run_track(true, 1.0);
  BinaryReader r(w.bytes().data(), w.bytes().size(), "test");
  again->model.restore_substrate(r);
  for (std::size_t c = 0; c < b->cell_count(); ++c)
    EXPECT_EQ(again->model.substrate()->temperature(c), b->temperature(c));
}
