#pragma once
// Ray paths as VTK XML PolyData (the absorptivity scenario's ray_paths.vtp).
#include <string>
#include <vector>

#include "slmsim/core/vec3.hpp"

namespace slmsim::io {

/// Writes polylines as VTK XML PolyData (ASCII .vtp): one line cell per polyline, with a cell
/// field "ray" (the polyline's index). Written to "<path>.tmp" and renamed. Throws slmsim::Error on
/// I/O failure.
void write_ray_paths_vtp(const std::string& path, const std::vector<std::vector<Vec3>>& polylines);

}  // namespace slmsim::io
