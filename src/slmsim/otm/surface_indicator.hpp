#pragma once
// Surface points of an OTM body from the gradient of an LME-interpolated indicator (thesis §5 /
// Fig. 17 proposal for the ray coupling; docs/reference.md §1.3 and §5.5 option (b); docs/theory.md §6).
//
// Nodal indicator: the lumped L2 projection of the body's indicator χ onto the LME basis,
//   c_a = Σ_p N_a(x_p) V_p / h³.
// On the lattice ∫ N_a dx = h³ for a node whose support lies inside the body (the point–node
// offsets are symmetric and Σ_a N_a = 1), so c_a equals the global volume scale (≈ 1) there and
// falls towards 0 across the surface (a face node carries about half, a corner node an eighth).
// Interpolated gradient at the material points (the LME gradients of the shape functions):
//   ∇c(x_p) = Σ_a c_a ∇N_a(x_p),
// exactly 0 (to rounding, Σ_a ∇N_a = 0) where all nodes of a point's support carry the same c.
// Surface point: s_p = |∇c(x_p)| h > threshold; outward normal n_p = −∇c(x_p)/|∇c(x_p)|.
// The default threshold 0.2 lies between the measured layer statistics (tests/unit/
// test_otm_surface_indicator.cpp, docs/otm.md): on a sphere of radius 5h and a 10h × 9h × 8h box
// the outer layer has s ≥ 0.41 (flat faces ≈ 0.41, curved ≥ 0.49), points deeper than 3h/2 have
// s ≤ 0.083 (second layer at edges and corners), the bulk 0.
// Units: m, m³; c and s are dimensionless.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "slmsim/core/vec3.hpp"
#include "slmsim/otm/lme.hpp"

namespace slmsim::otm {

struct IndicatorSettings {
  double threshold = 0.2;  // |∇c| h above which a material point is a surface point
};

struct IndicatorSurface {
  std::vector<double> nodal;          // c_a (one per node)
  std::vector<Vec3> gradient;         // ∇c(x_p) (1/m, one per material point)
  std::vector<double> strength;       // s_p = |∇c(x_p)| h
  std::vector<std::uint8_t> surface;  // 1: surface point
  std::vector<Vec3> normal;           // outward unit normal of a surface point, 0 for the others
  std::size_t count = 0;              // surface points
};

/// Indicator, gradients, flags and normals as above, for the material points of `shape_functions`
/// (built at the points, with spacing h) with volumes `volumes` on `node_count` nodes.
/// Deterministic (serial scatter in point order). Throws slmsim::Error (input) for mismatched
/// sizes or a threshold ≤ 0.
IndicatorSurface indicator_surface(const ShapeFunctions& shape_functions, std::span<const double> volumes,
                                   std::size_t node_count, const IndicatorSettings& settings = {});

}  // namespace slmsim::otm
