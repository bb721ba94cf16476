#pragma once
// Thermo-mechanics of OTM material points (thesis §4.1 eq. 49–51; docs/reference.md §5.1, §5.3;
// docs/otm_mechanics.md). Updated Lagrangian relative to the configuration n of the step start.
//
// Kinematics: ΔF = I + Σ_a Δu_a ⊗ ∇ₙN_a(x_p), F = ΔF F_n, J = det F, V = det ΔF V_n.
// Solid (Miehe/Simo–Miehe free energy, docs/reference.md §5.3):
//   ψ = U(J) + μ/2 (tr b̄ − 3) − 3α(Θ − Θ₀) U'(J) + thermal part,   U = κ/2 [½(J² − 1) − ln J],
//   τ_s = J [U'(J) − 3α(Θ − Θ₀) U''(J)] I + μ dev b̄,  b̄ = J^{-2/3} F Fᵀ.
// Liquid (weakly compressible Newtonian fluid; η of liquid iron, docs/materials.md §2):
//   τ_l = J [U_l'(J) − 3α(Θ − Θ₀) U_l''(J)] I + 2 η J dev d,  d = (I − (ΔF ΔFᵀ)⁻¹)/(2Δt)
//   (backward-Euler rate of the incremental Almansi strain: objective, zero for a rigid increment).
// Blend over the melting interval with the liquid fraction φ(Θ) (linear from solidus to liquidus):
//   τ = (1 − φ) τ_s + φ τ_l.
// Per point the solver works with 13 local variables z = (ΔF (row-major, 9), Θ_p, G = Σ_a Θ_a ∇ₙN_a (3)),
// all linear in the nodal unknowns, and 13 local "forces" w(z) such that the nodal residuals are
// R = Σ_p Bᵀ_p w_p and the tangent is Σ_p Bᵀ_p (∂w/∂z) B_p:
//   w[0..8]  = V₀ τ ΔF^{-T}  (+ γ(Θ) ∂a/∂ΔF on surface points)    → R^u_a = w_F ∇ₙN_a  (N)
//   w[9]     = V₀ 3α Θ U_b''(J) [(J − J_n) − J_f'(Θ)(Θ − Θ_n)]/Δt  (structural heating, eq. 51 first
//              term, in the form that goes with the c_p table: −3αΘ V ṗ, the free expansion J_f(Θ)
//              subtracted, docs/theory.md)  → R^Θ_a += N_a w_9 (W)
//   w[10..12]= V_n det ΔF k(Θ) ΔF⁻¹ΔF^{-T} G  (conduction on the current configuration) → R^Θ_a += ∇ₙN_a·w_G
//   (W)
// ∂w/∂z is the exact (consistent) tangent, computed by forward-mode automatic differentiation of the
// same code that evaluates w (Eigen AutoDiffScalar), so it cannot drift from the residual.
// Surface points carry an area a_n and unit normal n_n (current configuration); Nanson:
//   a = det ΔF |ΔF^{-T} n_n| a_n,  surface energy γ(Θ) a,  ∂a/∂ΔF = a (I − m⊗m) ΔF^{-T}, m = ΔF^{-T}n_n/|·|.
// Units: SI (Pa, Pa s, 1/K, K, m, m^3, N/m, W/(m K)).
#include <Eigen/Dense>
#include <cstdint>
#include <limits>
#include <vector>

#include "slmsim/material/material.hpp"

namespace slmsim::otm {

struct MechanicsParameters {
  // Solid iron (docs/materials.md §1): G = 82 GPa, K = 170 GPa, α = 11.8e-6 1/K.
  double shear_modulus = 82e9;         // μ (Pa)
  double bulk_modulus = 170e9;         // κ (Pa)
  double liquid_bulk_modulus = 170e9;  // κ_l (Pa): weakly compressible liquid (may be reduced: sound speed)
  double viscosity = 5.85e-3;  // η (Pa s), liquid iron at 1811 K (Assael 2006, docs/materials.md §2)
  double expansion = 11.8e-6;  // α (1/K), linear
  double reference_temperature = 300.0;  // Θ₀ (K): stress-free temperature of the solid
  double solidus = 1806.0;               // K: φ = 0 below
  double liquidus = 1816.0;              // K: φ = 1 above
  // γ(Θ) = max(γ₀ + dγ/dΘ (Θ − Θ_γ), 0) (Brillo & Egry 2005, docs/materials.md §2)
  double surface_tension = 1.92;                 // γ₀ (N/m)
  double surface_tension_slope = -3.97e-4;       // dγ/dΘ (N/(m K))
  double surface_tension_temperature = 1811.15;  // Θ_γ (K)
  // γ ≡ γ₀ in the surface energy (its force then is the normal capillary force only): set with the
  // explicit Marangoni traction (SurfaceFluxSettings::marangoni), which otherwise counts ∇_sγ a second
  // time through the variation of Σ γ(Θ_p) a_p (docs/theory.md §9).
  bool isothermal_surface_energy = false;
  // Temperature dependence (docs/otm_mechanics.md, "Temperature-dependent solid and liquid"):
  // μ(Θ) = μ E(Θ)/E(Θ₀), κ(Θ) = κ E(Θ)/E(Θ₀) (ν constant) with this table of E(Θ)/E(Θ₀); empty: the
  // moduli above at every temperature (a constant table: that factor).
  material::Table modulus_factor{1.0};
  // η(Θ) = η 10^{B (1/Θ − 1/Θ_m)} (Arrhenius form of Assael et al. 2006) with B this (K) and Θ_m =
  // viscosity_temperature; 0: η constant.
  double viscosity_activation = 0.0;
  double viscosity_temperature = 1811.0;
};

/// The parameters of a material: μ, κ from E, ν at the reference temperature, E(Θ)/E(Θ₀), η (and its
/// activation), α, γ and dγ/dΘ, the melting interval. Throws slmsim::Error when the material leaves
/// liquid_viscosity, thermal_expansion or surface_tension at 0 (no field keeps the iron default above).
MechanicsParameters mechanics_parameters(const material::Material& m);

/// Liquid fraction φ(Θ) in [0, 1] (linear between solidus and liquidus).
double liquid_fraction(const MechanicsParameters& p, double theta);
double surface_tension(const MechanicsParameters& p, double theta);
/// μ(Θ) = μ E(Θ)/E(Θ₀) of the solid and η(Θ) of the liquid (Pa, Pa s).
double shear_modulus(const MechanicsParameters& p, double theta);
double viscosity(const MechanicsParameters& p, double theta);

/// Per-point mechanical state that the thermal store does not hold.
struct PointMechanics {
  std::vector<Eigen::Matrix3d>
      F;  // deformation gradient (elastic history; reset to J^{1/3} I when fully liquid)
  std::vector<double> initial_volume;   // V₀ (m^3) of the reference (undeformed) configuration = V / det F
  std::vector<std::uint8_t> surface;    // 1: surface point
  std::vector<double> area;             // a (m^2), current surface area represented by the point
  std::vector<Eigen::Vector3d> normal;  // n, current outward unit normal
  std::vector<Eigen::Matrix3d> cauchy;  // σ (Pa) after the last step (output)
  std::size_t size() const { return F.size(); }
  void resize(std::size_t n);
};

using LocalVector = Eigen::Matrix<double, 13, 1>;
using LocalMatrix = Eigen::Matrix<double, 13, 13>;

/// Everything a point's local response needs besides z.
struct LocalContext {
  Eigen::Matrix3d F_n = Eigen::Matrix3d::Identity();
  double volume_n = 0.0;  // V_n (m^3)
  double dt = 1.0;        // s
  // Θ_p at the step start (K): the structural heating is −3αΘ V ṗ with ṗ relative to free thermal
  // expansion, which needs Θ̇ = (Θ − Θ_n)/Δt; NaN: Θ̇ taken as 0 (the pure 3αΘ U'' J̇ term).
  double theta_n = std::numeric_limits<double>::quiet_NaN();
  bool surface = false;
  double area_n = 0.0;
  Eigen::Vector3d normal_n = Eigen::Vector3d::UnitZ();
  const material::Table* conductivity = nullptr;  // k(Θ); null: no conduction
};

/// w(z) and, if D is non-null, D = ∂w/∂z (exact, automatic differentiation).
void local_response(const MechanicsParameters& p, const LocalContext& c, const LocalVector& z, LocalVector& w,
                    LocalMatrix* D = nullptr);

/// z for ΔF, Θ_p, G.
LocalVector local_variables(const Eigen::Matrix3d& dF, double theta, const Eigen::Vector3d& G);

/// Kirchhoff stress τ (Pa) of the blended model at F = ΔF F_n (for tests and output).
Eigen::Matrix3d kirchhoff_stress(const MechanicsParameters& p, const Eigen::Matrix3d& F_n,
                                 const Eigen::Matrix3d& dF, double theta, double dt);

/// Free thermal expansion of the solid: J solving U'(J) = 3α(Θ − Θ₀) U''(J), i.e.
/// J (J² − 1) = 3α(Θ − Θ₀)(J² + 1) (stress-free volume ratio; Newton to round-off).
double free_expansion_volume_ratio(double alpha, double delta_theta);

/// Piecewise-linear table value and slope at x (slope 0 outside the tabulated range).
void table_value_slope(const material::Table& t, double x, double& value, double& slope);

}  // namespace slmsim::otm
