// Time per OTM thermal step on 1 … N MPI ranks (issue 17; docs/otm_solvers.md, "MPI"): the problem
// of bench_otm.cpp's BM_OtmThermalStep (an iron block of n³ cells, one point per cell, h = 5 µm,
// Θ_0 = 300 K, the top layer heated with 1 W, Δt = 1 µs, backward Euler, lumped capacity,
// stabilisation, Newton with the matrix-free Jacobi CG or PETSc), two untimed steps first. Run one
// size per process (the peak memory is the process's):
//
//   mpirun --allow-run-as-root --oversubscribe -np 2 ./build/release/bench/slmsim_bench_otm_mpi 22 3
//   ./build/release/bench/slmsim_bench_otm_mpi CELLS STEPS [petsc]
//
// Each rank prints one line: ranks, rank, points, nodes, wall and CPU seconds per step (this rank's
// process), Newton and CG iterations per step, the wall seconds of the linear solves (CG) per step,
// peak resident memory (MiB) and per node (KiB).
// Not a Google Benchmark: every rank must run the same steps, in step.
#include <benchmark/benchmark.h>  // linked by bench/CMakeLists.txt; unused here

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

#include "slmsim/core/parallel.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/lme.hpp"
#include "slmsim/otm/thermal_solver.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

/// Peak resident set size of this process (VmHWM, bytes).
double peak_rss_bytes() {
  std::ifstream f("/proc/self/status");
  std::string key;
  while (f >> key) {
    if (key == "VmHWM:") {
      double kib = 0.0;
      f >> kib;
      return kib * 1024.0;
    }
    f.ignore(1 << 12, '\n');
  }
  return 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  const int ranks = parallel::init(&argc, &argv);
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s CELLS_PER_EDGE STEPS [petsc]\n", argv[0]);
    return 2;
  }
  const int n = std::atoi(argv[1]), steps = std::atoi(argv[2]);
  const bool petsc = argc > 3 && std::string(argv[3]) == "petsc";
  const double h = 5e-6;
  const auto iron = material::preset("iron");
  GeneratorSettings gs;
  gs.spacing = h;
  gs.density = iron.density(300.0);
  auto d = generate(box_body({0, 0, 0}, {n * h, n * h, n * h}), gs);
  const auto sf = build_shape_functions(d.points.positions, d.nodes.positions, h, LmeParameters{});
  ThermalSettings ts;
  ts.temperature_tolerance = 1e-6;
  if (petsc) {
    ts.linear.backend = LinearBackend::petsc;
    ts.linear.relative_tolerance = 1e-8;
  }
  ThermalSolver solver(d, sf, iron, ts);
  std::vector<double> power(d.points.size(), 0.0);
  std::size_t top = 0;
  for (std::size_t p = 0; p < d.points.size(); ++p) top += d.points.positions[p].z > (n - 1) * h;
  for (std::size_t p = 0; p < d.points.size(); ++p)
    if (d.points.positions[p].z > (n - 1) * h) power[p] = 1.0 / static_cast<double>(top);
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
  const double rss = peak_rss_bytes();
  std::printf(
      "ranks %d rank %d points %zu nodes %zu wall_s/step %.4g cpu_s/step %.4g newton/step %.2f cg/step %.1f "
      "solve_wall_s/step %.4g peak_rss_MiB %.1f KiB/node %.2f max_T %.9g\n",
      ranks, parallel::rank(), d.points.size(), d.nodes.size(), wall / steps, cpu / steps, newton / steps,
      cg / steps, solve / steps, rss / (1024.0 * 1024.0), rss / 1024.0 / static_cast<double>(d.nodes.size()),
      *std::max_element(d.nodes.temperature.begin(), d.nodes.temperature.end()));
  return 0;
}
