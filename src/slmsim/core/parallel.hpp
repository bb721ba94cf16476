#pragma once
// MPI ranks of one run (docs/otm_solvers.md, "MPI"). slmsim starts MPI only when a launcher
// (mpirun/mpiexec) started it; a plain `slmsim run` stays one process without MPI (PETSc, if used,
// then starts MPI on its own on one rank). Under N > 1 ranks every rank holds the whole scenario
// (the OTM body and its shape functions are replicated), each rank computes the rows it owns
// (parallel::Partition) and the rows are gathered back to every rank; rank 0 alone writes files
// (parallel::writes_files), every decision that depends on a clock or a signal is rank 0's, broadcast.
// Without MPI in the build (SLMSIM_WITH_PETSC off) there is one rank and every call is trivial.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace slmsim::parallel {

/// Starts MPI if this process was started by an MPI launcher (OpenMPI's OMPI_COMM_WORLD_SIZE, PMI's
/// PMI_SIZE, PMIx's PMIX_RANK); MPI_Finalize then runs at exit (after PETSc's finalisation).
/// Returns the number of ranks.
int init(int* argc, char*** argv);
/// True when this slmsim can run on several MPI ranks (built with MPI).
bool mpi_built();
int rank();
int size();
/// Rank 0 writes the run's files (outputs, checkpoints, plots); the others write nothing.
inline bool writes_files() { return rank() == 0; }
void barrier();
/// Rank 0's value on every rank.
std::int64_t broadcast(std::int64_t value);
/// True on every rank if it is true on any rank (e.g. a failure seen by one rank).
bool any(bool value);
/// Rank 0's bytes on every rank (e.g. a file that only rank 0 reads).
void broadcast(std::vector<char>& bytes);
/// Runs `f` on rank 0 only (e.g. preparing the output folder) while the others wait; an Error it
/// throws is thrown on every rank (same message and kind), so that all ranks stop together.
void on_rank0(const std::function<void()>& f);

/// Which rank owns each index of a vector (rows of a system, nodes, points), and each rank's
/// indices in increasing order. `gather` completes a full-length vector of which every rank has
/// computed its own entries: afterwards every rank holds every entry, bit for bit as its owner
/// computed it (an MPI_Allgatherv; no arithmetic, so the result does not depend on the rank count).
class Partition {
 public:
  Partition() = default;
  /// Slabs along the longest axis of the coordinates: the indices sorted by that coordinate (ties
  /// by index) are cut into `ranks` runs of equal length (± 1). coords: x, y, z per index.
  static Partition slabs(const std::vector<double>& coords_xyz, int ranks);
  /// The partition restricted to a subset: sub[k] = the full index of entry k of the subset.
  Partition restricted(const std::vector<std::size_t>& sub) const;
  std::size_t size() const { return owner_.size(); }
  int owner(std::size_t i) const { return owner_[i]; }
  bool mine(std::size_t i) const { return owner_[i] == me_; }
  const std::vector<std::int32_t>& owned() const { return lists_[static_cast<std::size_t>(me_)]; }
  int ranks() const { return static_cast<int>(lists_.size()); }
  /// Every rank's own entries of `values` (length size()) to every rank.
  void gather(double* values) const;

 private:
  std::vector<int> owner_;
  std::vector<std::vector<std::int32_t>> lists_;
  int me_ = 0;
  mutable std::vector<double> send_, recv_;
};

}  // namespace slmsim::parallel
