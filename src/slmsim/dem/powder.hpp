#pragma once
// Powder generation (thesis §3.5): radii from a distribution, particles placed
// systematically (a jittered lattice without overlap) in a container, then dropped
// under gravity until settled (driven by the powder-bed scenario).
#include <cstdint>
#include <string>
#include <vector>

#include "slmsim/core/vec3.hpp"

namespace slmsim::dem {

enum class RadiusDistributionKind { uniform, normal, lognormal };

struct RadiusDistribution {
  RadiusDistributionKind kind = RadiusDistributionKind::uniform;
  double r_min = 60e-6;  // truncation (and range of the uniform distribution), m
  double r_max = 70e-6;
  double mean = 65e-6;  // normal: mean radius; lognormal: mean radius of the distribution
  double sigma = 3e-6;  // normal: standard deviation; lognormal: standard deviation of the radius
};

/// Log-normal parameters (μ, σ of ln r) from D10/D50/D90 diameters (least squares on the
/// two-sided quantiles: μ = ln(D50/2), σ from D90/D10).
RadiusDistribution lognormal_from_quantiles(double d10, double d50, double d90, double r_min, double r_max);

/// Draws n radii, truncated to [r_min, r_max] by rejection; deterministic for (seed).
std::vector<double> sample_radii(const RadiusDistribution& dist, std::size_t n, std::uint64_t seed);

struct LatticeFill {
  Vec3 lo, hi;          // container interior
  double bottom = 0.0;  // height of the first lattice layer's lower edge (m above lo.z)
  double gap = 0.02;    // lattice spacing = 2 r_max (1 + gap)
  double jitter = 0.5;  // random offset up to jitter·gap·r_max per axis
};

/// Lattice positions for n particles of radii ≤ r_max; throws slmsim::Error with the
/// capacity when they do not fit into the container.
std::vector<Vec3> lattice_positions(const LatticeFill& fill, double r_max, std::size_t n, std::uint64_t seed);
/// How many particles of radius ≤ r_max the lattice holds.
std::size_t lattice_capacity(const LatticeFill& fill, double r_max);

/// Static wall particles tiling the floor and four sides of the box (thesis §3.2), centres
/// one radius outside the interior so their surfaces form the walls.
std::vector<Vec3> wall_particle_positions(const Vec3& lo, const Vec3& hi, double radius);

}  // namespace slmsim::dem
