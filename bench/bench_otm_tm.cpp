// Time per thermo-mechanical OTM step (otm::ThermoMechanicalSolver::step: monolithic Newton with the
// AD Jacobian, SparseLU or BiCGSTAB+ILUT, LME rebuild) for an iron block of n³ cells (5 µm, one point
// per cell, γ_LME = 4) on a cold clamped bottom, the top layer heated with 0.1 W in total, Δt = 0.1 µs.
// Counters: points, nodes, dofs, Newton iterations per step, and the split of a step into assembly
// (point kernels + sparse assembly), linear solves and the update (points, rebuild).
//
//   ./build/release/bench/slmsim_bench_otm_tm --benchmark_counters_tabular=true
// Args: {cells per edge, linear solver (0 SparseLU, 1 BiCGSTAB+ILUT, 2 PETSc GMRES + ILU(0),
// 3 PETSc MUMPS LU)}; docs/otm_solvers.md.
//
// BM_OtmTwoDropAssembly: one ThermoMechanicalSolver::evaluate() (residual and, for Arg 1, the
// Jacobian; constrained as in Newton) of scenarios/otm_two_droplets.toml (728 points, 217 nodes,
// affine mass, hourglass stabilisation) after one step, at the predictor of the next step.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <vector>

#include "bench_otm_common.hpp"
#include "slmsim/io/scenario.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/mechanics.hpp"
#include "slmsim/otm/tm_solver.hpp"
#include "slmsim/scenarios/otm_droplet/settings.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

void BM_OtmThermoMechanicalStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double h = 5e-6;
  const auto iron = material::preset("iron");
  auto d = bench::iron_block(n, h);
  TmSettings s;
  s.lme.gamma = 4.0;
  s.linear_solver = state.range(1) == 0 ? TmLinearSolver::sparse_lu : TmLinearSolver::bicgstab_ilut;
  if (state.range(1) >= 2) {
    if (!petsc_available()) {
      state.SkipWithError("built without PETSc");
      return;
    }
    s.linear.backend = LinearBackend::petsc;
    if (state.range(1) == 3)
      s.linear.petsc_options = "-ksp_type preonly -pc_type lu -pc_factor_mat_solver_type mumps";
  }
  ThermoMechanicalSolver solver(d, iron, mechanics_parameters(iron), s);
  for (std::size_t a = 0; a < d.nodes.size(); ++a)
    if (d.nodes.positions[a].z < 1e-12) {
      solver.fix_temperature(a, 300.0);
      solver.fix_displacement(a);
    }
  solver.detect_surface({}, 6.0 * n * n * h * h);
  const auto power = bench::top_layer_power(d, n, h, 0.1);
  solver.step(1e-7, power);
  double newton = 0, steps = 0, assembly = 0, solve = 0, update = 0;
  for (auto _ : state) {
    const auto rep = solver.step(1e-7, power);
    newton += rep.newton_iterations;
    assembly += rep.assembly_seconds;
    solve += rep.solve_seconds;
    update += rep.update_seconds;
    ++steps;
  }
  state.counters["points"] = static_cast<double>(d.points.size());
  state.counters["nodes"] = static_cast<double>(d.nodes.size());
  state.counters["dofs"] = static_cast<double>(solver.dof_count());
  state.counters["newton"] = newton / steps;
  state.counters["assembly_s"] = assembly / steps;
  state.counters["solve_s"] = solve / steps;
  state.counters["update_s"] = update / steps;
  state.counters["s/newton"] = (assembly + solve) / newton;
  state.counters["krylov/solve"] = solver.linear_stats().solves
                                       ? static_cast<double>(solver.linear_stats().iterations) /
                                             static_cast<double>(solver.linear_stats().solves)
                                       : 0.0;
}

void BM_OtmTwoDropAssembly(benchmark::State& state) {
  const auto file =
      std::filesystem::path(__FILE__).parent_path().parent_path() / "scenarios" / "otm_two_droplets.toml";
  const io::Scenario sc = io::load_scenario(file.string());
  const io::OtmDropletSettings& o = sc.settings<io::OtmDropletSettings>();
  Discretisation d = generate(o.body, o.generator);
  ThermoMechanicalSolver solver(d, o.material, o.mechanics, o.tm);
  solver.detect_surface(o.surface, body_surface_area(o.body), d.spacing / o.generator.points_per_edge);
  solver.step(o.dt);
  const Eigen::VectorXd x = solver.predictor(o.dt);
  Eigen::VectorXd r;
  Eigen::SparseMatrix<double> K;
  const bool jacobian = state.range(0) != 0;
  for (auto _ : state) {
    solver.evaluate(o.dt, x, r, jacobian ? &K : nullptr, {}, true);
    benchmark::DoNotOptimize(r.data());
  }
  state.counters["points"] = static_cast<double>(d.points.size());
  state.counters["dofs"] = static_cast<double>(solver.dof_count());
  state.counters["nnz"] = static_cast<double>(K.nonZeros());
  double n2 = 0.0;  // Σ_p n_p²: the size of the per-point caches (S_p, scatter map)
  for (std::size_t p = 0; p < solver.shape().size(); ++p)
    n2 += static_cast<double>(solver.shape().neighbours(p) * solver.shape().neighbours(p));
  state.counters["sum_n2"] = n2;
}

}  // namespace

BENCHMARK(BM_OtmTwoDropAssembly)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OtmThermoMechanicalStep)
    ->Args({4, 0})
    ->Args({6, 0})
    ->Args({6, 1})
    ->Args({8, 0})
    ->Args({4, 2})
    ->Args({6, 2})
    ->Args({8, 2})
    ->Args({12, 0})
    ->Args({12, 2})
    ->Args({16, 2})
    ->Args({24, 2})
    ->Args({8, 3})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_MAIN();
