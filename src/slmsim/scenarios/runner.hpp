#pragma once
// One runner per scenario kind: builds the parts from a Scenario and drives the loop.
#include <filesystem>
#include <string>

#include "slmsim/io/scenario.hpp"
#include "slmsim/io/summary.hpp"

namespace slmsim::scenarios {

struct RunOptions {
  std::filesystem::path out_dir = "out";
  int threads = 0;          // 0: OpenMP default
  bool progress = true;
  std::string command_line; // echoed into summary.json
};

/// Runs the scenario, writes all outputs into options.out_dir, returns the summary.
io::Summary run(const io::Scenario& scenario, const RunOptions& options);

// Per-kind runners.
io::Summary run_powder_bed(const io::Scenario& scenario, const RunOptions& options);
io::Summary run_absorptivity(const io::Scenario& scenario, const RunOptions& options);

/// Common summary header (version, scenario, threads).
void describe_run(io::Summary& s, const io::Scenario& scenario, const RunOptions& options);
/// Turns a CSV series into a PNG with tools/plot_series.py; returns false (and warns) if unavailable.
bool plot_series(const std::filesystem::path& csv, const std::filesystem::path& png, const std::string& title);

}  // namespace slmsim::scenarios
