#pragma once
// Small geometric helpers shared by the laser module: an axis-aligned box and the
// absorber view through which the laser sees a body (thesis §2, design "one seam").
//
// The laser knows nothing of DEM or OTM. A body is shown to it as spheres (a DEM particle
// of radius r, or an OTM material point's detection sphere of radius r_det, thesis eq. 55)
// with optional volumes (for the volumetric source, deposited power = r·V). Units: m, m^3.
#include <cstddef>
#include <limits>
#include <span>

#include "slmsim/core/vec3.hpp"

namespace slmsim::laser {

/// Axis-aligned box [lo, hi] (m).
struct Box {
  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  Vec3 hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
          -std::numeric_limits<double>::infinity()};

  constexpr bool empty() const { return !(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z); }
  constexpr bool contains(const Vec3& p) const {
    return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
  }
  void expand(const Vec3& p) {
    lo = {std::fmin(lo.x, p.x), std::fmin(lo.y, p.y), std::fmin(lo.z, p.z)};
    hi = {std::fmax(hi.x, p.x), std::fmax(hi.y, p.y), std::fmax(hi.z, p.z)};
  }
  Vec3 size() const { return hi - lo; }
};

/// Read-only view of the absorbers (no ownership). `volumes` may be empty: then the sphere
/// volume 4/3 π r^3 is used wherever a volume is needed. `normals` may be empty (the default):
/// a ray then reflects at the tangent plane of the sphere it enters (DEM particles, eq. 45);
/// given (one outward normal per absorber, any length > 0), a ray that enters sphere i reflects
/// at the plane through the entry point with normal n_i instead, R is evaluated at the angle
/// between the ray and n_i, and a ray entering with d·n_i ≥ 0 (from the inside of that plane)
/// passes through without interacting (OTM surface points with indicator normals, docs/otm.md).
struct AbsorberView {
  std::span<const Vec3> centres;
  std::span<const double> radii;
  std::span<const double> volumes;     // optional (OTM material-point volumes)
  std::span<const Vec3> normals = {};  // optional per-absorber surface normals

  std::size_t size() const { return centres.size(); }
  /// Throws slmsim::Error if the spans disagree in length, hold a non-positive radius or a zero
  /// or non-finite normal.
  void validate() const;
  double volume(std::size_t i) const;
  Box bounds() const;  // box holding all spheres (empty box for no absorbers)
};

}  // namespace slmsim::laser
