// Time per OTM thermal step (otm::ThermalSolver::step: backward Euler, lumped capacity,
// stabilisation, Newton with the matrix-free Jacobi-CG) against the number of material points,
// 10³ … 10⁵: an iron block of n³ cells (one point per cell, spacing 5 µm), Θ_0 = 300 K, the top
// layer of points heated with 1 W in total, Δt = 1 µs (the Table 1 step). The first (untimed)
// steps bring the state to a heated one, so the timed steps do several Newton iterations.
//
//   ./build/release/bench/slmsim_bench_otm --benchmark_counters_tabular=true
// Args: {cells per edge, linear solver}: 0 matrix-free Jacobi-CG (the default), 1 Eigen LDLT (direct),
// 2 PETSc CG + GAMG, 3 PETSc CG + hypre BoomerAMG (docs/otm_solvers.md). Counters: points, nodes,
// Newton and CG iterations per step, peak resident memory of the process (run one size per process
// with --benchmark_filter for a per-size figure) and per node (the unknowns).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "bench_otm_common.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/lme.hpp"
#include "slmsim/otm/thermal_solver.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

void BM_OtmThermalStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double h = 5e-6;
  const auto iron = material::preset("iron");
  auto d = bench::iron_block(n, h);
  LmeParameters lme;
  const auto sf = build_shape_functions(d.points.positions, d.nodes.positions, h, lme);
  ThermalSettings ts;
  ts.temperature_tolerance = 1e-6;
  const auto kind = state.range(1);
  if (kind == 1) ts.linear_solver = LinearSolverKind::direct;
  if (kind >= 2) {
    if (!petsc_available()) {
      state.SkipWithError("built without PETSc");
      return;
    }
    ts.linear.backend = LinearBackend::petsc;
    ts.linear.relative_tolerance = 1e-8;
    if (kind == 3) ts.linear.petsc_options = "-pc_type hypre -pc_hypre_type boomeramg";
  }
  ThermalSolver solver(d, sf, iron, ts);
  const auto power = bench::top_layer_power(d, n, h, 1.0);
  for (int s = 0; s < 2; ++s) solver.step(1e-6, power);
  double newton = 0, cg = 0, steps = 0;
  for (auto _ : state) {
    const auto rep = solver.step(1e-6, power);
    newton += rep.newton_iterations;
    cg += rep.linear_iterations;
    ++steps;
  }
  state.counters["points"] = static_cast<double>(d.points.size());
  state.counters["nodes"] = static_cast<double>(d.nodes.size());
  state.counters["newton/step"] = newton / steps;
  state.counters["cg/step"] = cg / steps;
  state.counters["peak_rss_MiB"] = bench::peak_rss_bytes() / (1024.0 * 1024.0);
  state.counters["KiB/unknown"] = bench::peak_rss_bytes() / 1024.0 / static_cast<double>(d.nodes.size());
  state.counters["s/point-step"] =
      benchmark::Counter(static_cast<double>(d.points.size()) * steps,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

// 10³, ≈ 3.4·10³, 10⁴, ≈ 3.4·10⁴, ≈ 10⁵, ≈ 3·10⁵ material points with the matrix-free CG; the
// assembled tangents (LDLᵀ, PETSc) only to 10⁴: with the default LME support (γ = 1.8) a row holds
// ~10³ entries and the assembled tangent needs ~300 KiB per node (docs/otm_solvers.md).
BENCHMARK(BM_OtmThermalStep)
    ->ArgsProduct({{10, 15, 22, 32, 46, 67}, {0}})
    ->ArgsProduct({{10, 15, 22}, {1, 2, 3}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

BENCHMARK_MAIN();
