#pragma once
// Measures of kind = "track" on the material points (docs/track.md): the melt pool at a time, and
// at the end the solidified track in cross-sections, its continuity and how far each particle
// fused. Pure functions over point clouds (no solver), tested in tests/unit/test_track_layer.cpp.
// Every point stands for a cell of edge h: extents are centre extents plus h (one cell), depths and
// heights reach the cell's face (h/2 beyond the centre). The plate's top is z = 0.
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "slmsim/core/vec3.hpp"

namespace slmsim::scenarios::track {

struct PoolMeasure {
  double length = 0.0, width = 0.0;  // x and y extents of the liquid points (m)
  double depth = 0.0;                // deepest liquid point below the plate top (m, ≥ 0)
  double height = 0.0;               // highest liquid point above it (m, ≥ 0)
  std::size_t points = 0;
};

/// The pool: the points flagged in `liquid` that are not flagged in `gone`.
PoolMeasure measure_pool(const std::vector<Vec3>& x, const std::vector<std::uint8_t>& liquid,
                         const std::vector<std::uint8_t>& gone, double h);

struct Section {
  double x = 0.0;
  double width = 0.0;        // y extent of the fused points above the plate top (0: no bead here)
  double height = 0.0;       // top of the fused points above the plate top
  double penetration = 0.0;  // depth of the fused points below the plate top (fusion into the plate)
  double contact_angle = std::numeric_limits<double>::quiet_NaN();  // degrees (section_contact_angle)
  std::vector<double> y, surface, track_top, fusion_depth;          // per y bin (NaN where empty)
};

/// One connected body of solidified track (bead_bodies): its x extent (cell faces) and point count.
struct Bead {
  double x_min = 0.0, x_max = 0.0;
  std::size_t points = 0;
};

/// Continuity along x (bead_bodies): the solidified track above the plate top in connected bodies.
struct Continuity {
  std::vector<Bead> beads;                      // bodies of ≥ 2 points, by x_min
  std::size_t satellites = 0;                   // single points linked to no other (below resolution)
  std::vector<std::pair<double, double>> gaps;  // x intervals of [x0, x1] longer than h/2 that no bead covers
  double gap_length = 0.0;                      // their total length (m)
  std::string verdict = "none";                 // "continuous" (one bead spans x0…x1), "beads", "none"
};

/// The bodies of the points flagged `fused` (and not `gone`) whose centre lies above the plate top
/// (z > 0): two points are linked when their distance is at most `link`·h (1.5: the face and edge
/// neighbours of the lattice, with 0.1 h of play for the moved points), the bodies are the connected
/// components of the links. The track from x0 to x1 is "continuous" when one body reaches from x0 to x1
/// (within h/2 at each end; other bodies beside it are counted as beads), "beads" when no body does (it
/// breaks into several bodies or leaves a gap: uncovered stretches longer than h/2, a missing column
/// of cells is h), "none" with no fused point above the plate.
Continuity bead_bodies(const std::vector<Vec3>& x, const std::vector<std::uint8_t>& fused,
                       const std::vector<std::uint8_t>& gone, double h, double x0, double x1,
                       double link = 1.5);

/// The wetting (contact) angle of a cross-section in degrees, from the section's bead cells: each point
/// (y_p, z_p > 0) occupies the lattice cell (⌊(y_p − y_lo)/h⌋, ⌊z_p/h⌋); a circle is fitted (algebraic
/// least squares, Kåsa) to the centres of the cells' exposed faces (not shared with another bead cell,
/// and not the bottom faces on the plate), and the angle inside the bead between the plate and the
/// circle where it meets the plate top is θ = acos(−z_c/R) (z_c the centre's height, R the radius:
/// 90° for a half disc, → 0 for a thin cap, 180° for a disc resting on the plate). NaN with fewer than
/// two layers of cells (no angle to resolve) or a degenerate fit. Accuracy on a sampled circular cap
/// (tests/unit/test_track_layer.cpp): within 5° for 30°–150° when the chord spans ≥ 16 cells.
double section_contact_angle(const std::vector<double>& y, const std::vector<double>& z, double h,
                             double y_lo);

struct TrackMeasure {
  std::vector<Section> sections;
  double width_mean = 0.0, width_std = 0.0, height_mean = 0.0, height_std = 0.0;
  double penetration_mean = 0.0, penetration_std = 0.0;
  double contact_angle_mean = 0.0, contact_angle_std = 0.0;  // degrees, over the sections that have one
  std::size_t contact_angle_sections = 0;
  double bead_fraction = 0.0;  // sections with fused material above the plate top
  int bead_segments = 0;       // runs of consecutive sections with a bead
  Continuity continuity;       // connection along x (bead_bodies)
};

/// Sections at x = x0, x0 + dx, … ≤ x1: the points within h/2 of the plane, binned in y (bins of h
/// over [−half_width, half_width]); `fused`: the points that melted during the run. The continuity is
/// that of bead_bodies over [x0, x1].
TrackMeasure measure_track(const std::vector<Vec3>& x, const std::vector<std::uint8_t>& fused,
                           const std::vector<std::uint8_t>& gone, double h, double x0, double x1, double dx,
                           double half_width);

struct FusedCounts {
  std::size_t fully = 0, partly = 0, none = 0;
  std::vector<double> fraction;  // per particle: mass fraction of its points that melted
};

/// Per particle (owner ≥ 0): the mass fraction of its points that melted; fully ≥ 1 − 1e-12 (every
/// point), partly > 0, none = 0.
FusedCounts count_fused(const std::vector<std::int32_t>& owner, std::size_t particles,
                        const std::vector<std::uint8_t>& fused, const std::vector<double>& mass);

/// The sections as CSV: section_x, y, surface_z, track_top_z, fusion_depth (nan where a bin is empty),
/// and the section's contact_angle_deg on each of its rows.
std::string sections_csv(const TrackMeasure& m);

}  // namespace slmsim::scenarios::track
