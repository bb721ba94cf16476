#pragma once
// Local maximum-entropy (LME) shape functions (Arroyo & Ortiz 2006; docs/reference.md §5.2; thesis §4.1).
//
//   p_a(x) = exp(−β|x − x_a|² + λ·(x − x_a)) / Z,   Z = Σ_b exp(−β|x − x_b|² + λ·(x − x_b)),
//   β = γ/h² (h: nodal spacing), λ(x) = argmin log Z, found by Newton on
//   r(λ) = Σ_a p_a (x − x_a) = 0 with the Hessian J = Σ_a p_a (x − x_a)⊗(x − x_a) − r⊗r,
//   gradients (constant β): ∇p_a = −p_a J⁻¹ (x − x_a).
// Support: node a belongs to the neighbourhood of x if |x − x_a| ≤ r_s with
//   r_s = h √(−ln TOL / γ) · enlarge     (TOL: LME tolerance; enlarge: the thesis's factor, default 1.01)
// Properties (to round-off once Newton has converged): Σ p_a = 1, Σ p_a x_a = x, Σ ∇p_a = 0,
// Σ x_a ⊗ ∇p_a = I. The point must lie inside the convex hull of its neighbours.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "slmsim/core/vec3.hpp"

namespace slmsim::otm {

struct LmeParameters {
  double gamma = 1.8;               // γ: locality (β = γ/h²)
  double tolerance = 1e-6;          // TOL of the support radius
  double enlarge = 1.01;            // enlarge factor on the support radius (thesis §4.5)
  double newton_tolerance = 1e-14;  // |r| / h at which Newton stops
  int max_iterations = 100;
};

/// r_s = h √(−ln TOL/γ) · enlarge (m).
double support_radius(const LmeParameters& parameters, double spacing);

struct LmeResult {
  bool converged = false;
  int iterations = 0;
  Vec3 lambda{0, 0, 0};
  double residual = 0.0;  // |r| at the end (m)
};

/// Shape functions at x for the neighbour nodes `nodes` (dimension 1, 2 or 3: only the first
/// `dimension` coordinates are used). Writes p (size n) and, if non-empty, the gradients
/// (size n; unused components are zero). Does not throw; check `converged`.
LmeResult lme_shape_functions(const Vec3& x, std::span<const Vec3> nodes, double beta,
                              const LmeParameters& parameters, std::span<double> p, std::span<Vec3> gradients,
                              int dimension = 3);

/// Neighbourhoods and LME data of a set of evaluation points (material points or surface
/// quadrature points) in compressed rows: the neighbours of point q are
/// nodes[offsets[q] .. offsets[q+1]) (ascending node ids), with N_a(x_q) and ∇N_a(x_q).
struct ShapeFunctions {
  std::vector<std::size_t> offsets{0};
  std::vector<std::uint32_t> nodes;
  std::vector<double> values;
  std::vector<Vec3> gradients;
  double spacing = 0.0;
  double beta = 0.0;
  double support_radius = 0.0;
  int max_newton_iterations = 0;  // over all points
  std::size_t size() const { return offsets.size() - 1; }
  std::size_t neighbours(std::size_t q) const { return offsets[q + 1] - offsets[q]; }
  /// Σ_a N_a(x_q) u_a for a nodal field u.
  double interpolate(std::size_t q, std::span<const double> nodal) const;
};

/// Radius search (nanoflann k-d tree over the nodes) and LME at every point, in parallel over
/// points (results independent of thread count). Throws slmsim::Error (physics) naming the
/// point when it has fewer than 4 neighbours or Newton fails (point outside the nodes' hull).
/// skip (empty, or one flag per point): flagged points get no neighbours (an empty row), e.g. the
/// vaporised points that the thermo-mechanical solver has removed from the body.
/// failed (non-null): the points whose LME data cannot be built are listed there instead of throwing
/// (their rows are then not valid shape functions).
ShapeFunctions build_shape_functions(std::span<const Vec3> points, std::span<const Vec3> node_positions,
                                     double spacing, const LmeParameters& parameters,
                                     std::span<const std::uint8_t> skip = {},
                                     std::vector<std::size_t>* failed = nullptr);

/// Distance (m) from each point to its nearest other point (k-d tree); points flagged in skip (empty or
/// one per point) are neither queried (+inf) nor found. +inf for a point without a partner.
std::vector<double> nearest_point_distances(std::span<const Vec3> points,
                                            std::span<const std::uint8_t> skip = {});

}  // namespace slmsim::otm
