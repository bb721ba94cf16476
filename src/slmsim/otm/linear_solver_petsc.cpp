// PETSc backend of the OTM linear-solver seam (linear_solver.hpp; docs/otm_solvers.md). One process:
// PETSC_COMM_SELF, SeqAIJ. Under N > 1 MPI ranks (core/parallel.hpp): PETSC_COMM_WORLD, MPIAIJ with
// contiguous blocks of rows per rank (whole nodes), each rank loading its rows from the (replicated)
// system, the Krylov solve on all ranks, and the solution scattered back to every rank. PETSc (and
// MPI, if nobody has started it) is initialised on first use and finalised at exit, with PETSc's
// signal handlers off (the checkpoint clock owns SIGINT/SIGTERM).
#ifdef SLMSIM_WITH_PETSC
#include <fmt/format.h>
#include <petscksp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <vector>

#include "slmsim/core/error.hpp"
#include "slmsim/core/parallel.hpp"
#include "slmsim/otm/linear_solver.hpp"

namespace slmsim::otm {

namespace {
using Clock = std::chrono::steady_clock;

void check(PetscErrorCode e, const char* what) {
  if (e == 0) return;
  const char* text = nullptr;
  PetscErrorMessage(e, &text, nullptr);
  throw Error(fmt::format("PETSc: {} failed (error {}: {})", what, static_cast<int>(e), text ? text : "?"),
              ErrorKind::physics);
}

void ensure_petsc() {
  static bool done = [] {
    PetscBool up = PETSC_FALSE;
    PetscInitialized(&up);
    if (!up) {
      PetscOptionsSetValue(nullptr, "-no_signal_handler", nullptr);
      check(PetscInitializeNoArguments(), "PetscInitialize");
      std::atexit([] { PetscFinalize(); });
    }
    PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);  // errors come back as codes (no traceback)
    return true;
  }();
  (void)done;
}

class PetscSolver final : public LinearSolver {
 public:
  PetscSolver(const LinearSolverSettings& s, LinearSystem system, int block_size)
      : settings_(s), system_(system), block_(std::max(1, block_size)) {
    ensure_petsc();
    static std::atomic<int> counter{0};
    prefix_ = fmt::format("slmsim{}_", counter++);
    if (!s.petsc_options.empty()) {
      check(PetscOptionsPrefixPush(nullptr, prefix_.c_str()), "PetscOptionsPrefixPush");
      const PetscErrorCode e = PetscOptionsInsertString(nullptr, s.petsc_options.c_str());
      PetscOptionsPrefixPop(nullptr);
      if (e)
        throw Error(fmt::format("linear_solver.petsc_options: PETSc could not read \"{}\"", s.petsc_options),
                    ErrorKind::input);
    }
    try {
      ksp_ = make_ksp(false);  // here, so that a bad option is an input error before the first step
    } catch (const Error& e) {
      throw Error(fmt::format("linear_solver.petsc_options = \"{}\": {}", s.petsc_options, e.what()),
                  ErrorKind::input);
    }
  }
  ~PetscSolver() override {
    if (ksp_) KSPDestroy(&ksp_);
    if (direct_) KSPDestroy(&direct_);
    if (A_) MatDestroy(&A_);
    if (b_) VecDestroy(&b_);
    if (x_) VecDestroy(&x_);
    if (all_) VecDestroy(&all_);
    if (to_all_) VecScatterDestroy(&to_all_);
  }

  bool solve(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, Eigen::VectorXd& x,
             bool same_pattern) override {
    const auto t0 = Clock::now();
    load_matrix(A, same_pattern);
    PetscScalar* pb = nullptr;
    check(VecGetArray(b_, &pb), "VecGetArray");
    std::copy(b.data() + row0_, b.data() + row1_, pb);
    check(VecRestoreArray(b_, &pb), "VecRestoreArray");
    check(KSPSetOperators(ksp_, A_, A_), "KSPSetOperators");
    bool converged = run(ksp_, "KSPSolve");
    PetscInt its = 0;
    KSPGetIterationNumber(ksp_, &its);
    bool fallback = false;
    if (!converged && settings_.mumps_fallback) {
      if (!direct_) direct_ = make_ksp(true);
      check(KSPSetOperators(direct_, A_, A_), "KSPSetOperators");
      converged = run(direct_, "KSPSolve (MUMPS)");
      fallback = true;
    }
    if (!converged) return false;
    x.resize(b.size());
    Vec full = x_;
    if (distributed_) {  // every rank gets the whole solution
      check(VecScatterBegin(to_all_, x_, all_, INSERT_VALUES, SCATTER_FORWARD), "VecScatterBegin");
      check(VecScatterEnd(to_all_, x_, all_, INSERT_VALUES, SCATTER_FORWARD), "VecScatterEnd");
      full = all_;
    }
    const PetscScalar* px = nullptr;
    check(VecGetArrayRead(full, &px), "VecGetArrayRead");
    std::copy(px, px + b.size(), x.data());
    check(VecRestoreArrayRead(full, &px), "VecRestoreArrayRead");
    record(A, b, x, static_cast<std::size_t>(its), fallback,
           std::chrono::duration<double>(Clock::now() - t0).count());
    return true;
  }

  std::string describe() const override {
    if (!ksp_) return "PETSc";
    KSPType kt = nullptr;
    PCType pt = nullptr;
    PC pc = nullptr;
    KSPGetType(ksp_, &kt);
    KSPGetPC(ksp_, &pc);
    PCGetType(pc, &pt);
    return fmt::format("PETSc {} + {}", kt ? kt : "?", pt ? pt : "?");
  }

 private:
  /// CSR copy of A (PETSc's AIJ is row-major); with an unchanged pattern only the values are replaced.
  void load_matrix(const Eigen::SparseMatrix<double>& A, bool same_pattern) {
    csr_ = A;  // column-major to row-major
    csr_.makeCompressed();
    const auto n = static_cast<PetscInt>(A.rows());
    if (distributed_) {
      load_distributed(n, same_pattern);
      return;
    }
    if (A_ && same_pattern && n == rows_ && csr_.nonZeros() == nnz_) {
      PetscScalar* v = nullptr;
      check(MatSeqAIJGetArray(A_, &v), "MatSeqAIJGetArray");
      std::copy(csr_.valuePtr(), csr_.valuePtr() + csr_.nonZeros(), v);
      check(MatSeqAIJRestoreArray(A_, &v), "MatSeqAIJRestoreArray");
      return;
    }
    if (A_) MatDestroy(&A_);
    if (b_) VecDestroy(&b_);
    if (x_) VecDestroy(&x_);
    check(MatCreate(PETSC_COMM_SELF, &A_), "MatCreate");
    check(MatSetSizes(A_, n, n, n, n), "MatSetSizes");
    check(MatSetType(A_, MATSEQAIJ), "MatSetType");
    if (n % block_ == 0) check(MatSetBlockSize(A_, block_), "MatSetBlockSize");
    if (system_ == LinearSystem::thermal) check(MatSetOption(A_, MAT_SPD, PETSC_TRUE), "MatSetOption");
    check(MatSeqAIJSetPreallocationCSR(A_, csr_.outerIndexPtr(), csr_.innerIndexPtr(), csr_.valuePtr()),
          "MatSeqAIJSetPreallocationCSR");
    check(MatCreateVecs(A_, &x_, &b_), "MatCreateVecs");
    rows_ = n;
    nnz_ = csr_.nonZeros();
    row0_ = 0;
    row1_ = n;
  }

  /// MPI: this rank's rows [row0_, row1_) of csr_ (whole blocks of block_ rows, the blocks cut into
  /// equal runs per rank) into an MPIAIJ matrix; with an unchanged pattern the rows' values are
  /// inserted again.
  void load_distributed(PetscInt n, bool same_pattern) {
    const PetscInt bs = n % block_ == 0 ? block_ : 1, nb = n / bs;
    const auto ranks = static_cast<PetscInt>(parallel::size()), me = static_cast<PetscInt>(parallel::rank());
    const PetscInt r0 = bs * (nb * me / ranks), r1 = bs * (nb * (me + 1) / ranks);
    const PetscInt* outer = csr_.outerIndexPtr();
    const PetscInt* inner = csr_.innerIndexPtr();
    const PetscScalar* val = csr_.valuePtr();
    if (A_ && same_pattern && n == rows_ && csr_.nonZeros() == nnz_) {
      for (PetscInt i = r0; i < r1; ++i)
        check(
            MatSetValues(A_, 1, &i, outer[i + 1] - outer[i], inner + outer[i], val + outer[i], INSERT_VALUES),
            "MatSetValues");
      check(MatAssemblyBegin(A_, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
      check(MatAssemblyEnd(A_, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
      return;
    }
    if (A_) MatDestroy(&A_);
    if (b_) VecDestroy(&b_);
    if (x_) VecDestroy(&x_);
    if (all_) VecDestroy(&all_);
    if (to_all_) VecScatterDestroy(&to_all_);
    std::vector<PetscInt> local_outer(static_cast<std::size_t>(r1 - r0 + 1));
    for (PetscInt i = r0; i <= r1; ++i) local_outer[static_cast<std::size_t>(i - r0)] = outer[i] - outer[r0];
    check(MatCreate(PETSC_COMM_WORLD, &A_), "MatCreate");
    check(MatSetSizes(A_, r1 - r0, r1 - r0, n, n), "MatSetSizes");
    check(MatSetType(A_, MATMPIAIJ), "MatSetType");
    if (bs > 1) check(MatSetBlockSize(A_, bs), "MatSetBlockSize");
    if (system_ == LinearSystem::thermal) check(MatSetOption(A_, MAT_SPD, PETSC_TRUE), "MatSetOption");
    check(MatMPIAIJSetPreallocationCSR(A_, local_outer.data(), inner + outer[r0], val + outer[r0]),
          "MatMPIAIJSetPreallocationCSR");
    check(MatCreateVecs(A_, &x_, &b_), "MatCreateVecs");
    check(VecScatterCreateToAll(x_, &to_all_, &all_), "VecScatterCreateToAll");
    rows_ = n;
    nnz_ = csr_.nonZeros();
    row0_ = r0;
    row1_ = r1;
  }

  KSP make_ksp(bool direct) const {
    KSP k = nullptr;
    PC pc = nullptr;
    check(KSPCreate(distributed_ ? PETSC_COMM_WORLD : PETSC_COMM_SELF, &k), "KSPCreate");
    check(KSPGetPC(k, &pc), "KSPGetPC");
    if (direct) {
      check(KSPSetType(k, KSPPREONLY), "KSPSetType");
      check(PCSetType(pc, PCLU), "PCSetType");
      check(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS), "PCFactorSetMatSolverType");
      return k;
    }
    if (system_ == LinearSystem::thermal) {
      check(KSPSetType(k, KSPCG), "KSPSetType");
      check(PCSetType(pc, PCGAMG), "PCSetType");
    } else {
      check(KSPSetType(k, KSPGMRES), "KSPSetType");
      check(KSPGMRESSetRestart(k, 100), "KSPGMRESSetRestart");
      check(KSPSetPCSide(k, PC_RIGHT), "KSPSetPCSide");
      // ILU(0); on several ranks block Jacobi with ILU(0) on each rank's block (PETSc's default).
      check(PCSetType(pc, distributed_ ? PCBJACOBI : PCILU), "PCSetType");
    }
    check(KSPSetTolerances(k, settings_.relative_tolerance, 1e-300, PETSC_DEFAULT, settings_.max_iterations),
          "KSPSetTolerances");
    check(KSPSetOptionsPrefix(k, prefix_.c_str()), "KSPSetOptionsPrefix");
    check(KSPSetFromOptions(k), "KSPSetFromOptions (linear_solver.petsc_options)");
    return k;
  }

  bool run(KSP k, const char* what) {
    if (KSPSolve(k, b_, x_) != 0) return false;  // e.g. a zero pivot: the fallback may still succeed
    KSPConvergedReason reason = KSP_CONVERGED_ITERATING;
    check(KSPGetConvergedReason(k, &reason), what);
    return reason > 0;
  }

  LinearSolverSettings settings_;
  LinearSystem system_;
  int block_;
  std::string prefix_;
  Eigen::SparseMatrix<double, Eigen::RowMajor, PetscInt> csr_;
  bool distributed_ = parallel::size() > 1;
  Mat A_ = nullptr;
  Vec b_ = nullptr, x_ = nullptr, all_ = nullptr;  // all_: the whole solution on every rank (MPI)
  VecScatter to_all_ = nullptr;
  PetscInt row0_ = 0, row1_ = 0;  // this rank's rows
  KSP ksp_ = nullptr, direct_ = nullptr;
  PetscInt rows_ = -1;
  Eigen::Index nnz_ = -1;
};
}  // namespace

bool petsc_available() { return true; }

std::unique_ptr<LinearSolver> make_petsc_solver(const LinearSolverSettings& s, LinearSystem system,
                                                int block_size) {
  return std::make_unique<PetscSolver>(s, system, block_size);
}

}  // namespace slmsim::otm
#endif
