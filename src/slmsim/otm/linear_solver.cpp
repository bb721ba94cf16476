#include "slmsim/otm/linear_solver.hpp"

#include <fmt/format.h>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseLU>
#include <algorithm>
#include <chrono>

#include "slmsim/core/error.hpp"

namespace slmsim::otm {

const LinearSolveStats& LinearSolverHandle::stats() const {
  static const LinearSolveStats none;
  return solver_ ? solver_->stats() : none;
}

std::string LinearSolverHandle::describe(const char* none) const {
  return solver_ ? solver_->describe() : std::string(none);
}

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

class SparseLuSolver final : public LinearSolver {
 public:
  bool solve(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, Eigen::VectorXd& x,
             bool same_pattern) override {
    const auto t0 = Clock::now();
    if (!same_pattern || !lu_) {
      lu_ = std::make_unique<Lu>();
      lu_->analyzePattern(A);
    }
    lu_->factorize(A);
    if (lu_->info() != Eigen::Success) return false;
    x = lu_->solve(b);
    ++stats_.solves;
    stats_.seconds += seconds_since(t0);
    return true;
  }
  std::string describe() const override { return "Eigen SparseLU (COLAMD)"; }

 private:
  using Lu = Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>>;
  std::unique_ptr<Lu> lu_;
};

class BicgstabSolver final : public LinearSolver {
 public:
  explicit BicgstabSolver(double tolerance) : tolerance_(tolerance) {}
  bool solve(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, Eigen::VectorXd& x,
             bool) override {
    const auto t0 = Clock::now();
    Eigen::BiCGSTAB<Eigen::SparseMatrix<double>, Eigen::IncompleteLUT<double>> bicg;
    bicg.setTolerance(tolerance_);
    bicg.preconditioner().setDroptol(1e-6);
    bicg.compute(A);
    x = bicg.solve(b);
    if (bicg.info() != Eigen::Success) return false;
    record(A, b, x, static_cast<std::size_t>(bicg.iterations()), false, seconds_since(t0));
    return true;
  }
  std::string describe() const override { return "Eigen BiCGSTAB + ILUT"; }

 private:
  double tolerance_;
};
}  // namespace

void LinearSolver::record(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                          const Eigen::VectorXd& x, std::size_t iterations, bool fallback, double seconds) {
  const double bn = b.norm();
  const double rel = bn > 0.0 ? (b - A * x).norm() / bn : (A * x).norm();
  ++stats_.solves;
  stats_.iterations += iterations;
  stats_.max_iterations = std::max(stats_.max_iterations, iterations);
  if (fallback) ++stats_.fallbacks;
  stats_.last_relative_residual = rel;
  stats_.max_relative_residual = std::max(stats_.max_relative_residual, rel);
  stats_.seconds += seconds;
}

std::unique_ptr<LinearSolver> make_sparse_lu_solver() { return std::make_unique<SparseLuSolver>(); }

std::unique_ptr<LinearSolver> make_bicgstab_ilut_solver(double tolerance) {
  return std::make_unique<BicgstabSolver>(tolerance);
}

#ifndef SLMSIM_WITH_PETSC
bool petsc_available() { return false; }
std::unique_ptr<LinearSolver> make_petsc_solver(const LinearSolverSettings&, LinearSystem, int) {
  throw Error(
      "linear_solver.backend = \"petsc\": this slmsim was built without PETSc (install petsc-dev and "
      "reconfigure with -DSLMSIM_WITH_PETSC=ON); accepted here: \"eigen\"",
      ErrorKind::input);
}
#endif

}  // namespace slmsim::otm
