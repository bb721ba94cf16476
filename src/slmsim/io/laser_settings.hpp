#pragma once
// Scenario settings of the laser scenarios (kind = "absorptivity"), parsed in laser_settings.cpp.
#include <string>
#include <vector>

#include "slmsim/io/particle_file.hpp"

namespace slmsim::io {

class TomlReader;
struct Scenario;

struct AbsorptivitySettings {
  std::string bed_file;                  // particles.csv of a settled bed
  std::vector<ParticleRecord> particles; // loaded at validation time
};

/// Reads the keys of an "absorptivity" scenario (everything but kind/title/seed/output).
void read_absorptivity(TomlReader& root, Scenario& scenario);

}  // namespace slmsim::io
