#pragma once
// Packing fraction of a settled bed: the solid volume fraction measured on a regular
// sampling grid (spacing h; the error of a regular grid falls like (h/r)² and is far below
// the statistical scatter of a bed for h = r_min/8).
#include <vector>

#include "slmsim/core/vec3.hpp"

namespace slmsim::dem {

/// Fraction of the box [lo, hi] covered by the spheres.
double solid_fraction(const std::vector<Vec3>& x, const std::vector<double>& r, const Vec3& lo,
                      const Vec3& hi, double h);  // x: centres, r: radii, h: sample spacing (m)

/// Mean surface height: average over an x-y column grid (cell ≈ one mean diameter) of the highest sphere top.
double surface_height(const std::vector<Vec3>& x, const std::vector<double>& r, const Vec3& lo,
                      const Vec3& hi);

struct PackingReport {
  double bulk = 0.0;     // away from walls (2 r_max) and surface/floor (2 r_max)
  double overall = 0.0;  // particle volume / (base area × mean surface height)
  double surface_height = 0.0;
};

PackingReport packing_report(const std::vector<Vec3>& x, const std::vector<double>& r, const Vec3& lo,
                             const Vec3& hi);

}  // namespace slmsim::dem
