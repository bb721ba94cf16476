// The kind registry (scenarios/registry.cpp) is the one list of scenario kinds, and a kind is its
// folder src/slmsim/scenarios/<kind>/ plus its row (docs/extending.md, "Adding a scenario kind"):
// every row is complete (a unique name, its reader and runner, how many MPI ranks it runs on, a
// description, a shipped example that its reader reads as that kind) and has its folder; dispatch,
// the accepted values of `kind` and the MPI check of the CLI are read from the rows.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>

#include "slmsim/io/scenario.hpp"
#include "slmsim/scenarios/registry.hpp"
#include "slmsim/source_dir.hpp"

using namespace slmsim;

TEST(KindRegistry, EveryKindIsAFolderAndACompleteRow) {
  const std::filesystem::path source = SLMSIM_SOURCE_DIR;
  std::set<std::string> names;
  for (const auto& k : scenarios::kinds()) {
    SCOPED_TRACE(k.kind);
    EXPECT_TRUE(names.insert(k.kind).second) << "two rows of one kind";
    EXPECT_NE(k.read, nullptr);
    EXPECT_NE(k.run, nullptr);
    EXPECT_FALSE(k.description.empty());
    EXPECT_EQ(scenarios::find_kind(k.kind), &k);
    const auto folder = source / "src/slmsim/scenarios" / k.kind;
    for (const char* f : {"settings.hpp", "settings.cpp", "runner.hpp", "runner.cpp"})
      EXPECT_TRUE(std::filesystem::exists(folder / f)) << (folder / f);
    // The example is read by the row's reader (the registry's `kind` values come from the rows).
    const io::Scenario sc = io::load_scenario((source / k.example).string());
    EXPECT_EQ(sc.kind, k.kind);
  }
  EXPECT_EQ(io::scenario_kinds().size(), names.size());
  EXPECT_EQ(scenarios::find_kind("no_such_kind"), nullptr);
}

TEST(KindRegistry, TheMpiKindsAreTheRowsThatRunOnManyRanks) {
  const auto mpi = scenarios::mpi_kinds();
  for (const auto& k : scenarios::kinds()) {
    SCOPED_TRACE(k.kind);
    const bool listed = std::find(mpi.begin(), mpi.end(), k.kind) != mpi.end();
    EXPECT_EQ(listed, k.ranks == scenarios::Ranks::many);
  }
  // The OTM kinds (docs/otm_solvers.md, "MPI"); the DEM kinds keep their OpenMP path.
  EXPECT_NE(std::find(mpi.begin(), mpi.end(), "otm_thermal"), mpi.end());
  EXPECT_EQ(std::find(mpi.begin(), mpi.end(), "powder_bed"), mpi.end());
}
