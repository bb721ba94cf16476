// MPI ranks of one run (parallel.hpp). Only this file and the PETSc backend see mpi.h.
#include "slmsim/core/parallel.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <numeric>
#include <string>

#include "slmsim/core/error.hpp"

#ifdef SLMSIM_WITH_MPI
// The C interface only (as PETSc includes it): OpenMPI's C++ bindings live in another library.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace slmsim::parallel {

namespace {
int g_rank = 0, g_size = 1;
}  // namespace

#ifdef SLMSIM_WITH_MPI
namespace {
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}
}  // namespace

bool mpi_built() { return true; }

int init(int* argc, char*** argv) {
  int up = 0;
  MPI_Initialized(&up);
  if (!up && !launched_by_mpi()) return 1;
  if (!up) {
    int provided = 0;
    // FUNNELED: OpenMP threads inside a rank, MPI calls from the main thread only.
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    std::atexit([] {
      int done = 0;
      MPI_Finalized(&done);
      if (!done) MPI_Finalize();
    });
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  return g_size;
}

void barrier() {
  if (g_size > 1) MPI_Barrier(MPI_COMM_WORLD);
}

std::int64_t broadcast(std::int64_t value) {
  if (g_size > 1) MPI_Bcast(&value, 1, MPI_INT64_T, 0, MPI_COMM_WORLD);
  return value;
}

bool any(bool value) {
  if (g_size == 1) return value;
  int v = value ? 1 : 0, r = 0;
  MPI_Allreduce(&v, &r, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return r != 0;
}

void broadcast(std::vector<char>& bytes) {
  if (g_size == 1) return;
  auto n = static_cast<std::int64_t>(bytes.size());
  n = broadcast(n);
  bytes.resize(static_cast<std::size_t>(n));
  MPI_Bcast(bytes.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD);
}

void Partition::gather(double* values) const {
  const int p = ranks();
  if (p <= 1) return;
  std::vector<int> counts(static_cast<std::size_t>(p)), displs(static_cast<std::size_t>(p));
  for (int r = 0; r < p; ++r) {
    counts[static_cast<std::size_t>(r)] = static_cast<int>(lists_[static_cast<std::size_t>(r)].size());
    displs[static_cast<std::size_t>(r)] =
        r ? displs[static_cast<std::size_t>(r - 1)] + counts[static_cast<std::size_t>(r - 1)] : 0;
  }
  const auto& mine_list = owned();
  send_.resize(mine_list.size());
  for (std::size_t k = 0; k < mine_list.size(); ++k) send_[k] = values[mine_list[k]];
  recv_.resize(owner_.size());
  MPI_Allgatherv(send_.data(), static_cast<int>(send_.size()), MPI_DOUBLE, recv_.data(), counts.data(),
                 displs.data(), MPI_DOUBLE, MPI_COMM_WORLD);
  for (int r = 0; r < p; ++r) {
    if (r == me_) continue;
    const double* src = recv_.data() + displs[static_cast<std::size_t>(r)];
    for (std::int32_t i : lists_[static_cast<std::size_t>(r)]) values[i] = *src++;
  }
}
#else
bool mpi_built() { return false; }
int init(int*, char***) {
  // Started by a launcher on several ranks: each process would run the whole scenario into the
  // same folder. Refuse.
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* n = std::getenv(v); n && std::atoi(n) > 1)
      throw Error(
          "this slmsim was built without MPI (PETSc/OpenMPI not found at configure time), so it cannot run "
          "on several MPI ranks; install petsc-dev and reconfigure, or run it without mpirun");
  return 1;
}
void barrier() {}
std::int64_t broadcast(std::int64_t value) { return value; }
bool any(bool value) { return value; }
void broadcast(std::vector<char>&) {}
void Partition::gather(double*) const {}
#endif

void on_rank0(const std::function<void()>& f) {
  if (g_size == 1) {
    f();
    return;
  }
  std::int64_t kind = -1;
  std::string what;
  if (g_rank == 0) {
    try {
      f();
    } catch (const Error& e) {
      kind = static_cast<std::int64_t>(e.kind());
      what = e.what();
    } catch (const std::exception& e) {
      kind = static_cast<std::int64_t>(ErrorKind::input);
      what = e.what();
    }
  }
  kind = broadcast(kind);
  if (kind < 0) return;
  std::vector<char> bytes(what.begin(), what.end());
  broadcast(bytes);
  throw Error(std::string(bytes.begin(), bytes.end()), static_cast<ErrorKind>(kind));
}

int rank() { return g_rank; }
int size() { return g_size; }

Partition Partition::slabs(const std::vector<double>& xyz, int ranks) {
  Partition part;
  const std::size_t n = xyz.size() / 3;
  ranks = std::max(1, ranks);
  part.me_ = std::min(g_rank, ranks - 1);
  part.owner_.assign(n, 0);
  part.lists_.assign(static_cast<std::size_t>(ranks), {});
  if (ranks == 1) {
    part.lists_[0].resize(n);
    std::iota(part.lists_[0].begin(), part.lists_[0].end(), 0);
    return part;
  }
  std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], xyz[3 * i + k]);
      hi[k] = std::max(hi[k], xyz[3 * i + k]);
    }
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
  std::vector<std::int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    return xyz[3 * static_cast<std::size_t>(a) + axis] < xyz[3 * static_cast<std::size_t>(b) + axis];
  });
  for (std::size_t k = 0; k < n; ++k) {
    const int r = static_cast<int>(k * static_cast<std::size_t>(ranks) / std::max<std::size_t>(n, 1));
    part.owner_[static_cast<std::size_t>(order[k])] = r;
  }
  for (std::size_t i = 0; i < n; ++i)
    part.lists_[static_cast<std::size_t>(part.owner_[i])].push_back(static_cast<std::int32_t>(i));
  return part;
}

Partition Partition::restricted(const std::vector<std::size_t>& sub) const {
  Partition part;
  part.me_ = me_;
  part.lists_.assign(lists_.size(), {});
  part.owner_.resize(sub.size());
  for (std::size_t k = 0; k < sub.size(); ++k) {
    part.owner_[k] = owner_[sub[k]];
    part.lists_[static_cast<std::size_t>(part.owner_[k])].push_back(static_cast<std::int32_t>(k));
  }
  return part;
}

}  // namespace slmsim::parallel
