// slmsim: particle-scale simulation of selective laser melting.
//
// clang-format off
//   slmsim run [FILE] [--out DIR] [--threads N] [--set k=v ...] [--unset k ...] [--overwrite]
//   slmsim check FILE [--set k=v ...] [--unset k ...]     validate, print the resolved scenario
//   slmsim resume DIR [--threads N]                       continue an interrupted run
//   slmsim list-models                                    every kind, model and option keyword
//   slmsim list-keys [KIND]                               every key each kind's reader accepts
//   slmsim scanpath inspect FILE [--nominal-power W]      summary of a scan-path file
// -q/--quiet goes before or after the subcommand.
//
// Exit status: 0 success, 2 bad input (file, key, line named), 3 a physics guard stopped the run.
// clang-format on
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <thread>

#include "slmsim/core/error.hpp"
#include "slmsim/core/interrupt.hpp"
#include "slmsim/core/parallel.hpp"
#include "slmsim/io/scenario.hpp"
#include "slmsim/laser/scan_path.hpp"  // scanpath subcommand
#include "slmsim/scenarios/models.hpp"
#include "slmsim/scenarios/registry.hpp"
#include "slmsim/scenarios/runner.hpp"
#include "slmsim/source_dir.hpp"
#include "slmsim/version.hpp"

namespace {

std::string join_args(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  return s;
}

// The kinds that run on several MPI ranks (the registry's Ranks::many: the OTM kinds; docs/otm_solvers.md,
// "MPI"). The DEM kinds keep their OpenMP path and are refused under more than one rank.
bool runs_on_mpi_ranks(const std::string& kind) {
  const auto* k = slmsim::scenarios::find_kind(kind);
  return k && k->ranks == slmsim::scenarios::Ranks::many;
}

}  // namespace

int main(int argc, char** argv) {
  // MPI first (only under mpirun/mpiexec; finalised at exit), so every rank parses the same arguments.
  int ranks = 1;
  try {
    ranks = slmsim::parallel::init(&argc, &argv);
  } catch (const slmsim::Error& e) {
    std::cerr << "slmsim: error: " << e.what() << "\n";
    return e.exit_status();
  }
  spdlog::set_default_logger(spdlog::stderr_color_mt("slmsim"));
  spdlog::set_pattern(ranks > 1 ? "[%H:%M:%S] %^%l%$ [rank 0 of " + std::to_string(ranks) + "] %v"
                                : "[%H:%M:%S] %^%l%$ %v");
  // Ranks other than 0 print nothing but their own errors (rank 0 speaks for the run).
  const bool speaks = slmsim::parallel::rank() == 0;
  if (!speaks) spdlog::set_level(spdlog::level::off);

  CLI::App app{"slmsim: particle-scale simulation of selective laser melting (DEM, ray tracing, OTM)"};
  app.set_version_flag("--version",
                       fmt::format("slmsim {} (git {})", slmsim::version_string, slmsim::git_revision));
  app.require_subcommand(1);
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "only warnings and errors, no progress line");

  std::string run_file, out_dir = "out", check_file;
  int threads = 0;
  std::vector<std::string> overrides, check_overrides, unsets, check_unsets;
  bool overwrite = false;
  auto* run = app.add_subcommand("run", "run a scenario (without FILE: the built-in default powder bed)");
  run->add_option("file", run_file, "scenario file (TOML, SI units)");
  run->add_option("--out,-o", out_dir, "output folder")->capture_default_str();
  run->add_option("--threads,-j", threads, "OpenMP threads (default: all cores)")->check(CLI::Range(1, 1024));
  run->add_option("--set", overrides, "override a key, e.g. --set time.dt=1e-8 (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  run->add_option("--unset", unsets,
                  "remove a key of the file before --set, e.g. --unset reflectance.mu_ratio (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  run->add_flag("--overwrite", overwrite,
                "replace a complete run in --out (kept in OUT/previous_run/ until the new run is complete)");

  auto* check =
      app.add_subcommand("check", "validate a scenario and print the resolved scenario; runs nothing");
  check->add_option("file", check_file, "scenario file")->required();
  check->add_option("--set", check_overrides, "override a key (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  check->add_option("--unset", check_unsets, "remove a key of the file before --set (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);

  long long stop_at_step = -1;
  run->add_option("--stop-at-step", stop_at_step,
                  "write a checkpoint after this step and stop (as on SIGINT)")
      ->group("");  // hidden: used by the restart tests

  std::string resume_dir;
  int resume_threads = 0;
  auto* resume =
      app.add_subcommand("resume", "continue an interrupted run from the newest valid checkpoint in DIR");
  resume->add_option("dir", resume_dir, "output folder of the interrupted run")->required();
  resume->add_option("--threads,-j", resume_threads, "OpenMP threads")->check(CLI::Range(1, 1024));

  auto* list = app.add_subcommand("list-models", "list the physical models and their scenario keywords");
  std::string keys_kind;
  auto* list_keys =
      app.add_subcommand("list-keys", "list every scenario key each kind accepts (KIND KEY per line)");
  list_keys->add_option("kind", keys_kind, "only this kind");

  // --- scanpath subcommand (laser module, issue 3) ---
  std::string scanpath_file;
  double scanpath_nominal_power = 0.0;
  auto* scanpath =
      app.add_subcommand("scanpath", "scan-path files (six-column segment format, docs/laser.md)");
  scanpath->require_subcommand(1);
  auto* scanpath_inspect =
      scanpath->add_subcommand("inspect", "print total time, energy, bounding box, longest jump");
  scanpath_inspect->add_option("file", scanpath_file, "scan-path file")->required();
  scanpath_inspect->add_option("--nominal-power", scanpath_nominal_power,
                               "W; needed by 'units mm' files (power given as a fraction)");
  // --- end scanpath subcommand ---

  // -q after the subcommand as well (slmsim run FILE -q).
  for (auto* sub : {run, check, resume, list, list_keys, scanpath_inspect})
    sub->add_flag("-q,--quiet", quiet, "only warnings and errors, no progress line");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (quiet && speaks) spdlog::set_level(spdlog::level::warn);

  try {
    if (*list) {
      std::cout << slmsim::scenarios::models_table();
      return 0;
    }
    if (*list_keys) {
      spdlog::set_level(spdlog::level::err);  // the variants it reads may warn
      for (const auto& k : slmsim::scenarios::kinds()) {
        if (!keys_kind.empty() && k.kind != keys_kind) continue;
        for (const auto& key : slmsim::scenarios::accepted_keys(k.kind, SLMSIM_SOURCE_DIR))
          std::cout << k.kind << ' ' << key << '\n';
      }
      if (!keys_kind.empty() && !slmsim::scenarios::find_kind(keys_kind))
        throw slmsim::Error(fmt::format("list-keys: unknown kind '{}'; accepted: {}", keys_kind,
                                        fmt::join(slmsim::io::scenario_kinds(), ", ")));
      return 0;
    }
    if (*scanpath_inspect) {  // scanpath subcommand
      const auto path = slmsim::laser::read_scan_path(scanpath_file, scanpath_nominal_power);
      std::cout << slmsim::laser::format_summary(slmsim::laser::summarize(path));
      return 0;
    }
    if (*check) {
      const auto sc = slmsim::io::load_scenario(check_file, check_overrides, check_unsets);
      for (const auto& w : sc.warnings) spdlog::warn("{}", w);
      std::cout << sc.resolved_toml;
      std::cerr << fmt::format("{}: valid {} scenario\n", check_file, sc.kind);
      return 0;
    }
    if (*run || *resume) {
      slmsim::scenarios::RunOptions opt;
      slmsim::io::Scenario sc;
      if (*resume) {
        opt.resume = true;
        out_dir = resume_dir;
        threads = resume_threads;
        sc = slmsim::io::load_scenario(
            (std::filesystem::path(resume_dir) / "scenario.resolved.toml").string());
      } else {
        sc = run_file.empty() ? slmsim::io::default_scenario(overrides, unsets)
                              : slmsim::io::load_scenario(run_file, overrides, unsets);
      }
      opt.out_dir = out_dir;
      opt.overwrite = overwrite;
      opt.threads = threads;
      if (ranks > 1 && threads == 0 && !std::getenv("OMP_NUM_THREADS")) {  // MPI: ranks share the cores
        const char* local = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
        const int per_node = local ? std::max(1, std::atoi(local)) : ranks;
        opt.threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / per_node);
      }
      opt.progress = !quiet;
      opt.stop_at_step = stop_at_step;
      opt.command_line = join_args(argc, argv);
      opt.progress = opt.progress && speaks;
      if (ranks > 1 && !runs_on_mpi_ranks(sc.kind))
        throw slmsim::Error(fmt::format(
            "{}: kind = \"{}\" runs on one process (OpenMP threads: --threads N), not on {} MPI ranks; "
            "under mpirun only the OTM kinds run ({}): run it without mpirun",
            sc.file, sc.kind, ranks, fmt::join(slmsim::scenarios::mpi_kinds(), ", ")));
      spdlog::info("slmsim {} (git {}): {} scenario '{}' from {} -> {}", slmsim::version_string,
                   slmsim::git_revision, sc.kind, sc.title, sc.file, out_dir);
      slmsim::install_interrupt_handlers();
      try {
        slmsim::scenarios::run(sc, opt);
      } catch (const slmsim::scenarios::Interrupted& i) {
        if (speaks)
          std::cerr << fmt::format("slmsim: {}; checkpoint written to {}\nresume with: {}slmsim resume {}\n",
                                   i.signal_number ? fmt::format("interrupted by signal {}", i.signal_number)
                                                   : std::string("stopped as requested (--stop-at-step)"),
                                   i.checkpoint, ranks > 1 ? fmt::format("mpirun -np {} ", ranks) : "",
                                   out_dir);
        return i.signal_number ? 128 + i.signal_number : 0;
      }
      // The files differ by kind (particles.pvd, points.pvd, sweep.csv, ...); summary.json lists them.
      spdlog::info("outputs in {}/ (listed under output.* in summary.json)", out_dir);
      return 0;
    }
  } catch (const slmsim::Error& e) {
    // Under MPI every rank meets the same error (the ranks' control flow is the same); rank 0 says it.
    if (speaks) std::cerr << "slmsim: error: " << e.what() << "\n";
    return e.exit_status();
  } catch (const std::exception& e) {
    std::cerr << "slmsim: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
