#pragma once
// The DEM time step from the Hertz contact time (docs/reference.md §3.2).
#include "slmsim/material/material.hpp"

namespace slmsim::dem {

/// Estimated largest stable time step of the Hertz contact: t_c(v)/steps_per_contact for the
/// smallest pair (two particles of radius r_min, Young's modulus scaled by youngs_scale) at the
/// free-fall impact speed over the container height (at least 0.05 m/s).
double stable_time_step(const material::Material& m, double youngs_scale, double r_min,
                        double container_height, double gravity, double steps_per_contact);

}  // namespace slmsim::dem
