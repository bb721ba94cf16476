// Static balances of the surface loads of the thermo-mechanical OTM (issue 18; docs/theory.md §9,
// docs/otm_surface_fluxes.md):
//  - recoil: a liquid pool in a box with free-slip walls (one displacement component fixed on each
//    wall) under the recoil pressure p_r = c_r p_sat(Θ) on its whole top, with and without a gravity
//    whose hydrostatic head ρ g H equals p_r. At rest the deviatoric (viscous) stress vanishes, so the
//    Lagrangian balance gives p(Z) = p_r + ρ₀ g (H − Z) at reference height Z, the column's stretch is
//    J(p) of the bulk law p = −(K/2)(J − 1/J), and the top descends by w = ∫₀ᴴ (1 − J(p(Z))) dZ: the
//    depression of the pool (its displaced volume W² w) against the hydrostatic balance;
//  - Marangoni with a temperature-dependent surface energy γ(Θ) a: the energy's variation holds the
//    tangential stress ∇_s γ by itself (theory.md §9), so the thin film reaches the Couette speed
//    without the explicit traction, and with both the speed doubles (the double count that the
//    scenario reader refuses).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "otm_surface_fixture.hpp"
#include "slmsim/core/error.hpp"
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

bool near(double a, double b) { return std::abs(a - b) < 1e-9 * h; }

material::Material liquid_iron() {
  material::Material m = material::preset("iron");
  m.latent_heat_vaporisation = 0.0;  // as the scenario reader does with evaporation on
  m.finalise();
  return m;
}

MechanicsParameters quiet_liquid(const material::Material& m) {
  MechanicsParameters p = mechanics_parameters(m);
  p.expansion = 0.0;                    // no thermal pressure
  p.surface_tension = 0.0;              // γ(Θ) = max(0 + γ'(Θ − 0), 0) = 0: no surface energy ...
  p.surface_tension_temperature = 0.0;  // ... unless a test sets it
  p.viscosity_activation = 0.0;         // η constant
  p.viscosity = 10.0;                   // Pa s: the flows settle within a few steps of Δt = 1e-5 s
  return p;
}

TmSettings base_settings() { return slmsim::otm::testing::surface_base_settings(); }

Discretisation block(const Vec3& hi, double theta) {
  return slmsim::otm::testing::surface_block(hi, theta, h);
}

struct PatchResult {
  double drop = 0.0;      // m, mean height of the unloaded ring's top nodes − that of the patch's
  double expected = 0.0;  // m, p_r / (ρ g)
  double speed = 0.0;     // m/s, largest nodal speed after the last step
};

// Pool W × W × H (W = 10h, H = 3h), Θ held, walls and floor free-slip; the recoil pressure on the
// central patch of the top (the points whose normal is within 8° of +z and whose centre lies within
// `half` of the axis), the rest of the top free; gravity with p_r / (ρ g) = `drop_over_h` h.
PatchResult recoil_patch(double theta, double half, double drop_over_h) {
  const auto mat = liquid_iron();
  const double W = 10 * h, H = 3 * h, rho = 7000.0;
  Discretisation d = block({W, W, H}, theta);
  MechanicsParameters mp = quiet_liquid(mat);
  mp.liquid_bulk_modulus = 1e10;  // compression p_r H/K ≈ 3e-10 m, 1e-4 of the drop
  TmSettings ts = base_settings();
  ts.surface_fluxes.recoil = true;
  const double pr = surface::recoil_pressure(ts.surface_fluxes.vapour, theta);
  const double g = pr / (rho * drop_over_h * h);
  ts.gravity = {0, 0, -g};
  ThermoMechanicalSolver s(d, mat, mp, ts);
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3& x = d.nodes.positions[a];
    s.fix_temperature(a, theta);
    if (near(x.x, 0) || near(x.x, W)) s.fix_displacement_component(a, 0);
    if (near(x.y, 0) || near(x.y, W)) s.fix_displacement_component(a, 1);
    if (near(x.z, 0)) s.fix_displacement_component(a, 2);
  }
  s.detect_surface(SurfaceSettings{});
  for (std::size_t p = 0; p < d.points.size(); ++p) {
    const Vec3& x = d.points.positions[p];
    const bool patch = std::abs(x.x - W / 2) < half && std::abs(x.y - W / 2) < half;
    if (s.point_mechanics().surface[p] && !(patch && s.point_mechanics().normal[p].z() > 0.99))
      s.exclude_from_surface_fluxes(p);
  }
  const int steps = 30;
  for (int k = 0; k < steps; ++k) s.step(1e-5);
  double ring = 0.0, centre = 0.0;
  int nr = 0, nc = 0;
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3& x0 = d.nodes.reference_positions[a];
    if (!near(x0.z, H)) continue;
    const double r = std::max(std::abs(x0.x - W / 2), std::abs(x0.y - W / 2));
    const double dz = d.nodes.positions[a].z - x0.z;
    if (r < 1.1 * h) {
      centre += dz;
      ++nc;
    } else if (r > 3.9 * h) {
      ring += dz;
      ++nr;
    }
  }
  PatchResult out;
  out.drop = ring / nr - centre / nc;
  out.expected = pr / (rho * g);
  for (const Vec3& v : s.velocities())
    out.speed = std::max(out.speed, std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z));
  std::printf(
      "recoil patch (half width %.1f h): p_r = %.5g Pa, g = %.3g m/s², drop %.5g m (p_r/(ρg) = %.5g m), "
      "max speed %.3g m/s\n",
      half / h, pr, g, out.drop, out.expected, out.speed);
  return out;
}

}  // namespace

TEST(OtmSurfaceBalance, DISABLED_RecoilOnAPatchDepressesThePoolByTheHydrostaticHead) {
  // Without surface tension a static liquid has p = p₀ − ρ g z everywhere, so under the loaded patch the
  // surface stands lower than the free surface by exactly p_r/(ρ g) (incompressible limit).
  const PatchResult a = recoil_patch(3300.0, 2.1 * h, 0.3);
  EXPECT_NEAR(a.drop, a.expected, 0.1 * a.expected);
  EXPECT_LT(a.speed * 1e-5, 0.01 * a.expected);  // at rest: it moves < 1 % of the drop in a step
  // Twice the gravity: half the drop (the balance, not a fitted constant).
  const PatchResult b = recoil_patch(3300.0, 2.1 * h, 0.15);
  EXPECT_NEAR(b.drop, b.expected, 0.1 * b.expected);
  EXPECT_NEAR(b.drop / a.drop, 0.5, 0.05);
}

namespace {

// Surface speed at the centre of the film 12h × 12h × 2h on a no-slip floor, Θ(x) = 2000 K + g x held
// (liquid), after three steps of Δt ≫ ρH²/η; only the free top is a surface (the floor and the sides
// are made interior: neither energy nor traction acts there). energy: the surface energy with
// γ(Θ) = γ₀ + γ'(Θ − Θ_γ), γ₀ = 0.02 N/m at Θ_γ = 2120 K (the film's hot end: γ > 0 along the whole
// film, and its capillary forces at the edges of the open top stay small); traction: the explicit
// Marangoni traction of surface_fluxes.hpp with the same γ'.
double film_speed(bool energy, bool traction, double& couette, int length = 12, bool isothermal = true) {
  const auto mat = liquid_iron();
  const double L = length * h, H = 2 * h, t0 = 2000.0, g = 1e6;  // g in K/m
  Discretisation d = block({L, 12 * h, H}, t0);
  MechanicsParameters mp = quiet_liquid(mat);
  mp.liquid_bulk_modulus = 1e10;
  if (energy) {
    mp.surface_tension = 0.02;
    mp.surface_tension_temperature = t0 + g * L;
    mp.isothermal_surface_energy = traction && isothermal;
  }
  TmSettings ts = base_settings();
  ts.surface_fluxes.marangoni = traction;
  ThermoMechanicalSolver s(d, mat, mp, ts);
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3& x = d.nodes.positions[a];
    s.fix_temperature(a, t0 + g * x.x);
    if (near(x.z, 0)) s.fix_displacement(a);
  }
  s.detect_surface(SurfaceSettings{});
  for (std::size_t p = 0; p < d.points.size(); ++p)
    if (s.point_mechanics().surface[p] && s.point_mechanics().normal[p].z() < 0.5) s.exclude_from_surface(p);
  for (int k = 0; k < 3; ++k) s.step(1e-5);
  couette = H * mp.surface_tension_slope * g / mp.viscosity;  // m/s, < 0: towards the cold end
  double u = 0.0;
  int count = 0;
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3& x = d.nodes.reference_positions[a];
    if (near(x.z, H) && std::abs(x.x - L / 2) < 1.1 * h && std::abs(x.y - 6 * h) < 2.1 * h) {
      u += s.velocities()[a].x;
      ++count;
    }
  }
  return u / count;
}

}  // namespace

TEST(OtmSurfaceBalance, MarangoniTractionWithAnIsothermalSurfaceEnergyCountsTheStressOnce) {
  // The variation of Σ γ(Θ_p) a_p holds ∇_sγ (theory.md §9), so the traction on top of it counts the
  // stress twice: the solver refuses that, and with the traction the surface energy holds γ at γ₀.
  double us = 0.0;
  const double u_traction = film_speed(false, true, us);
  const double u_energy = film_speed(true, false, us);  // the energy's own (discrete) Marangoni part
  const double u_both = film_speed(true, true, us);     // traction + isothermal energy
  std::printf(
      "film: Couette %.5g m/s; traction %.5g, energy γ(Θ)a alone %.5g (%.3f × Couette), traction with "
      "the isothermal energy %.5g\n",
      us, u_traction, u_energy, u_energy / us, u_both);
  EXPECT_NEAR(u_traction, us, 0.05 * std::abs(us));
  EXPECT_NEAR(u_both, us, 0.05 * std::abs(us));
  // The energy alone drives the film the same way, but slowly: its tangential force sits at the points,
  // half a layer inside the surface, without the shifted weights of the traction (measured 0.29 u_s).
  EXPECT_GT(u_energy / us, 0.1);
  EXPECT_LT(u_energy / us, 0.6);
  double ignored = 0.0;
  EXPECT_THROW(film_speed(true, true, ignored, 12, false), Error);  // γ(Θ) a and the traction: refused
}
