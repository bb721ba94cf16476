#include "slmsim/scenarios/run_folder.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <string>

#include "slmsim/core/error.hpp"
#include "slmsim/scenarios/runner.hpp"

namespace slmsim::scenarios {

namespace fs = std::filesystem;

namespace {

// The files and folders a run writes into its folder (as io::remove_previous_outputs removes
// them), plus the run_NNN folders of a sweep.
bool is_run_output(const fs::directory_entry& entry) {
  const std::string name = entry.path().filename().string();
  const std::string ext = entry.path().extension().string();
  if (entry.is_directory()) return name.rfind("run_", 0) == 0;
  if (!entry.is_regular_file()) return false;
  return ext == ".vtu" || ext == ".pvd" || ext == ".vtp" || ext == ".csv" || ext == ".png" ||
         ext == ".json" || name == "scenario.resolved.toml" ||
         (name.rfind("checkpoint_", 0) == 0 && ext == ".bin");
}

void set_aside(const fs::path& dir) {
  const fs::path keep = dir / kPreviousRunFolder;
  std::error_code ec;
  // A previous_run/ left by an earlier --overwrite whose new run then completed is stale.
  fs::remove_all(keep, ec);
  fs::create_directory(keep, ec);
  if (ec)
    throw Error(fmt::format("output folder '{}': cannot create {}/ to keep the earlier result: {}",
                            dir.string(), kPreviousRunFolder, ec.message()));
  // summary.json last: while files move, the folder still says "complete" only if all are there.
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().filename() == "summary.json" || !is_run_output(entry)) continue;
    fs::rename(entry.path(), keep / entry.path().filename(), ec);
    if (ec)
      throw Error(fmt::format("{}: cannot move into {}/: {}", entry.path().string(), kPreviousRunFolder,
                              ec.message()));
  }
  fs::rename(dir / "summary.json", keep / "summary.json", ec);
  if (ec)
    throw Error(fmt::format("{}: cannot move into {}/: {}", (dir / "summary.json").string(),
                            kPreviousRunFolder, ec.message()));
  spdlog::info("the earlier complete result in {} is kept in {}/ until this run is complete", dir.string(),
               kPreviousRunFolder);
}

}  // namespace

void guard_complete_result(const RunOptions& options) {
  const fs::path& dir = options.out_dir;
  std::error_code ec;
  if (!fs::exists(dir / "summary.json", ec)) return;
  if (options.resume)
    throw Error(fmt::format(
        "{}: the run in this folder is complete (summary.json); there is nothing to resume, and resuming "
        "would re-simulate from its last checkpoint. To go on to a later time, run its scenario again with "
        "a longer time.end into a new folder: slmsim run {} --set time.end=T --out NEW_FOLDER",
        dir.string(), (dir / "scenario.resolved.toml").string()));
  if (!options.overwrite)
    throw Error(fmt::format(
        "output folder '{}' holds a complete run (summary.json); nothing was written. Choose another --out, "
        "or pass --overwrite to replace it (the earlier result is kept in {}/{}/ until the new run is "
        "complete)",
        dir.string(), dir.string(), kPreviousRunFolder));
  set_aside(dir);
}

void drop_previous_result(const fs::path& out_dir) {
  std::error_code ec;
  if (!fs::exists(out_dir / kPreviousRunFolder, ec)) return;
  if (!fs::exists(out_dir / "summary.json", ec)) return;
  fs::remove_all(out_dir / kPreviousRunFolder, ec);
  if (ec)
    spdlog::warn("{}/{}: cannot remove the replaced result: {}", out_dir.string(), kPreviousRunFolder,
                 ec.message());
}

}  // namespace slmsim::scenarios
