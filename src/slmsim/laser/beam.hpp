#pragma once
// The laser beam: power P(t), radius R, intensity profile, direction, and the focal point
// moving along a scan path (thesis §2; docs/reference.md §1.2, §2.3).
//
// Radial profile (thesis eq. 9): I_r(r) = exp(-2 r²/R²) / (π R²/2 · (1 − e^{-2})) for r ≤ R
// and 0 outside (truncated at the beam radius, so ∫_disc I_r dA = 1). Top-hat:
// I_r = 1/(π R²) for r ≤ R.
//
// Units: W, s, m, J.
#include <optional>
#include <vector>

#include "slmsim/core/vec3.hpp"
#include "slmsim/laser/scan_path.hpp"

namespace slmsim::laser {

enum class BeamProfile { gaussian, top_hat };

/// Thesis eq. 9: truncated Gaussian radial density, 1/m², integrates to 1 over r ≤ R.
double gaussian_radial_density(double r, double beam_radius);
/// Uniform radial density 1/(π R²) for r ≤ R, 0 outside.
double top_hat_radial_density(double r, double beam_radius);
/// The density of `profile`.
double radial_density(BeamProfile profile, double r, double beam_radius);

/// Laser power as a function of time.
class PowerSchedule {
 public:
  enum class Kind { constant, pulse, table };

  /// P(t) = power for all t.
  static PowerSchedule constant(double power);
  /// P(t) = power for start ≤ t < start + duration, 0 otherwise.
  static PowerSchedule pulse(double power, double duration, double start = 0.0);
  /// Piecewise-linear through (times[i], powers[i]); times strictly increasing; P = 0 outside
  /// [times.front(), times.back()] (a laser that was never switched on emits nothing).
  static PowerSchedule table(std::vector<double> times, std::vector<double> powers);

  Kind kind() const { return kind_; }
  double power(double t) const;               // W
  double energy(double t0, double t1) const;  // ∫_{t0}^{t1} P dt, exact for every kind (J)
  double peak_power() const;

 private:
  Kind kind_ = Kind::constant;
  double power_ = 0.0, start_ = 0.0, duration_ = 0.0;
  std::vector<double> times_, powers_;
};

/// What the beam looks like at one instant.
struct BeamState {
  Vec3 focal_point;          // m, point on the beam axis
  Vec3 direction{0, 0, -1};  // unit vector of propagation
  double radius = 0.0;       // m
  double power = 0.0;        // W
  BeamProfile profile = BeamProfile::gaussian;
};

/// Where the laser power comes from when a scan path is attached.
enum class PowerSource {
  schedule,   ///< P(t) from `Beam::power` (the path only moves the focal point)
  scan_path,  ///< P(t) from the path's segment powers (W); the schedule is ignored
};

struct Beam {
  PowerSchedule power = PowerSchedule::constant(0.0);
  double radius = 0.0;  // m
  BeamProfile profile = BeamProfile::gaussian;
  Vec3 direction{0.0, 0.0, -1.0};   // normalised by validate()
  Vec3 focal_point{0.0, 0.0, 0.0};  // used when no path is attached
  std::optional<ScanPath> path;     // focal point moves along it
  PowerSource power_source = PowerSource::schedule;

  /// Throws slmsim::Error on a non-positive radius, zero direction, or a missing path for
  /// PowerSource::scan_path. Normalises `direction`.
  void validate();
  double power_at(double t) const;
  double energy(double t0, double t1) const;  // J, exact integral of power_at
  Vec3 focal_point_at(double t) const;
  BeamState state(double t) const;
};

/// Two unit vectors spanning the plane normal to unit vector `d` (right-handed: e1 × e2 = d).
void orthonormal_basis(const Vec3& d, Vec3& e1, Vec3& e2);

}  // namespace slmsim::laser
