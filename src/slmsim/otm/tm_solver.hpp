#pragma once
// Implicit thermo-mechanical OTM solver (thesis §4.1 eq. 49, 51, 53, 54; docs/reference.md §5.1, §5.3–5.5;
// docs/otm_mechanics.md). Unknowns per node a: the displacement increment u_a of the step (m) and,
// if `thermal`, the temperature Θ_a (K) at the step end. LME data of configuration n are frozen
// during the Newton iterations of the step n → n+1.
//
// Residuals (backward Euler on velocities, v^{n+1} = u/Δt; lumped masses M_a = Σ_p N_a m_p):
//   R^u_a = M_a (u_a/Δt − v_a^n)/Δt + Σ_p w_F,p ∇ₙN_a − M_a g + ∂Π_stab/∂u_a                     (N)
//   R^Θ_a = M_a [H(Θ_a) − H(Θ_a^n)]/Δt + Σ_p [N_a w_9,p + ∇ₙN_a·w_G,p] − Σ_p N_a P_p + ∂Π^Θ_stab/∂Θ_a (W)
// with the point quantities w of mechanics.hpp (stress, surface tension, structural heating,
// conduction on the current configuration) and the hourglass stabilisation of stabilisation.hpp.
// Newton–Raphson on the full coupled system with the exact Jacobian (the local tangents by
// automatic differentiation, eq. 54 with all four blocks), a backtracking line search on the
// Jacobi-scaled residual norm (each row in units of its Newton tolerance), Dirichlet dofs eliminated
// (identity rows).
// After convergence: points move with the shape functions, F ← ΔF F, V ← det ΔF V, ρ = m/V, surface
// areas and normals by Nanson, nodes move by u; the LME functions are rebuilt on the moved nodes.
// Across the rebuild the nodes keep their velocities and temperatures; a uniform shift of the
// velocities restores the total momentum, and each point's enthalpy mismatch between the old and the
// new LME functions goes back to that point's own nodes (local remap), so both totals are conserved
// exactly and heat does not move across the body (docs/otm_mechanics.md).
// Units: SI.
#include <Eigen/Sparse>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/linear_solver.hpp"
#include "slmsim/otm/lme.hpp"
#include "slmsim/otm/mechanics.hpp"
#include "slmsim/otm/surface.hpp"
#include "slmsim/otm/surface_fluxes.hpp"

namespace slmsim::otm {

enum class TmLinearSolver { sparse_lu, bicgstab_ilut };
enum class MassMatrix { lumped, consistent, affine };
enum class NodeReseeding { off, on_failure, every_step };

struct TmSettings {
  bool thermal = true;  // temperature unknowns; false: isothermal at the current Θ
  int max_newton_iterations = 30;
  double displacement_tolerance = 1e-10;  // Newton stops when max|δu| ≤ this × h ...
  double temperature_tolerance = 1e-8;    // ... and max|δΘ| ≤ this (K)
  double residual_tolerance =
      1e-13;  // or when the scaled residual (r_i/K_ii per tolerance) ≤ this × the first
  int line_search_steps = 10;
  TmLinearSolver linear_solver = TmLinearSolver::sparse_lu;  // with linear.backend = eigen
  LinearSolverSettings linear;         // backend petsc: PETSc (GMRES + ILU, MUMPS fallback) instead
  double stabilisation = 0.05;         // β of the mechanical hourglass control (0: off)
  double thermal_stabilisation = 0.0;  // β of the thermal one (0: off)
  Vec3 gravity{0, 0, 0};               // m/s²
  LmeParameters lme;                   // used for the rebuilds
  bool rebuild_shape_functions = true;
  double bicgstab_tolerance = 1e-12;
  // Laser power of a point goes to its nodes with weights N_a w_a / Σ_b N_b w_b, w_a = min(1, M_a /
  // (deposit_mass_fraction × mean nodal mass)): the consistent N_a for well-supported nodes, but a
  // node that carries almost no mass (the edge of a surface point's support) no longer heats at the
  // rate of an isolated point and runs away (docs/otm_mechanics.md). 0: plain N_a.
  double deposit_mass_fraction = 0.0;
  // Newton's increment test weighs each node by min(1, M_a / mean nodal mass): a node that carries
  // almost no mass (and energy) need not converge tighter than a typical one, and its nearly singular
  // row otherwise keeps max |δΘ| at rounding noise (docs/otm_mechanics.md). false: unweighted.
  bool mass_weighted_convergence = false;
  // Nodes whose lumped mass is at most this fraction of the mean are left out of the mechanical
  // unknowns (u = 0 for the step); their temperature stays an unknown, so they keep exchanging heat
  // with their points and no heat leaves through them (docs/otm_mechanics.md). Massless nodes carry
  // no unknowns at all. 0: only massless ones.
  double inactive_mass_fraction = 0.0;
  // Capacity term of the Jacobian: false: the exact c_app(Θ_a) (quadratic convergence); true: the
  // secant [H(Θ_a) − H(Θ_a^n)]/(Θ_a − Θ_a^n), which converges (linearly) even when nodes cross the
  // edges of the latent-heat windows, where c_app jumps by L/ΔΘ and exact Newton can cycle.
  bool secant_capacity = false;
  // Vaporised points leave the body (as vaporised DEM particles do, thesis §3.4): a point whose
  // specific enthalpy H(Θ_p) at the end of a step has reached the material's vaporised enthalpy (end
  // of the boiling window) is removed together with its share N_a m_p of each node's mass, enthalpy
  // and momentum (ledger `vaporised`); the points around it become surface points. Needs
  // rebuild_shape_functions. false: points stay whatever their temperature.
  bool remove_vaporised = false;
  // A liquid point that has left the convex hull of the nodes around it (its LME functions cannot be
  // rebuilt: it has separated from the body, a spatter droplet that one point cannot represent) is
  // taken out like a vaporised one (ledger `ejected`). A solid one, or more than 1 % of the points
  // at once, is still an error. false: any such point is an error.
  bool eject_detached = false;
  // With eject_detached: a liquid point whose nearest other point is farther than this × h (the nodal
  // spacing) has also separated, even if it took its nodes along and its LME functions are still valid
  // (it then has no conduction path and never solidifies); it is taken out the same way. 0: off.
  double detach_distance = 0.0;
  // Inertia (docs/otm_mechanics.md, "Rayleigh l = 2"): lumped M_a = Σ_p m_p N_a; consistent
  // M_ab = Σ_p m_p N_a N_b; affine: consistent + Σ_p m_p S_p with the hourglass matrix S_p of
  // stabilisation.hpp (Σ_m N_m |v_m − affine prediction of p|²), i.e. the lumped masses' inertia for the
  // non-affine part of the nodal velocities and the points' exact kinetic energy for affine fields.
  // All three have the same total mass and momentum. The lumped masses add m_p Σ_a N_a |x_a − x_p|² of
  // second moment per point (≈ h²/6 per axis for γ = 4), which slows every non-uniform motion.
  MassMatrix mass = MassMatrix::lumped;
  // Node re-seeding (docs/otm_mechanics.md, "Re-seeding the nodes"): a flowing liquid drags its
  // Lagrangian nodes until a surface point is no longer inside the convex hull of the nodes within
  // its support (its LME functions fail). Re-seeding replaces the free nodes by the lattice nodes
  // (spacing h, the generator's origin) around the points (lattice_nodes_around with reseed_margin),
  // so every point is again well inside the hull of its cell's corners; Dirichlet nodes are kept.
  // Nodal velocities and temperatures are carried over by an affine (APIC-like) mass-weighted
  // projection from the points (v_p + L_p (x_b − x_p), Θ_p + ∇Θ_p·(x_b − x_p)), exact for affine
  // fields; the uniform shift of the remap then restores the total momentum and enthalpy exactly.
  // on_failure: only in a rebuild that fails (before ejection is considered); every_step: at every
  // rebuild. off: never.
  NodeReseeding reseed = NodeReseeding::off;
  double reseed_margin = 0.1;
  // Process physics on the surface points (surface_fluxes.hpp, docs/otm_surface_fluxes.md): evaporation
  // (heat and mass), recoil pressure, Marangoni traction, radiation and convection, each switched on
  // its own. Needs detect_surface(); all off by default.
  SurfaceFluxSettings surface_fluxes;
};

struct TmStepReport {
  int newton_iterations = 0;
  int line_search_cuts = 0;
  bool converged = false;
  std::vector<double> residual_history;  // scaled residual norm at each iterate (first = predictor)
  double max_displacement = 0.0;         // m
  double assembly_seconds = 0.0, solve_seconds = 0.0, update_seconds = 0.0;
};

/// Cumulative energies (J) since the start.
struct TmLedger {
  double stored = 0.0;     // Σ_a M_a H(Θ_a) − initial
  double absorbed = 0.0;   // Σ P_p Δt
  double dirichlet = 0.0;  // heat in through Dirichlet temperature nodes (the only boundary flux)
  // Heat of the Newton residual left on the free temperature rows (Σ_a r^Θ_a Δt over the nodes that are
  // not Dirichlet nodes): not a boundary flux but the solver's tolerance, booked so the ledger closes;
  // rounding-sized when Newton has converged.
  double residual = 0.0;
  double structural = 0.0;  // Σ w_9 Δt (thermo-elastic cooling; heat leaving the thermal field)
  // Enthalpy carried away by removed (vaporised) points, and the laser power given to a point after it
  // left (ThermoMechanicalSolver::commit: the power of a step is held over its substeps).
  double vaporised = 0.0;
  double vaporised_mass = 0.0;  // kg removed
  double ejected = 0.0;         // the same for ejected (detached liquid) points
  double ejected_mass = 0.0;    // kg
  // Surface fluxes (TmSettings::surface_fluxes), Σ_p a_p q Δt at the converged state of each step:
  double evaporated = 0.0;       // L_v ṁ a: latent heat carried off by the vapour
  double evaporated_mass = 0.0;  // kg left as vapour (ṁ a Δt; the rest of removed points is vaporised_mass)
  double surface_loss = 0.0;     // εσ(Θ⁴ − Θ_a⁴) a + h(Θ − Θ_a) a: radiation and convection
  double imbalance() const {
    return stored -
           (absorbed + dirichlet + residual - structural - vaporised - ejected - evaporated - surface_loss);
  }
};

/// Thrown when the state update after a converged step (or a rebuild) fails, e.g. the LME functions
/// cannot be rebuilt on the moved points: the solver state is then not that of a step start, so the
/// caller must not retry the step (unlike a Newton failure, which leaves the state untouched).
class TmStateError : public Error {
 public:
  using Error::Error;
};

class ThermoMechanicalSolver {
 public:
  /// removed()[p]: why point p left the body.
  static constexpr std::uint8_t kVaporised = 1, kEjected = 2;

  /// `d` must outlive the solver; its nodes and points are the state it updates.
  ThermoMechanicalSolver(Discretisation& d, const material::Material& material,
                         const MechanicsParameters& mechanics, const TmSettings& settings);

  void fix_displacement(std::size_t a);
  /// Fixes one displacement component k (0..2) of node a: a free-slip wall normal to axis k. A node
  /// with any fixed component is left out of the momentum shift after a shape-function rebuild.
  void fix_displacement_component(std::size_t a, int k);
  void fix_temperature(std::size_t a, double theta);
  /// Nanson surface energy: detects the surface points (surface.hpp) and gives them areas
  /// (calibrated to exact_area if > 0); the surface tension is then implicit (exact tangent).
  /// point_spacing: the material points' lattice spacing h/q (0: the nodal spacing h, q = 1).
  void detect_surface(const SurfaceSettings& s, double exact_area = 0.0, double point_spacing = 0.0);
  /// Leaves surface point p out of the surface fluxes (TmSettings::surface_fluxes): a surface point that
  /// lies against a wall or a substrate (Dirichlet nodes), where no vapour or radiation leaves. Set by
  /// the scenario after detect_surface(); points exposed later by removals always take part.
  void exclude_from_surface_fluxes(std::size_t p);
  /// Makes surface point p an interior point (no surface energy, no surface fluxes): a face that a
  /// liquid wets against a wall, where neither the free surface's energy nor its stresses act.
  void exclude_from_surface(std::size_t p);
  bool takes_surface_fluxes(std::size_t p) const {
    return !pm_.surface.empty() && pm_.surface[p] && (no_flux_.empty() || !no_flux_[p]);
  }
  std::vector<Vec3>& velocities() { return velocity_; }
  const std::vector<Vec3>& velocities() const { return velocity_; }

  /// One step of length dt; point_power: P_p (W) per material point (empty: none). Throws
  /// slmsim::Error (physics) if Newton fails. Power given to a point that has already left the body (a
  /// step split into substeps with the powers held: the point vaporised in an earlier substep) is
  /// booked absorbed and carried off with that point (ledger vaporised or ejected): it heated matter
  /// that is no longer part of the body.
  TmStepReport step(double dt, std::span<const double> point_power = {});

  /// Number of unknowns per node (3 or 4) and the full unknown vector's size.
  int dofs_per_node() const { return nd_; }
  std::size_t dof_count() const { return static_cast<std::size_t>(nd_) * d_.nodes.size(); }
  /// The predictor (u = Δt v^n, Θ = Θ^n) as a full unknown vector.
  Eigen::VectorXd predictor(double dt) const;
  /// Residual r and (if K) the Jacobian at the full unknown vector x for a step dt. constrained:
  /// Dirichlet rows/columns replaced by the identity (residual 0 there).
  void evaluate(double dt, const Eigen::VectorXd& x, Eigen::VectorXd& r, Eigen::SparseMatrix<double>* K,
                std::span<const double> point_power = {}, bool constrained = false) const;

  /// Applies the converged (or a prescribed) full unknown vector x of a step dt: moves points and
  /// nodes, updates F, V, ρ, σ, surface areas, ledgers, rebuilds the LME functions. Returns max |u_a|.
  double commit(double dt, const Eigen::VectorXd& x, std::span<const double> point_power = {});

  /// Rebuilds the LME functions with a new enlarge factor (thesis §4.5: widened after a failure);
  /// momentum and enthalpy are conserved by the remap of rebuild_and_remap.
  void set_enlarge(double enlarge);
  double enlarge() const { return settings_.lme.enlarge; }

  /// Points removed as vaporised (TmSettings::remove_vaporised; flag kVaporised) or ejected
  /// (eject_detached; kEjected), 0 for the points of the body; a removed point keeps its last state but
  /// no longer belongs to the body (no neighbours, no mass).
  const std::vector<std::uint8_t>& removed() const { return removed_; }
  std::size_t removed_count() const { return vaporised_count_ + ejected_count_; }
  std::size_t vaporised_count() const { return vaporised_count_; }
  std::size_t ejected_count() const { return ejected_count_; }
  /// How many times the nodes have been re-seeded (TmSettings::reseed).
  std::size_t reseed_count() const { return reseed_count_; }

  const ShapeFunctions& shape() const { return sf_; }
  const PointMechanics& point_mechanics() const { return pm_; }
  PointMechanics& point_mechanics() { return pm_; }
  const std::vector<double>& nodal_mass() const { return mass_; }
  const TmLedger& ledger() const { return ledger_; }
  double time() const { return time_; }
  Vec3 momentum() const;          // Σ M_a v_a (kg m/s)
  double kinetic_energy() const;  // ½ vᵀ M v with TmSettings::mass (J)
  double surface_energy() const;  // Σ γ(Θ_p) a_p (J)
  double stored_heat() const;     // Σ M_a H(Θ_a) (J)
  /// Volume-weighted mean pressure −tr σ/3 over the points (Pa).
  double mean_pressure() const;
  const MechanicsParameters& mechanics() const { return mp_; }
  TmSettings& settings() { return settings_; }
  /// Convergence of the linear solves of the Newton iterations so far, and the solver's name.
  const LinearSolveStats& linear_stats() const;
  std::string linear_description() const;

  /// Checkpoints (at a step boundary): the nodes and points of the discretisation, the point
  /// mechanics, velocities, boundary conditions, removed points, ledgers, time and enlarge factor.
  /// restore() expects a solver built on the same scenario (same points; the node set may differ,
  /// after a re-seeding) with detect_surface() already called, and rebuilds the LME functions, which
  /// are a deterministic function of the state: a resumed run continues bit-identically.
  void serialize(BinaryWriter& w) const;
  void restore(BinaryReader& r);

 private:
  /// New LME functions on the current nodes and points; nodal velocities and temperatures kept, the
  /// total momentum and enthalpy (given per node before the rebuild) restored by a uniform shift.
  /// With TmSettings::eject_detached, liquid points outside their nodes' hull are taken out first.
  void rebuild_and_remap(std::vector<Vec3> momentum, std::vector<double> energy);
  /// Flags point p as removed (cause: kVaporised or kEjected) and takes its share N_a m_p of each node's
  /// mass, enthalpy (booked as vaporised or ejected) and momentum out of the per-node `momentum` and
  /// `energy`.
  void take_out(std::size_t p, std::vector<Vec3>& momentum, std::vector<double>& energy, std::uint8_t cause);
  void update_masses();
  /// Specific enthalpy h_p = Σ_a N_a H(Θ_a) of every point on the current LME functions (0 for
  /// removed points); m_p h_p is the point's share of the nodal enthalpy (Σ_p m_p h_p = Σ_a M_a H_a).
  std::vector<double> point_enthalpies() const;
  /// Local conservative enthalpy remap after a rebuild (tm_remap.cpp): each point's enthalpy mismatch
  /// m_p (h_p,old − h_p,new) goes to its own free nodes with weights N_a (renormalised over them); a
  /// point with Dirichlet nodes only books it as Dirichlet heat. Total enthalpy exact to rounding; a
  /// region whose temperature is uniform is left unchanged.
  void remap_enthalpy(const std::vector<double>& h_old);
  /// Replaces the free nodes by the lattice nodes around the points and projects the nodal
  /// velocities and temperatures onto them (TmSettings::reseed); returns the new LME functions.
  ShapeFunctions reseed_nodes();
  /// Flags the points that have just vaporised and takes their mass, enthalpy and momentum out of
  /// the nodal `momentum` and `energy` (before the rebuild).
  void remove_vaporised_points(std::vector<Vec3>& momentum, std::vector<double>& energy);
  /// Evaporation (TmSettings::surface_fluxes): each surface point loses ṁ(Θ_p) a_p Δt of mass (rates at
  /// the converged state `rates`), with its share N_a of the nodes' mass, enthalpy and momentum; points
  /// below removal_mass_fraction of their initial mass are taken out.
  void evaporate_mass(const std::vector<double>& mass_loss, std::vector<Vec3>& momentum,
                      std::vector<double>& energy);
  /// Ejects the liquid points farther than TmSettings::detach_distance × h from every other point.
  void eject_distant_points(std::vector<Vec3>& momentum, std::vector<double>& energy);
  /// Surface points for the points exposed by a removal (areas V_p/h times the calibration factor of
  /// detect_surface); points already on the surface keep their Nanson-updated areas.
  void extend_surface();
  /// The hourglass matrices S_p (stabilisation.hpp) of all points, computed on first use after the
  /// LME data or the node/point positions changed (they are frozen during a step's Newton iterations
  /// and line-search trials, which all call evaluate()).
  const std::vector<Eigen::MatrixXd>& hourglass_matrices() const;
  /// The Jacobian's sparsity pattern (compressed columns over all nodal blocks that share a point,
  /// plus every diagonal) and each point's scatter map; rebuilt when the LME neighbour lists changed.
  void build_jacobian_pattern() const;
  /// Drops both caches; called wherever sf_ or the positions change (evaluate() also compares the
  /// positions with those the cache was built on, so an outside change of d_ is caught as well).
  void invalidate_assembly_cache() const;
  // Parts of evaluate() (tm_assembly.cpp), sharing one EvaluateState.
  struct EvaluateState;
  bool dof_is_fixed(std::size_t a, int k) const;
  std::size_t diagonal_entry(std::size_t a, int k) const;
  /// ΔF, Θ and ∇Θ at point p from the nodal unknowns x (Θ from the nodes' temperatures where not
  /// `thermal`), and the interpolated displacement into `du` where given.
  void gather_point(std::size_t p, const Eigen::VectorXd& x, bool thermal, Eigen::Matrix3d& dF, double& th,
                    Eigen::Vector3d& G, Eigen::Vector3d* du = nullptr) const;
  void assemble_point(std::size_t p, const Eigen::VectorXd& x, Eigen::VectorXd& r,
                      std::span<const double> power, EvaluateState& s) const;
  void add_point_stabilisation_and_inertia(std::size_t p, const Eigen::VectorXd& x, EvaluateState& s) const;
  void scatter_point_jacobian(std::size_t p, EvaluateState& s) const;
  void assemble_nodal_terms(const Eigen::VectorXd& x, Eigen::VectorXd& r, EvaluateState& s) const;
  void compress_jacobian(Eigen::SparseMatrix<double>& K) const;
  /// Solves the equilibrated Newton system (the linear-solver seam); throws on failure.
  Eigen::VectorXd solve_newton_system(const Eigen::SparseMatrix<double>& K, const Eigen::VectorXd& rhs,
                                      bool same_pattern, int iteration);
  Discretisation& d_;
  const material::Material& material_;
  MechanicsParameters mp_;
  TmSettings settings_;
  int nd_ = 4;
  ShapeFunctions sf_;
  PointMechanics pm_;
  std::vector<Vec3> velocity_;
  std::vector<double> mass_;
  std::vector<double> deposit_weight_;        // w_a of TmSettings::deposit_mass_fraction
  std::vector<double> convergence_weight_;    // min(1, M_a / mean M) or 1
  std::vector<std::uint8_t> active_;          // node carries displacement unknowns (mass above the floor)
  std::vector<std::uint8_t> thermal_active_;  // node carries a temperature unknown (mass > 0)
  std::vector<std::uint8_t> fixed_u_, fixed_t_;
  std::vector<double> fixed_value_t_;
  TmLedger ledger_;
  std::vector<std::uint8_t>
      removed_;  // per point: 0, or why it was taken out of the body (kVaporised, kEjected)
  std::size_t vaporised_count_ = 0, ejected_count_ = 0, reseed_count_ = 0;
  std::vector<Vec3> removed_now_;      // positions of the points removed in the current commit
  std::vector<std::uint8_t> no_flux_;  // per point: left out of the surface fluxes (empty: none)
  std::vector<double> initial_mass_;   // m_p at construction (evaporation removes below a fraction of it)
  SurfaceSettings surface_settings_;   // of detect_surface, reused by extend_surface
  double surface_spacing_ = 0.0, surface_area_scale_ = 1.0;
  double initial_stored_ = 0.0;
  double time_ = 0.0;
  // Assembly cache (mutable: evaluate() and kinetic_energy() are const; not safe for concurrent calls
  // on one solver, which nothing does).
  struct AssemblyCache {
    bool hourglass_valid = false;
    std::vector<Eigen::MatrixXd> hourglass;             // S_p per point
    std::vector<Vec3> node_positions, point_positions;  // the positions S_p was computed on
    bool pattern_valid = false;
    std::size_t pattern_nodes = 0;
    std::vector<std::size_t> pattern_offsets;  // sf_.offsets and sf_.nodes the pattern was built on
    std::vector<std::uint32_t> pattern_neighbours;
    // Node graph: adjacent nodes of node b (sorted, b included) at adjacency[adjacency_offsets[b] ..].
    std::vector<std::size_t> adjacency_offsets;
    std::vector<std::uint32_t> adjacency;
    // Column (nd b + k2) holds the rows nd a + k of every adjacent a, in order: entry (a k, b k2) sits at
    // nd (nd offsets[b] + k2 deg(b) + idx_b(a)) + k. scatter[scatter_offsets[p] + m n + m2] holds
    // nd (nd offsets[b] + idx_b(a)) for the neighbours m (node a) and m2 (node b) of point p.
    std::vector<std::size_t> scatter_offsets;
    std::vector<std::uint32_t> scatter;  // < 2^31: the pattern has at most INT_MAX entries
    std::vector<double> values;          // accumulated Jacobian entries, one per pattern entry
    std::vector<std::uint8_t> present;   // entry received a non-zero contribution (is in the matrix)
  };
  mutable AssemblyCache cache_;
  LinearSolverHandle linear_;  // the linear-solver seam (linear_solver.hpp)
};

}  // namespace slmsim::otm
