#pragma once
// Stabilisation of one-point OTM quadrature against zero-energy (hourglass-type) modes
// (docs/reference.md §5.4; our substitute for Weißenfels & Wriggers 2018, see docs/otm_mechanics.md).
//
// For a material point p with neighbour nodes m (shape functions N_m, gradients ∇N_m at x_p, all on
// the configuration n of the step start) and a nodal increment field u (displacement or
// temperature), the error between a node's increment and the point's affine prediction is
//   ε_pm = u_m − Σ_l N_l u_l − Σ_l (∇N_l·(x_m − x_p)) u_l = Σ_l C_ml u_l,
//   C_ml = δ_ml − N_l − ∇N_l·(x_m − x_p),
// and the stabilisation energy is Π_p = (c_p/2) Σ_m N_m |ε_pm|²  → stiffness c_p Cᵀ diag(N) C.
// ε = 0 for every affine field (first-order consistency of LME): the patch test is unaffected, and
// Σ_l C_ml = 0, so the forces sum to zero (momentum and energy conserved).
// Coefficient: c_p = β μ_eff V_p / h² (N/m) for displacements, μ_eff = (1 − φ) μ + φ η/Δt;
// c_p = β k V_p / h² (W/K) for temperatures.
#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <span>

#include "slmsim/core/vec3.hpp"
#include "slmsim/otm/lme.hpp"

namespace slmsim::otm {

/// Cᵀ diag(N) C (n × n) for one point (dimensionless).
Eigen::MatrixXd hourglass_stiffness(std::span<const double> N, std::span<const Vec3> gradients,
                                    std::span<const Vec3> node_positions, const Vec3& point);

/// Σ_p c_p (Cᵀ diag(N) C)_p over all points, as a scalar-field matrix over the nodes.
Eigen::SparseMatrix<double> hourglass_matrix(const ShapeFunctions& sf, std::span<const Vec3> node_positions,
                                             std::span<const Vec3> points,
                                             std::span<const double> coefficients);

}  // namespace slmsim::otm
