// slmsim: particle-scale simulation of selective laser melting.
//
//   slmsim run [FILE] [--out DIR] [--threads N] [--set key=value ...]   run a scenario (default: built-in bed)
//   slmsim check FILE [--set key=value ...]                             validate, print the resolved scenario
//   slmsim list-models                                                  the models and their keywords
//
// Exit status: 0 success, 2 bad input (file, key, line named), 3 a physics guard stopped the run.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "slmsim/core/error.hpp"
#include "slmsim/io/scenario.hpp"
#include "slmsim/scenarios/models.hpp"
#include "slmsim/scenarios/runner.hpp"
#include "slmsim/version.hpp"

namespace {

std::string join_args(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("slmsim"));
  spdlog::set_pattern("[%H:%M:%S] %^%l%$ %v");

  CLI::App app{"slmsim: particle-scale simulation of selective laser melting (DEM, ray tracing, OTM)"};
  app.set_version_flag("--version", fmt::format("slmsim {} (git {})", slmsim::version_string, slmsim::git_revision));
  app.require_subcommand(1);
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "only warnings and errors, no progress line");

  std::string run_file, out_dir = "out", check_file;
  int threads = 0;
  std::vector<std::string> overrides, check_overrides;
  auto* run = app.add_subcommand("run", "run a scenario (without FILE: the built-in default powder bed)");
  run->add_option("file", run_file, "scenario file (TOML, SI units)");
  run->add_option("--out,-o", out_dir, "output folder")->capture_default_str();
  run->add_option("--threads,-j", threads, "OpenMP threads (default: all cores)")->check(CLI::Range(1, 1024));
  run->add_option("--set", overrides, "override a key, e.g. --set time.dt=1e-8 (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);

  auto* check = app.add_subcommand("check", "validate a scenario and print the resolved scenario; runs nothing");
  check->add_option("file", check_file, "scenario file")->required();
  check->add_option("--set", check_overrides, "override a key (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);

  auto* list = app.add_subcommand("list-models", "list the physical models and their scenario keywords");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (quiet) spdlog::set_level(spdlog::level::warn);

  try {
    if (*list) {
      std::cout << slmsim::scenarios::models_table();
      return 0;
    }
    if (*check) {
      const auto sc = slmsim::io::load_scenario(check_file, check_overrides);
      std::cout << sc.resolved_toml;
      std::cerr << fmt::format("{}: valid {} scenario\n", check_file, sc.kind);
      return 0;
    }
    if (*run) {
      const auto sc = run_file.empty() ? slmsim::io::default_scenario(overrides)
                                       : slmsim::io::load_scenario(run_file, overrides);
      slmsim::scenarios::RunOptions opt;
      opt.out_dir = out_dir;
      opt.threads = threads;
      opt.progress = !quiet;
      opt.command_line = join_args(argc, argv);
      spdlog::info("slmsim {} (git {}): {} scenario '{}' from {} -> {}", slmsim::version_string,
                   slmsim::git_revision, sc.kind, sc.title, sc.file, out_dir);
      slmsim::scenarios::run(sc, opt);
      spdlog::info("outputs in {}/ (summary.json, series.csv, particles.pvd, scenario.resolved.toml)", out_dir);
      return 0;
    }
  } catch (const slmsim::Error& e) {
    std::cerr << "slmsim: error: " << e.what() << "\n";
    return e.exit_status();
  } catch (const std::exception& e) {
    std::cerr << "slmsim: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
