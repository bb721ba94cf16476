#pragma once
// Internal to dem/thermal*.cpp: the per-pair and per-particle laws the thermal step and the
// stable-step estimate share (surface losses, gas and plate conductances) and two checks.

#include <algorithm>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/dem/thermal.hpp"
#include "slmsim/surface/surface_physics.hpp"

namespace slmsim::dem::thermal_detail {

// Surface loss L (W, positive = lost) and its derivative dL/dΘ of one exposed particle: the flux
// laws of surface/surface_physics.hpp times the exposed area.
inline double loss_area(const SurfaceLossParameters& s, double radius) {
  return (s.area == LossArea::sphere ? 4.0 : 1.0) * constants::pi * radius * radius;
}
inline surface::LossParameters loss_law(const SurfaceLossParameters& s) {
  return {s.emissivity, s.convection_coefficient, s.ambient_temperature};
}
inline double surface_loss(const SurfaceLossParameters& s, double radius, double t) {
  return loss_area(s, radius) * surface::loss_flux(loss_law(s), t);
}
inline double surface_loss_derivative(const SurfaceLossParameters& s, double radius, double t) {
  return loss_area(s, radius) * surface::loss_flux_derivative(loss_law(s), t);
}

inline void check_list(const Particles& p, const spatial::VerletList& list) {
  require(list.incident_offset().size() == p.size() + 1,
          "thermal: the neighbour list was built for another particle count; rebuild it after removing "
          "particles");
}

inline double largest_radius(const Particles& p) {
  double r = 0.0;
  for (double x : p.radius) r = std::max(r, x);
  return r;
}

// Gas conductance of a pair at the temperatures t_i, t_j (k_g and ℓ at their mean).
inline double pair_gas_conductance(const GasConductionParameters& g, const GasProperties& gp, double ri,
                                   double rj, double d, double ti, double tj) {
  const double re = 2.0 * ri * rj / (ri + rj);
  if (!(d - ri - rj < 2.0 * g.envelope * re)) return 0.0;  // the envelopes have parted: skip the pow()s
  const double tm = 0.5 * (ti + tj);
  return gas_conductance_pair(ri, rj, d, gp.conductivity(tm), gp.jump_length(tm, g.pressure, g.accommodation),
                              g.envelope);
}

// Conductance (W/K) between a particle and an isothermal plate: solid contact with the run's law,
// plus the gas lens when gas conduction is on. k_i = k(Θ_i); the plate's temperature where the particle
// touches it (a conducting plate: its top cell's) sets the gas's mean temperature.
inline double plate_conductance(const ThermalParameters& prm, const GasProperties& gp, const ThermalPlate& pl,
                                const Vec3& x, double r, double t, double k, double plate_temperature) {
  const double h = pl.above ? x.z - pl.height : pl.height - x.z;
  double c = plate_conductance_geometry(prm.law, prm.contact_radius, r, h) *
             combined_conductivity(prm.law, k, pl.conductivity);
  if (prm.gas.enabled) {
    const double tm = 0.5 * (t + plate_temperature);
    c += gas_conductance_plane(r, h, gp.conductivity(tm),
                               gp.jump_length(tm, prm.gas.pressure, prm.gas.accommodation), prm.gas.envelope);
  }
  return c;
}

}  // namespace slmsim::dem::thermal_detail
