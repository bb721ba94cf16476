#pragma once
// The DEM parts of a scenario: the [contact] table (damping, friction, tangential law), read the
// same way by every kind with a DEM (powder_bed, laser_dem in its thermo-mechanical mode).
#include <string>
#include <vector>

#include "slmsim/dem/contact.hpp"
#include "slmsim/io/particle_file.hpp"

namespace slmsim::io {

class TomlReader;

/// Reads the keys of a [contact] table (finish() is left to the caller).
void read_contact(TomlReader& contact, dem::ContactParameters& cp);

/// The particles of the file that `key` of `table` names (a particles.csv of an earlier run, or a
/// LAMMPS file), relative to the scenario's folder; its path goes into `path`. Fails at the key with
/// `missing` when the key is absent, with the file reader's message when the file is bad, and with
/// `empty` when it holds no particles.
std::vector<ParticleRecord> read_particles_at(TomlReader& table, const std::string& key, std::string& path,
                                              const std::string& missing, const std::string& empty);

}  // namespace slmsim::io
