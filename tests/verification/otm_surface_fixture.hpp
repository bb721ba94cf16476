// Shared set-up of the OTM surface-flux oracles (test_otm_surface_fluxes.cpp and
// test_otm_surface_balance.cpp): the solver settings and the block generator they both use.
#pragma once

#include "slmsim/material/vapour.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/tm_solver.hpp"
#include "slmsim/surface/surface_physics.hpp"

namespace slmsim::otm::testing {

/// Tight tolerances, no LME rebuilds, iron's vapour data; liquids get hourglass control with
/// μ_eff = η/Δt (zero for affine fields).
inline TmSettings surface_base_settings() {
  TmSettings s;
  s.lme.gamma = 4.0;
  s.stabilisation = 2.0;
  s.displacement_tolerance = 1e-10;
  s.temperature_tolerance = 1e-9;
  s.residual_tolerance = 1e-13;
  s.rebuild_shape_functions = false;
  s.surface_fluxes.vapour = surface::EvaporationParameters::of(material::vapour_data("iron"));
  return s;
}

/// A box [0, hi] at spacing `spacing`, density 7000 kg/m³, uniform temperature `theta`.
inline Discretisation surface_block(const Vec3& hi, double theta, double spacing) {
  GeneratorSettings g;
  g.spacing = spacing;
  g.density = 7000.0;
  g.initial_temperature = theta;
  return generate(box_body({0, 0, 0}, hi), g);
}

}  // namespace slmsim::otm::testing
