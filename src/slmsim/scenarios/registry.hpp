#pragma once
// The one table of scenario kinds: each row names the kind, its reader (the composition of the part
// readers of io/, docs/architecture.md "Settings read by part") and its runner. It feeds the
// dispatch of `slmsim run`, the `kind` rows of `slmsim list-models`, the accepted values of the
// `kind` key, and `slmsim list-keys` (the keys each reader accepts, which the test of
// docs/scenarios.md compares with the docs' key tables). A new kind is one row here.
#include <string>
#include <vector>

#include "slmsim/io/scenario.hpp"
#include "slmsim/io/summary.hpp"
#include "slmsim/scenarios/run_options.hpp"

namespace slmsim::scenarios {

/// Whether a kind runs on several MPI ranks (`mpirun -np N`; the OTM kinds, docs/otm_solvers.md
/// "MPI") or refuses more than one (its OpenMP threads only).
enum class Ranks { one, many };

struct KindEntry {
  std::string kind;     // the value of `kind` in a scenario file
  io::KindReader read;  // reads the kind's tables into Scenario (io/readers.hpp)
  io::Summary (*run)(const io::Scenario& scenario, const RunOptions& options);
  Ranks ranks;
  std::string description;  // one line for `slmsim list-models`
  std::string example;      // a shipped scenario of the kind (scenarios/), where `list-keys` starts
};

/// Every kind, in the order `list-models` prints them.
const std::vector<KindEntry>& kinds();
/// The row of `kind`, or null.
const KindEntry* find_kind(const std::string& kind);
/// The kinds that run on several MPI ranks (Ranks::many), in table order.
std::vector<std::string> mpi_kinds();

/// Every key the reader of `kind` accepts, as dotted paths (sorted): the reader is run on the
/// kind's example scenario and again with each accepted value of every choice it reads (recursively,
/// so the keys of a mode, a model or a distribution are found too), recording each key it reads.
/// `source_dir` holds scenarios/ (the example files). Throws slmsim::Error for an unknown kind.
std::vector<std::string> accepted_keys(const std::string& kind, const std::string& source_dir);

}  // namespace slmsim::scenarios
