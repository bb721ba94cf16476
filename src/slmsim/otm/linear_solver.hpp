#pragma once
// The linear-solver seam of the implicit OTM solvers (docs/otm_solvers.md). A LinearSolver solves
// A x = b for the sparse systems the thermal (symmetric positive definite tangent) and the
// thermo-mechanical (nonsymmetric Jacobian, 4 unknowns per node) Newton iterations form.
// Backends:
//   eigen: the solvers' own Eigen code paths (SparseLU with COLAMD for the thermo-mechanical
//          Jacobian, the thermal solver's linear_solver choice); bit-identical to before the seam.
//   petsc: PETSc (KSP) on one rank (PETSC_COMM_SELF), or under N > 1 MPI ranks on PETSC_COMM_WORLD
//          (each rank loads its block of rows of the replicated A, every rank gets the whole x),
//          with PETSc's own options passed through.
//          Defaults: thermal: conjugate gradients + GAMG; thermo-mechanical: GMRES(100), right
//          preconditioned by a block Jacobi / ILU(0) preconditioner. A Krylov solve that does not reach
//          the tolerance is repeated with MUMPS's direct LU (fallback = "mumps").
// Convergence (iterations, true relative residual |b − A x| / |b|) is collected per solver.
#include <Eigen/Sparse>
#include <cstddef>
#include <memory>
#include <string>
#include <utility>

namespace slmsim::otm {

enum class LinearBackend { eigen, petsc };
/// What the system is (selects the PETSc defaults).
enum class LinearSystem { thermal, thermo_mechanical };

struct LinearSolverSettings {
  LinearBackend backend = LinearBackend::eigen;
  // Options in PETSc's own syntax ("-ksp_type cg -pc_type hypre"), applied after the defaults (so
  // they override them) to this solver only (a prefix per solver keeps the options apart).
  std::string petsc_options;
  double relative_tolerance = 1e-10;  // Krylov stop: |r| ≤ this × |b| (PETSc's rtol)
  int max_iterations = 2000;
  bool mumps_fallback = true;  // a Krylov failure retries the solve with MUMPS's LU
};

/// Convergence of the solves since the start (or the last reset()).
struct LinearSolveStats {
  std::size_t solves = 0;
  std::size_t iterations = 0;          // Krylov iterations, summed
  std::size_t max_iterations = 0;      // of one solve
  std::size_t fallbacks = 0;           // solves repeated with the direct fallback
  double max_relative_residual = 0.0;  // max over the solves of |b − A x| / |b|
  double last_relative_residual = 0.0;
  double seconds = 0.0;  // wall time in solve()
};

class LinearSolver {
 public:
  virtual ~LinearSolver() = default;
  /// Solves A x = b (A square, column-major); false if the solver failed (a singular factorisation,
  /// no convergence after the fallback). same_pattern: A has the sparsity of the previous call (a
  /// direct solver may keep its ordering, PETSc its matrix).
  virtual bool solve(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                     bool same_pattern) = 0;
  const LinearSolveStats& stats() const { return stats_; }
  void reset_stats() { stats_ = {}; }
  virtual std::string describe() const = 0;

 protected:
  void record(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, const Eigen::VectorXd& x,
              std::size_t iterations, bool fallback, double seconds);
  LinearSolveStats stats_;
};

/// The linear solver a Newton loop owns, made on its first use: convergence and name read as empty
/// ones before that (the thermal and the thermo-mechanical solvers report through it).
class LinearSolverHandle {
 public:
  LinearSolverHandle& operator=(std::unique_ptr<LinearSolver> solver) {
    solver_ = std::move(solver);
    return *this;
  }
  explicit operator bool() const { return solver_ != nullptr; }
  LinearSolver* operator->() const { return solver_.get(); }
  /// The solves' convergence so far (all zero while there is no solver).
  const LinearSolveStats& stats() const;
  /// The solver's name, or `none` while there is no solver.
  std::string describe(const char* none) const;

 private:
  std::unique_ptr<LinearSolver> solver_;
};

/// True when slmsim was built with PETSc (SLMSIM_WITH_PETSC).
bool petsc_available();
/// A PETSc solver for the given system (throws slmsim::Error (input) when built without PETSc).
/// block_size: unknowns per node (interleaved), for block preconditioners.
std::unique_ptr<LinearSolver> make_petsc_solver(const LinearSolverSettings& s, LinearSystem system,
                                                int block_size);
/// Eigen's SparseLU with COLAMD ordering (the thermo-mechanical default): a fresh factorisation object
/// whose pattern is analysed whenever same_pattern is false.
std::unique_ptr<LinearSolver> make_sparse_lu_solver();
/// Eigen's BiCGSTAB with an ILUT preconditioner (drop tolerance 1e-6).
std::unique_ptr<LinearSolver> make_bicgstab_ilut_solver(double tolerance);

}  // namespace slmsim::otm
