#pragma once
// Random beds of non-overlapping spheres (random sequential addition) for the laser tests,
// verification cases and benchmarks. Not a powder model: realistic beds come from dem/.
#include <cstdint>
#include <vector>

#include "slmsim/core/vec3.hpp"
#include "slmsim/laser/geometry.hpp"

namespace slmsim::laser {

struct SphereBed {
  std::vector<Vec3> centres;
  std::vector<double> radii;
  AbsorberView view() const { return {centres, radii, {}}; }
};

/// `count` spheres with radii uniform in [r_min, r_max], centres such that each sphere lies
/// inside `box`, no two overlapping. Reproducible for a seed. Throws slmsim::Error if the box
/// is too full (more than 200 failed attempts per sphere on average).
SphereBed random_sphere_bed(std::size_t count, double r_min, double r_max, const Box& box,
                            std::uint64_t seed);

/// A box of lateral size L × L and height L·height_ratio holding `count` spheres of mean
/// radius r_mean at the given packing (solid volume fraction), with its lower corner at
/// (−L/2, −L/2, 0).
Box bed_box(std::size_t count, double r_mean, double packing_fraction, double height_ratio);

}  // namespace slmsim::laser
