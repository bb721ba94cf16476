// Process physics on the surface of the thermo-mechanical OTM (otm/surface_fluxes.hpp, issue 18;
// docs/otm_surface_fluxes.md), each against an independent result:
//  - evaporation: a liquid block held at Θ loses ṁ(Θ) A Δt of mass and L_v ṁ(Θ) A Δt of heat, which the
//    held boundary supplies (Langmuir flux of surface/surface_physics.hpp);
//  - recoil: the load on the flat surface of a pool is c_r p_sat(Θ) Σ a n_z (the depression of a pool
//    against the hydrostatic balance is not an oracle here yet: docs/otm_surface_fluxes.md says why);
//  - Marangoni: a thin liquid film on a no-slip wall under an imposed surface gradient dΘ/dx reaches the
//    Couette surface speed u_s = H (dγ/dΘ)(dΘ/dx)/η;
//  - radiation: an isolated sphere cools along the lumped closed form (radiative_cooling_time);
//  - energy: all fluxes on, the ledger closes to rounding (the Newton residual booked).
// Sizes are small (≤ 600 nodes) so each case runs in about a second.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "otm_surface_fixture.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/material/vapour.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/surface.hpp"
#include "slmsim/otm/tm_solver.hpp"
#include "slmsim/surface/surface_physics.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

constexpr double h = 10e-6;  // nodal spacing (m)

material::Material liquid_iron_without_boiling_window() {
  material::Material m = material::preset("iron");
  m.latent_heat_vaporisation = 0.0;  // as the scenario reader does with evaporation on
  m.finalise();
  return m;
}

MechanicsParameters quiet_liquid(const material::Material& m) {
  MechanicsParameters p = mechanics_parameters(m);
  p.expansion = 0.0;        // no thermal pressure: only the imposed loads act
  p.surface_tension = 0.0;  // γ = 0 (with Θ_γ = 0 and dγ/dΘ < 0, γ(Θ) = max(…, 0) = 0) ...
  p.surface_tension_temperature = 0.0;  // ... so only the explicit surface loads act
  p.viscosity_activation = 0.0;         // η constant (the oracles take one η)
  return p;
}

TmSettings base_settings() { return slmsim::otm::testing::surface_base_settings(); }

Discretisation block(const Vec3& hi, double theta) {
  return slmsim::otm::testing::surface_block(hi, theta, h);
}

bool near(double a, double b) { return std::abs(a - b) < 1e-9 * h; }

}  // namespace

TEST(OtmSurfaceFluxes, EvaporationOfAHeldLiquidBlockIsTheLangmuirFlux) {
  const auto mat = liquid_iron_without_boiling_window();
  for (const double theta : {3000.0, 3500.0}) {
    Discretisation d = block({4 * h, 4 * h, 2 * h}, theta);
    TmSettings ts = base_settings();
    ts.surface_fluxes.evaporation = true;
    ThermoMechanicalSolver s(d, mat, quiet_liquid(mat), ts);
    for (std::size_t a = 0; a < d.nodes.size(); ++a) {
      s.fix_temperature(a, theta);
      s.fix_displacement(a);
    }
    const double area = 2.0 * (16 + 8 + 8) * h * h;
    s.detect_surface(SurfaceSettings{}, area);
    double m0 = 0.0;
    for (const double m : d.points.mass) m0 += m;
    const double dt = 1e-7;
    s.step(dt);
    const double mdot = surface::langmuir_mass_flux(ts.surface_fluxes.vapour, theta);  // kg/(m² s)
    const double dm = mdot * area * dt, q = ts.surface_fluxes.vapour.latent_heat_vaporisation * dm;
    double m1 = 0.0;
    for (const double m : d.points.mass) m1 += m;
    EXPECT_NEAR(s.ledger().evaporated_mass, dm, 1e-12 * dm);
    EXPECT_NEAR(m0 - m1, dm, 1e-6 * dm);  // (rounding of m0 − m1 ≈ 1e-16 m0 against dm ≈ 1e-5 m0 at 3000 K)
    EXPECT_NEAR(s.ledger().evaporated, q, 1e-12 * q);
    // The held boundary supplies exactly the latent heat (the vapour's sensible enthalpy leaves with
    // the mass: booked as vaporised, equal to dm H(Θ)).
    EXPECT_NEAR(s.ledger().dirichlet, q, 1e-8 * q);
    EXPECT_NEAR(s.ledger().vaporised, dm * mat.enthalpy(theta), 1e-6 * dm * mat.enthalpy(theta));
    EXPECT_NEAR(s.ledger().imbalance(), 0.0, 1e-9 * q);
  }
}

TEST(OtmSurfaceFluxes, RecoilOnAFlatPoolSurfaceIsTheSaturationPressureLoad) {
  // Pool 6h × 6h × 3h at Θ = 3300 K, recoil on the flat part of the top (normal +z): the assembled load
  // (the residual at rest; the internal forces sum to zero over the nodes) is c_r p_sat(Θ) Σ a_p n_z
  // downward, with c_r = 0.54, and the load's weights put all of it on the nodes.
  const auto mat = liquid_iron_without_boiling_window();
  const double theta = 3300.0, W = 6 * h;
  Discretisation d = block({W, W, 3 * h}, theta);
  TmSettings ts = base_settings();
  ts.surface_fluxes.recoil = true;
  ThermoMechanicalSolver s(d, mat, quiet_liquid(mat), ts);
  s.detect_surface(SurfaceSettings{});
  double loaded = 0.0;
  for (std::size_t p = 0; p < d.points.size(); ++p) {
    if (!s.point_mechanics().surface[p]) continue;
    if (s.point_mechanics().normal[p].z() < 0.99)
      s.exclude_from_surface_fluxes(p);
    else
      loaded += s.point_mechanics().area[p];
  }
  EXPECT_NEAR(loaded, 16 * h * h, 1e-9 * h * h);
  Eigen::VectorXd r;
  s.evaluate(1e-6, s.predictor(1e-6), r, nullptr);
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (std::size_t a = 0; a < d.nodes.size(); ++a) total += r.segment<3>(static_cast<Eigen::Index>(4 * a));
  const double pr = surface::recoil_pressure(ts.surface_fluxes.vapour, theta);
  EXPECT_NEAR(pr, 0.54 * surface::saturation_pressure(ts.surface_fluxes.vapour, theta), 1e-9 * pr);
  // Residual = internal − external: the downward load −p_r a n enters as +p_r a n.
  EXPECT_NEAR(total.z(), pr * loaded, 1e-9 * pr * loaded);
  EXPECT_NEAR(total.x(), 0.0, 1e-9 * pr * loaded);
  EXPECT_NEAR(total.y(), 0.0, 1e-9 * pr * loaded);
}

namespace {
// Surface speed at the centre of the film 12h × 12h × H (H = 2h) on a no-slip floor, temperature held
// at Θ(x) = Θ₀ + g x (liquid), after three steps of Δt ≫ ρH²/η; and the Couette speed H (dγ/dΘ) g/η.
// explicit_traction: the Marangoni traction of surface_fluxes.hpp with γ = 0 in the surface energy;
// otherwise the surface energy γ(Θ) a alone (γ₀ = 1.92 N/m at 1811 K), no explicit traction.
std::pair<double, double> film_speed(bool explicit_traction, int layers = 2, int length = 12) {
  const auto mat = liquid_iron_without_boiling_window();
  const double L = length * h, H = layers * h, t0 = 2000.0, g = 1e6;  // g in K/m
  Discretisation d = block({L, L, H}, t0);
  MechanicsParameters mp = quiet_liquid(mat);
  mp.viscosity = 10.0;            // Pa s: viscous time ρH²/η = 3e-7 s ≪ Δt
  mp.liquid_bulk_modulus = 1e10;  // Pa
  if (!explicit_traction) {
    mp.surface_tension = 1.92;
    mp.surface_tension_temperature = 1811.0;
  }
  TmSettings ts = base_settings();
  ts.surface_fluxes.marangoni = explicit_traction;
  ThermoMechanicalSolver s(d, mat, mp, ts);
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3& x = d.nodes.positions[a];
    s.fix_temperature(a, t0 + g * x.x);
    if (near(x.z, 0)) s.fix_displacement(a);
  }
  s.detect_surface(SurfaceSettings{});
  for (std::size_t p = 0; p < d.points.size(); ++p)
    if (s.point_mechanics().surface[p] && s.point_mechanics().normal[p].z() < 0.5)
      s.exclude_from_surface_fluxes(p);  // the traction acts on the free top only
  const double dt = 1e-5;
  for (int k = 0; k < 3; ++k) s.step(dt);
  const double us = H * mp.surface_tension_slope * g / mp.viscosity;  // Couette limit (m/s), < 0: to cold
  double u = 0.0;
  int count = 0;
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3& x = d.nodes.reference_positions[a];
    if (near(x.z, H) && std::abs(x.x - L / 2) < 1.1 * h && std::abs(x.y - L / 2) < 2.1 * h) {
      u += s.velocities()[a].x;
      ++count;
    }
  }
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3& x = d.nodes.reference_positions[a];
    if (std::abs(x.x - L / 2) < 0.1 * h && std::abs(x.y - L / 2) < 0.1 * h)
      std::printf("  z = %.2f h: u = %.5g m/s (Couette %.5g)\n", x.z / h, s.velocities()[a].x, us * x.z / H);
  }
  return {count > 0 ? u / count : 0.0, us};
}
}  // namespace

TEST(OtmSurfaceFluxes, MarangoniFilmReachesTheCouetteSurfaceSpeed) {
  const auto [u, us] = film_speed(true);
  std::printf("Marangoni traction: surface speed %.5g m/s, Couette %.5g m/s\n", u, us);
  EXPECT_NEAR(u, us, 0.05 * std::abs(us));
}

TEST(OtmSurfaceFluxes, IsolatedSphereCoolsByRadiationAlongTheLumpedSolution) {
  material::Material mat = material::preset("iron");
  mat.specific_heat = material::Table(600.0);  // constant c: the lumped closed form holds
  mat.conductivity = material::Table(30.0);
  mat.finalise();
  const double R = 50e-6, t0 = 1500.0, ta = 300.0, eps = 0.35;
  MechanicsParameters mp = quiet_liquid(mat);
  const auto run = [&](double dt, int steps) {
    GeneratorSettings gs;
    gs.spacing = R / 2.5;
    gs.density = 7870.0;
    gs.initial_temperature = t0;
    Discretisation d = generate(sphere_body({0, 0, 0}, R), gs);
    TmSettings ts = base_settings();
    ts.surface_fluxes.radiation = true;
    ts.surface_fluxes.losses.emissivity = eps;
    ts.surface_fluxes.losses.ambient_temperature = ta;
    ThermoMechanicalSolver s(d, mat, mp, ts);
    for (std::size_t a = 0; a < d.nodes.size(); ++a) s.fix_displacement(a);  // heat only (α = 0: no stress)
    s.detect_surface(SurfaceSettings{}, 4.0 * std::numbers::pi * R * R);
    double mass = 0.0, area = 0.0;
    for (const double m : d.points.mass) mass += m;
    for (const double a : s.point_mechanics().area) area += a;
    for (int k = 0; k < steps; ++k) s.step(dt);
    // Mean temperature from the stored heat (c constant below the melting window).
    const double theta = t0 + s.ledger().stored / (mass * 600.0);
    const double t_exact = surface::radiative_cooling_time(mass * 600.0, eps, area, ta, t0, theta);
    EXPECT_NEAR(s.ledger().imbalance(), 0.0, 1e-9 * std::abs(s.ledger().stored));
    EXPECT_NEAR(s.ledger().surface_loss, -s.ledger().stored, 1e-9 * std::abs(s.ledger().stored));
    return (t_exact - dt * steps) / (dt * steps);  // relative time error of the cooling curve
  };
  const double e1 = run(0.04, 10), e2 = run(0.02, 20);  // 0.4 s: 1500 K → ~1000 K
  std::printf("radiation: relative time error %.3g (dt = 0.04 s), %.3g (dt = 0.02 s), extrapolated %.3g\n",
              e1, e2, 2.0 * e2 - e1);
  EXPECT_NEAR(e2 / e1, 0.5, 0.1);             // backward Euler: first order ...
  EXPECT_LT(std::abs(2.0 * e2 - e1), 0.005);  // ... towards the lumped closed form (Richardson)
}

TEST(OtmSurfaceFluxes, LedgerClosesWithAllFluxesOn) {
  // A liquid block heated on its top by a point load, every surface model on, free temperatures.
  const auto mat = liquid_iron_without_boiling_window();
  Discretisation d = block({4 * h, 4 * h, 3 * h}, 3000.0);
  MechanicsParameters mp = mechanics_parameters(mat);
  mp.liquid_bulk_modulus = 1e9;
  mp.isothermal_surface_energy = true;  // with the traction (the solver refuses the double count)
  TmSettings ts = base_settings();
  ts.rebuild_shape_functions = true;
  auto& f = ts.surface_fluxes;
  f.evaporation = f.recoil = f.marangoni = f.radiation = f.convection = true;
  f.losses.emissivity = 0.35;
  f.losses.ambient_temperature = 300.0;
  ThermoMechanicalSolver s(d, mat, mp, ts);
  for (std::size_t a = 0; a < d.nodes.size(); ++a)
    if (near(d.nodes.positions[a].z, 0)) {
      s.fix_temperature(a, 3000.0);
      s.fix_displacement(a);
    }
  s.detect_surface(SurfaceSettings{}, 2.0 * (16 + 12 + 12) * h * h);
  std::vector<double> power(d.points.size(), 0.0);
  for (std::size_t p = 0; p < d.points.size(); ++p)
    if (d.points.positions[p].z > 2 * h && std::abs(d.points.positions[p].x - 2 * h) < h) power[p] = 0.05;
  double m0 = 0.0;
  for (const double m : d.points.mass) m0 += m;
  for (int k = 0; k < 5; ++k) s.step(2e-7, power);
  const TmLedger& L = s.ledger();
  double m1 = 0.0;
  for (const double m : d.points.mass) m1 += m;
  EXPECT_GT(L.evaporated, 0.0);
  EXPECT_GT(L.surface_loss, 0.0);
  EXPECT_NEAR(m0 - m1, L.evaporated_mass, 1e-6 * L.evaporated_mass);
  std::printf(
      "ledger: absorbed %.4g J, evaporated %.4g J, losses %.4g J, vapour enthalpy %.4g J, imbalance %.3g J\n",
      L.absorbed, L.evaporated, L.surface_loss, L.vaporised, L.imbalance());
  EXPECT_GT(L.absorbed, 0.0);
  EXPECT_NEAR(L.imbalance(), 0.0, 1e-10 * L.absorbed);  // rounding: the Newton residual is booked
}
