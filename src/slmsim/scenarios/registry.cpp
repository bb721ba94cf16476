#include "slmsim/scenarios/registry.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "slmsim/core/error.hpp"
#include "slmsim/io/readers.hpp"
#include "slmsim/io/toml_reader.hpp"
#include "slmsim/scenarios/absorptivity/runner.hpp"
#include "slmsim/scenarios/absorptivity/settings.hpp"
#include "slmsim/scenarios/laser_dem/runner.hpp"
#include "slmsim/scenarios/laser_dem/settings.hpp"
#include "slmsim/scenarios/otm_droplet/runner.hpp"
#include "slmsim/scenarios/otm_droplet/settings.hpp"
#include "slmsim/scenarios/otm_fusion/runner.hpp"
#include "slmsim/scenarios/otm_fusion/settings.hpp"
#include "slmsim/scenarios/otm_thermal/runner.hpp"
#include "slmsim/scenarios/otm_thermal/settings.hpp"
#include "slmsim/scenarios/plate_track/runner.hpp"
#include "slmsim/scenarios/plate_track/settings.hpp"
#include "slmsim/scenarios/powder_bed/runner.hpp"
#include "slmsim/scenarios/powder_bed/settings.hpp"
#include "slmsim/scenarios/spreading/runner.hpp"
#include "slmsim/scenarios/spreading/settings.hpp"
#include "slmsim/scenarios/track/runner.hpp"
#include "slmsim/scenarios/track/settings.hpp"

namespace slmsim::scenarios {

namespace {

io::ScenarioScope scope_of(const io::Scenario& sc) { return {sc.file, sc.kind, sc.seed}; }

// A kind's reader as the registry calls it: the kind's settings, made in the scenario, read by
// `Read` with the scenario's scope (file, kind, seed) or without it.
template <class Settings, void (*Read)(io::TomlReader&, const io::ScenarioScope&, Settings&)>
void scoped(io::TomlReader& r, io::Scenario& sc) {
  Read(r, scope_of(sc), sc.emplace_settings<Settings>());
}
template <class Settings, void (*Read)(io::TomlReader&, Settings&)>
void unscoped(io::TomlReader& r, io::Scenario& sc) {
  Read(r, sc.emplace_settings<Settings>());
}

}  // namespace

const std::vector<KindEntry>& kinds() {
  // One row per kind: name, reader, runner, MPI ranks, the line `list-models` prints, a shipped
  // example.
  constexpr Ranks one = Ranks::one, many = Ranks::many;
  // clang-format off
  static const std::vector<KindEntry> table = {
      {"powder_bed",   unscoped<io::PowderBedSettings, io::read_powder_bed>,       run_powder_bed,   one,  "drop a polydisperse powder into a container and settle it (thesis §3.5)", "scenarios/powder_bed_soft.toml"},
      {"absorptivity", scoped<io::AbsorptivitySettings, io::read_absorptivity>,    run_absorptivity, one,  "effective absorptivity of a settled bed with multiple reflections (rays)", "scenarios/absorptivity.toml"},
      {"laser_dem",    scoped<io::LaserDemSettings, io::read_laser_dem>,           run_laser_dem,    one,  "laser processing of a bed with the thermal DEM (thesis §3.6, Fig. 8)", "scenarios/laser_dem_track.toml"},
      {"otm_thermal",  scoped<io::OtmThermalSettings, io::read_otm_thermal>,       run_otm_thermal,  many, "meshfree OTM thermal solver with LME shape functions (thesis §4)", "scenarios/otm_table1.toml"},
      {"otm_fusion",   scoped<io::OtmFusionSettings, io::read_otm_fusion>,         run_otm_fusion,   many, "OTM thermo-mechanics: particles fusing on a bed (thesis §4.5, Figs. 15-16)", "scenarios/otm_fusion.toml"},
      {"otm_droplet",  scoped<io::OtmDropletSettings, io::read_otm_droplet>,       run_otm_droplet,  many, "OTM thermo-mechanics of free liquid drops (oscillation, coalescence)", "scenarios/otm_droplet.toml"},
      {"plate_track",  io::read_plate_track,                                       run_plate_track,  many, "one laser track on a bare plate, OTM thermal, melt pool vs Eagar-Tsai (docs/plate_track.md)", "scenarios/plate_track.toml"},
      {"track",        scoped<io::TrackSettings, io::read_track>,                  run_track,        many, "one laser track over a powder layer on a plate: powder, rays, melt, fusion (docs/track.md)", "scenarios/track.toml"},
      {"spreading",    unscoped<SpreadingSettings, read_spreading>,                run_spreading,    one,  "powder layers spread by a recoater blade or roller, layer after layer (docs/spreading.md)", "scenarios/spreading.toml"},
  };
  // clang-format on
  return table;
}

const KindEntry* find_kind(const std::string& kind) {
  for (const auto& k : kinds())
    if (k.kind == kind) return &k;
  return nullptr;
}

std::vector<std::string> mpi_kinds() {
  std::vector<std::string> names;
  for (const auto& k : kinds())
    if (k.ranks == Ranks::many) names.push_back(k.kind);
  return names;
}

std::vector<std::string> accepted_keys(const std::string& kind, const std::string& source_dir) {
  const KindEntry* entry = find_kind(kind);
  if (!entry) throw Error(fmt::format("unknown scenario kind '{}'", kind), ErrorKind::input);
  const std::string file = (std::filesystem::path(source_dir) / entry->example).string();
  // Breadth-first over sets of --set choices: the example as shipped, then each accepted value of
  // each choice the reader looked at; a variant that found keys not seen before is varied further
  // (so the keys behind a mode and then a model in it are found). A variant that fails to load
  // (a value that needs other keys) still records the keys read up to the failure: every reader
  // reads only keys it accepts.
  std::set<std::string> keys, tables, tried;
  std::vector<std::vector<std::string>> queue{{}};
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const auto overrides = queue[q];
    io::KeyCatalogue cat;
    try {
      io::catalogue_keys(file, overrides, cat);
    } catch (const Error&) {
    }
    const std::size_t before = keys.size();
    keys.insert(cat.keys.begin(), cat.keys.end());
    tables.insert(cat.tables.begin(), cat.tables.end());
    if (q > 0 && keys.size() == before) continue;
    if (overrides.size() >= 4) continue;
    for (const auto& [key, values] : cat.choices) {
      if (key == "kind") continue;
      for (const auto& v : values) {
        std::vector<std::string> next;
        for (const auto& o : overrides)
          if (o.rfind(key + "=", 0) != 0) next.push_back(o);
        next.push_back(key + "=" + v);
        std::vector<std::string> sorted = next;
        std::sort(sorted.begin(), sorted.end());
        if (tried.insert(fmt::format("{}", fmt::join(sorted, "\n"))).second) queue.push_back(next);
      }
    }
  }
  std::vector<std::string> out;
  for (const auto& k : keys)
    if (!tables.count(k)) out.push_back(k);
  return out;
}

}  // namespace slmsim::scenarios

namespace slmsim::io {

// The two functions io/scenario.hpp asks of the registry.
std::vector<std::string> scenario_kinds() {
  std::vector<std::string> names;
  for (const auto& k : scenarios::kinds()) names.push_back(k.kind);
  return names;
}

KindReader find_kind_reader(const std::string& kind) {
  const auto* k = scenarios::find_kind(kind);
  return k ? k->read : nullptr;
}

}  // namespace slmsim::io
