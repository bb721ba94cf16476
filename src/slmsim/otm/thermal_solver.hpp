#pragma once
// Implicit OTM thermal solver (thesis §4.1, eq. 51–53 without the mechanical coupling term;
// docs/reference.md §5.3). Unknowns: nodal temperatures Θ_a; Θ_p = Σ_a N_a(x_p) Θ_a at the material
// points, which are the quadrature points. Residual of node a over a step Δt (θ-method):
//
//   R_a = [E_a(Θ^{n+1}) − E_a(Θ^n)]/Δt + θ c_a(Θ^{n+1}) + (1 − θ) c_a(Θ^n) − f_a − g_a
//   E_a = Σ_p N_a(x_p) m_p H(Θ_p)            (consistent capacity: enthalpy at the points), or
//   E_a = M_a H(Θ_a), M_a = Σ_p N_a(x_p) m_p  (lumped capacity)
//   c_a = Σ_p V_p k(Θ_p) ∇N_a(x_p)·∇Θ_p       (conduction, eq. 51/52)
//   f_a = Σ_p N_a(x_p) P_p                    (volume heat source: P_p = r_p V_p in W, eq. 57)
//   g_a = Σ_s N_a(x_s) q_s A_s                (Neumann flux q_s into the body, W/m², at surface
//                                              quadrature points with areas A_s)
// Lumped capacity is the default: with one material point per cell (the usual OTM quadrature)
// the consistent capacity Nᵀ diag(m c) N and the conduction matrix share zero-energy modes and the
// tangent is singular; the lumped M_a > 0 keeps it positive definite. The consistent variant needs
// GeneratorSettings::points_per_edge ≥ 2.
// θ = 1: backward Euler; θ = ½: Crank–Nicolson. P_p and q_s are the averages over the step
// (energy / Δt), so a heat source given as an energy per step enters exactly. H(Θ) is the
// material's exact enthalpy with latent heats (material::ApparentHeatCapacity); Newton on Θ uses
// c_app = dH/dΘ in the capacity tangent and k(Θ_p) frozen at the iterate in the conduction
// tangent (the dk/dΘ term is left out to keep the matrix symmetric; the residual is exact, so the
// converged solution is not affected). A backtracking line search on |R| guards the jumps of
// c_app at the latent windows. Dirichlet nodes are eliminated.
//
// Stabilisation (thermal analogue of the hourglass control of docs/reference.md §5.4; docs/theory.md):
// with smooth LME functions sampled at few material points the conduction matrix has
// near-zero-energy nodal modes (measured on a 40 µm sphere, h = 5 µm: slowest non-constant
// mode 10⁻⁵ of the physical l = 1 mode with one point per cell, 0.03 with eight), so the nodes
// never equilibrate. The term
//   Π_s = Σ_p (c_p/2) Σ_a N_a(x_p) ε_pa²,  ε_pa = Θ_a − Θ_p − ∇Θ_p·(x_a − x_p),  c_p = τ_s k_p V_p / h²
// vanishes for every linear field (consistency and the patch test are kept) and for constants
// (Σ_a ∂Π_s/∂Θ_a = 0: the energy ledger is untouched); it penalises the non-affine part of the
// nodal field around each point. Its residual is added to c_a:
//   s_a = Σ_p c_p [N_a ε_pa − N_a Σ_b N_b ε_pb − ∇N_a·Σ_b N_b ε_pb (x_b − x_p)].
// τ_s = 1 (default) lifts all spurious modes above the physical l = 1 mode.
//
// Newton: the direction is d = −J⁻¹R with the SPD tangent J (c_app, frozen k and c_p). The
// residual is (for frozen k) the gradient of a convex functional
// Φ = Σ m/Δt [G(Θ) − H^n Θ] + ½ Θᵀ(K + S)Θ − fᵀΘ (G' = H), so the step length s solves
// φ'(s) = R(Θ + s d)·d = 0 (exact line search, Illinois regula falsi, accepted when
// φ'(s) ≤ 0.1 |φ'(0)|). This makes the iteration converge monotonically across the kinks of H
// at the latent windows, where plain Newton cycles. Convergence is declared on a full step only.
//
// Energy: since Σ_a N_a = 1 and Σ_a ∇N_a = 0, Σ_a R_a = ΔS/Δt − P − Q_N − Q_D with the stored
// energy S = Σ_p m_p H(Θ_p) (consistent) or Σ_a M_a H(Θ_a) (lumped); the free residuals vanish
// at convergence, and the Dirichlet reactions are the boundary heat flow Q_D. The ledger
// S − S_0 = absorbed + Neumann + Dirichlet holds to the Newton tolerance.
//
// Linear solver: SimplicialLDLT (the pattern is analysed once) or ConjugateGradient with a
// diagonal or incomplete-Cholesky preconditioner (docs/otm.md has the measurements).
// Determinism: assembly is serial in point order (Eigen products), residuals are summed per
// node in point order; results do not depend on the thread count. Under MPI (mpirun -np N) the
// conduction and the matrix-free product are computed per rank for its own nodes (a slab partition)
// in the same point order and gathered: with the matrix-free path the results are bit-identical for
// any rank count; the PETSc path solves on all ranks (linear_solver.hpp), to its tolerance.
#include <Eigen/Sparse>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/parallel.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/linear_solver.hpp"
#include "slmsim/otm/lme.hpp"

namespace slmsim::otm {

enum class TimeScheme { backward_euler, crank_nicolson };
enum class CapacityModel { consistent, lumped };
/// matrix_free: Jacobi-preconditioned CG applying Nᵀ D_c N + θ Gᵀ D_k G (or the lumped diagonal)
/// without assembling; the others assemble the tangent (Eigen products) first.
enum class LinearSolverKind { matrix_free, direct, cg_diagonal, cg_incomplete_cholesky };

struct ThermalSettings {
  TimeScheme scheme = TimeScheme::backward_euler;
  CapacityModel capacity = CapacityModel::lumped;
  LinearSolverKind linear_solver = LinearSolverKind::matrix_free;
  double temperature_tolerance = 1e-9;  // K: Newton stops when max |ΔΘ| falls below
  double residual_tolerance = 1e-11;    // or when max |R| ≤ this × Σ|P_p| + Σ|q_s A_s| (W): the energy
                                        // error per step is then below this fraction of the input
  int max_newton_iterations = 40;
  double cg_tolerance = 1e-12;  // relative residual of the CG solves
  int max_cg_iterations = 20000;
  double stabilisation = 1.0;  // τ_s of the nodal-mode stabilisation (0: off); see above
  // backend petsc: the assembled tangent is solved by PETSc (CG + GAMG by default; linear_solver.hpp)
  // instead of linear_solver's Eigen path.
  LinearSolverSettings linear;
};

/// Cumulative energies (J) since the start.
struct ThermalLedger {
  double initial_stored = 0.0;  // S_0
  double stored = 0.0;          // S − S_0
  double absorbed = 0.0;        // Σ P_p Δt (volume sources)
  double neumann = 0.0;         // Σ q_s A_s Δt (into the body)
  double dirichlet = 0.0;       // heat that entered through Dirichlet nodes (negative: outflow)
  double imbalance() const { return stored - (absorbed + neumann + dirichlet); }
};

struct StepReport {
  int newton_iterations = 0;
  int linear_iterations = 0;  // CG iterations over the step
  double max_temperature_change = 0.0;
  double residual = 0.0;            // max |R| over free nodes at the end (W)
  std::size_t worst_node = 0;       // node with the largest |R|
  int line_search_evaluations = 0;  // residual evaluations of the line searches
  bool converged = false;
};

/// Surface quadrature for Neumann fluxes: points (inside the nodes' hull) and areas (m²).
struct SurfaceQuadrature {
  std::vector<Vec3> points;
  std::vector<Vec3> normals;  // outward unit normals (for output / later reflection)
  std::vector<double> areas;
};
/// Equal-area quadrature on a sphere (Fibonacci points; Σ A_s = 4πR² exactly to rounding).
SurfaceQuadrature sphere_surface_quadrature(const Vec3& centre, double radius, std::size_t count);

class ThermalSolver {
 public:
  /// `d` and `shape` must outlive the solver (d.nodes.temperature is the state it updates).
  ThermalSolver(Discretisation& d, const ShapeFunctions& shape, const material::Material& material,
                const ThermalSettings& settings);

  /// Prescribes Θ at node a (kept for all later steps).
  void fix_node(std::size_t a, double temperature);
  /// Attaches the surface quadrature used for Neumann fluxes (builds its LME data).
  void set_surface(SurfaceQuadrature surface, const LmeParameters& lme);
  const SurfaceQuadrature& surface() const { return surface_; }

  /// One step of length dt. point_power: P_p (W) per material point (empty: none);
  /// surface_flux: q_s (W/m², into the body) per surface point (empty: none).
  StepReport step(double dt, std::span<const double> point_power, std::span<const double> surface_flux = {});

  const ThermalLedger& ledger() const { return ledger_; }
  double time() const { return time_; }
  const ThermalSettings& settings() const { return settings_; }
  /// Stored energy S (J) of the current state.
  double stored_energy() const;
  /// Θ_p at the material points (also written to d.points.temperature after each step).
  const std::vector<double>& point_temperatures() const { return d_.points.temperature; }
  std::size_t free_count() const { return free_.size(); }
  double last_assembly_seconds() const { return assembly_seconds_; }
  double last_solve_seconds() const { return solve_seconds_; }
  /// Conduction plus stabilisation heat flow c_a (W) of a nodal field (all nodes), for tests.
  std::vector<double> internal_heat_flow(const std::vector<double>& nodal_temperature) const;
  /// Checkpoint: nodal and point temperatures, ledger, time and the Crank–Nicolson state
  /// (the discretisation, shape functions and Dirichlet nodes are rebuilt from the scenario).
  void serialize(BinaryWriter& w) const;
  void restore(BinaryReader& r);
  /// When set, a step whose Newton iteration fails returns the report (converged = false) with
  /// the last iterate as the state instead of throwing (the caller stops the run).
  void set_throw_on_failure(bool on) { throw_on_failure_ = on; }
  /// Convergence of the PETSc solves so far (empty for the Eigen paths) and the solver's name.
  const LinearSolveStats& linear_stats() const;
  std::string linear_description() const;

 private:
  using SpMat = Eigen::SparseMatrix<double, Eigen::RowMajor>;
  using SpMatCol = Eigen::SparseMatrix<double>;
  void build_operators();
  void update_points(const std::vector<double>& theta, std::vector<double>& theta_p) const;
  /// c_a(Θ) for all nodes; also returns k_p.
  void conduction(const std::vector<double>& theta, const std::vector<double>& theta_p,
                  std::vector<double>& c, std::vector<double>& k_p) const;
  /// Residual at all nodes; returns max |R| over the free ones.
  double residual(const std::vector<double>& theta, std::vector<double>& theta_p, double dt,
                  std::span<const double> power, std::span<const double> flux, std::vector<double>& r,
                  std::vector<double>& k_p) const;
  void assemble_tangent(const std::vector<double>& theta, const std::vector<double>& theta_p,
                        const std::vector<double>& k_p, double dt);
  void solve(const Eigen::VectorXd& rhs, Eigen::VectorXd& x);
  void prepare_matrix_free(const std::vector<double>& theta, const std::vector<double>& theta_p,
                           const std::vector<double>& k_p, double dt);
  void apply_matrix_free(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;
  /// Diagonal of S on the free nodes (added to d).
  void stabilisation_diagonal(Eigen::VectorXd& d) const;
  void set_stabilisation_coefficients(const std::vector<double>& k_p);
  std::vector<double> stab_c_;  // c_p frozen for the tangent
  // Memory: nothing is kept per shape-function entry beyond the ShapeFunctions (36 bytes); the offsets
  // x_a − x_p are recomputed from the positions (the same bits), the free index is looked up per node.
  std::vector<std::int32_t> free32_;  // node -> free index (−1: Dirichlet)
  /// x_a − x_p of shape-function entry e of point p.
  Vec3 offset(std::size_t p, std::size_t e) const {
    return d_.nodes.positions[sf_.nodes[e]] - d_.points.positions[p];
  }
  /// The default path: Jacobi CG applying the tangent without assembling it (no sparse operators).
  bool matrix_free() const {
    return settings_.linear_solver == LinearSolverKind::matrix_free &&
           settings_.linear.backend == LinearBackend::eigen;
  }
  void build_sparse_operators();
  /// Scratch for one point's offsets: the serial point loops compute them once and read them twice.
  Vec3* offset_buffer(std::size_t n) const {
    if (offset_buffer_.size() < n) offset_buffer_.resize(n);
    return offset_buffer_.data();
  }
  mutable std::vector<Vec3> offset_buffer_;
  std::vector<std::array<double, 6>> moments_;  // J_p = Σ_a N_a d_pa d_paᵀ (xx yy zz xy xz yz)
  // MPI (core/parallel.hpp): the nodes are cut in slabs; this rank computes the conduction and the
  // matrix-free product for its own nodes only, summing, in point order, the points whose support
  // reaches one of them (so each row is summed exactly as on one rank), and gathers the rest.
  bool distributed_ = false;
  parallel::Partition node_part_, free_part_;
  std::vector<std::uint32_t> my_points_;  // points with an entry on an own node, increasing
  std::vector<std::uint8_t> node_mine_;   // per node: it is this rank's
  template <bool Distributed>
  void conduction_points(const std::vector<double>& theta, const std::vector<double>& theta_p,
                         std::vector<double>& c, std::vector<double>& k_p) const;
  template <bool Distributed>
  void apply_points(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;
  bool throw_on_failure_ = true;
  Eigen::VectorXd mf_wk_, mf_wc_, mf_diag_cap_, mf_precond_;
  mutable Eigen::VectorXd mf_tmp3_, mf_tmp1_;
  int linear_iterations_ = 0;

  Discretisation& d_;
  const ShapeFunctions& sf_;
  const material::Material& material_;
  ThermalSettings settings_;
  std::vector<double> fixed_value_;
  std::vector<std::ptrdiff_t> free_index_;  // node -> free index, −1 for Dirichlet
  std::vector<std::size_t> free_;
  std::vector<double> lumped_mass_;  // M_a
  SurfaceQuadrature surface_;
  ShapeFunctions surface_sf_;
  bool has_surface_ = false;
  // Operators on the free nodes: N_f (points × free), G_f (3 points × free) and transposes.
  SpMatCol n_free_,
      g_free_;  // column-major: Eigen runs these products serially (no thread spin on small systems)
  SpMatCol n_free_t_, g_free_t_;
  SpMatCol tangent_;
  bool pattern_analysed_ = false;
  Eigen::SimplicialLDLT<SpMatCol> ldlt_;
  LinearSolverHandle petsc_;  // ThermalSettings::linear.backend = petsc
  // State of step n.
  std::vector<double> old_energy_;      // per point m_p H(Θ_p^n) (consistent) or per node M_a H(Θ_a^n)
  std::vector<double> old_conduction_;  // c_a(Θ^n) for Crank–Nicolson
  bool old_conduction_valid_ = false;
  bool operators_dirty_ = true;
  ThermalLedger ledger_;
  double time_ = 0.0;
  double assembly_seconds_ = 0.0, solve_seconds_ = 0.0;
};

}  // namespace slmsim::otm
