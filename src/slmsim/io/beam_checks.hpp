#pragma once
// Checks of a beam's scan path against the body it heats (laser_dem bed, OTM body), shared by the
// scenario readers.
#include <string>
#include <vector>

#include "slmsim/core/vec3.hpp"
#include "slmsim/laser/beam.hpp"

namespace slmsim::io {

class TomlReader;

/// Every exposure segment (power > 0 for a positive time) of beam.path must keep the beam axis over
/// the body's footprint [lo, hi] in x and y, widened by the beam radius (the axis is followed to
/// the top z = hi.z). Fails on beam.scan_path naming the scan-path file and line, or on
/// beam.track_end for a straight track. A path longer than `end_time` adds a warning (the energy
/// delivered and the energy of the whole path) to the reader's ReadContext notes (which become
/// Scenario::warnings). `body` names the body in messages ("the bed"). Returns false when the beam
/// has no path (the caller checks beam.focal_point instead).
bool check_beam_path(TomlReader& beam_table, const laser::Beam& beam, const Vec3& lo, const Vec3& hi,
                     double end_time, const std::string& body);

}  // namespace slmsim::io
