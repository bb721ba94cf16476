#pragma once
// Surface detection of OTM material points (docs/reference.md §5.5, option (a)) and the analytic surface
// areas used to calibrate the surface-energy elements (docs/otm_mechanics.md).
//
// A point p is a surface point when the volume-weighted centroid of the other points within
// r_d = radius_factor·h lies farther than threshold·h from x_p: o_p = x_p − Σ_q V_q x_q / Σ_q V_q,
// |o_p| > threshold·h. Its outward normal is o_p/|o_p|. On a lattice with one point per cell
// (r_d = 1.5h: 18 neighbours inside) an interior point has o_p = 0 exactly, a point on a flat face
// has |o_p| = 5h/13 ≈ 0.38h, so the default threshold 0.2 separates them.
// Raw area of a surface point: V_p/h (a full cell on a flat face: h²). When the exact area A of the
// body is known, all raw areas are scaled by one factor so that Σ a_p = A (then the discrete
// surface energy of a sphere is exact, and so is the Laplace pressure by the virial identity).
// Units: m, m², m³.
#include <Eigen/Dense>
#include <cstdint>
#include <span>
#include <vector>

#include "slmsim/core/vec3.hpp"
#include "slmsim/otm/discretisation.hpp"

namespace slmsim::otm {

struct SurfaceSettings {
  double radius_factor = 1.5;  // r_d / h
  double threshold = 0.2;      // |o_p| / h above which p is a surface point
};

struct SurfacePoints {
  std::vector<std::uint8_t> surface;
  std::vector<Eigen::Vector3d> normal;
  std::vector<double> area;  // m² (0 for interior points)
  double raw_area = 0.0;     // Σ V_p/h before calibration
  std::size_t count = 0;
};

/// Detection as above (cell-list search, deterministic). exact_area ≤ 0: areas not calibrated.
SurfacePoints detect_surface(std::span<const Vec3> positions, std::span<const double> volumes, double spacing,
                             const SurfaceSettings& settings, double exact_area = 0.0);

/// Exact surface area of a union of spheres (pairwise lenses, no triple overlaps) and of a single box
/// without spheres; throws slmsim::Error (input) for other bodies.
double body_surface_area(const Body& body);

}  // namespace slmsim::otm
