// Time per OTM thermal step on 1 … N MPI ranks (issue 17; docs/otm_solvers.md, "MPI"): the problem
// of bench_otm.cpp's BM_OtmThermalStep (an iron block of n³ cells, one point per cell, h = 5 µm,
// Θ_0 = 300 K, the top layer heated with 1 W, Δt = 1 µs, backward Euler, lumped capacity,
// stabilisation, Newton with the matrix-free Jacobi CG or PETSc), two untimed steps first. Run one
// size per process (the peak memory is the process's):
//
//   mpirun --allow-run-as-root --oversubscribe -np 2 ./build/release/bench/slmsim_bench_otm_mpi 22 3
//   ./build/release/bench/slmsim_bench_otm_mpi CELLS STEPS [petsc|hypre]
// (petsc: the assembled tangent, PETSc CG + GAMG; hypre: CG + BoomerAMG; default: matrix-free Jacobi CG)
//
// Each rank prints one line: ranks, rank, points, nodes, wall and CPU seconds per step (this rank's
// process), Newton and CG iterations per step, the wall seconds of the linear solves (CG) per step,
// peak resident memory (MiB) and per node (KiB).
// Not a Google Benchmark: every rank must run the same steps, in step.
#include <benchmark/benchmark.h>  // linked by bench/CMakeLists.txt; unused here

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "bench_otm_common.hpp"
#include "slmsim/core/parallel.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/lme.hpp"
#include "slmsim/otm/thermal_solver.hpp"

using namespace slmsim;
using namespace slmsim::otm;

int main(int argc, char** argv) {
  const int ranks = parallel::init(&argc, &argv);
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s CELLS_PER_EDGE STEPS [petsc|hypre]\n", argv[0]);
    return 2;
  }
  const int n = std::atoi(argv[1]), steps = std::atoi(argv[2]);
  const std::string solver_arg = argc > 3 ? argv[3] : "";
  const bool petsc = solver_arg == "petsc" || solver_arg == "hypre";
  const double h = 5e-6;
  const auto iron = material::preset("iron");
  auto d = bench::iron_block(n, h);
  const auto s0 = std::chrono::steady_clock::now();
  const auto sf = build_shape_functions(d.points.positions, d.nodes.positions, h, LmeParameters{});
  ThermalSettings ts;
  ts.temperature_tolerance = 1e-6;
  if (petsc) {
    ts.linear.backend = LinearBackend::petsc;
    ts.linear.relative_tolerance = 1e-8;
    if (solver_arg == "hypre") ts.linear.petsc_options = "-pc_type hypre -pc_hypre_type boomeramg";
  }
  ThermalSolver solver(d, sf, iron, ts);
  const double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
  const auto power = bench::top_layer_power(d, n, h, 1.0);
  for (int s = 0; s < 2; ++s) solver.step(1e-6, power);
  parallel::barrier();
  const auto w0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  double newton = 0, cg = 0, solve = 0;
  for (int s = 0; s < steps; ++s) {
    const auto rep = solver.step(1e-6, power);
    newton += rep.newton_iterations;
    cg += rep.linear_iterations;
    solve += solver.last_solve_seconds();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const double rss = bench::peak_rss_bytes();
  std::uint64_t hash = 1469598103934665603ull;  // FNV-1a of the nodal temperatures' bytes (bit identity)
  for (const double t : d.nodes.temperature) {
    std::uint64_t b = 0;
    std::memcpy(&b, &t, sizeof b);
    for (int k = 0; k < 8; ++k) hash = (hash ^ ((b >> (8 * k)) & 0xffu)) * 1099511628211ull;
  }
  std::printf(
      "ranks %d rank %d points %zu nodes %zu wall_s/step %.4g cpu_s/step %.4g newton/step %.2f cg/step %.1f "
      "solve_wall_s/step %.4g peak_rss_MiB %.1f KiB/node %.2f max_T %.17g entries/point %.1f setup_s %.3g "
      "T_hash %016llx\n",
      ranks, parallel::rank(), d.points.size(), d.nodes.size(), wall / steps, cpu / steps, newton / steps,
      cg / steps, solve / steps, rss / (1024.0 * 1024.0), rss / 1024.0 / static_cast<double>(d.nodes.size()),
      *std::max_element(d.nodes.temperature.begin(), d.nodes.temperature.end()),
      static_cast<double>(sf.nodes.size()) / static_cast<double>(d.points.size()), setup,
      static_cast<unsigned long long>(hash));
  return 0;
}
