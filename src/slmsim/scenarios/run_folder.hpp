#pragma once
// The output folder of a run as a unit: a folder with summary.json holds a complete result, which
// no command deletes before a new one is complete (docs/architecture.md "Complete results").
#include <filesystem>

namespace slmsim::scenarios {

struct RunOptions;

/// Name of the subfolder that keeps an earlier complete result while `run --overwrite` replaces it.
inline constexpr const char* kPreviousRunFolder = "previous_run";

/// Called before anything is written into options.out_dir. A folder with summary.json holds a
/// complete run: `resume` refuses it (exit 2, nothing to resume); `run` refuses it unless
/// options.overwrite, in which case its outputs are moved into out_dir/previous_run/.
void guard_complete_result(const RunOptions& options);
/// After the new run wrote its summary.json: the earlier result set aside is deleted.
void drop_previous_result(const std::filesystem::path& out_dir);

}  // namespace slmsim::scenarios
