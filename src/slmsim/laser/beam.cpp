#include "slmsim/laser/beam.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"

namespace slmsim::laser {

using constants::pi;

double gaussian_radial_density(double r, double beam_radius) {
  if (!(r <= beam_radius)) return 0.0;
  const double R2 = beam_radius * beam_radius;
  // Thesis eq. 9: e^{-2r²/R²} / (π R²/2 (1 − e^{-2})).
  return std::exp(-2.0 * r * r / R2) / (0.5 * pi * R2 * (1.0 - std::exp(-2.0)));
}

double top_hat_radial_density(double r, double beam_radius) {
  if (!(r <= beam_radius)) return 0.0;
  return 1.0 / (pi * beam_radius * beam_radius);
}

double radial_density(BeamProfile profile, double r, double beam_radius) {
  return profile == BeamProfile::gaussian ? gaussian_radial_density(r, beam_radius)
                                          : top_hat_radial_density(r, beam_radius);
}

PowerSchedule PowerSchedule::constant(double power) {
  require(std::isfinite(power) && power >= 0.0,
          "laser power must be finite and >= 0 W, got " + std::to_string(power));
  PowerSchedule s;
  s.kind_ = Kind::constant;
  s.power_ = power;
  return s;
}

PowerSchedule PowerSchedule::pulse(double power, double duration, double start) {
  require(std::isfinite(power) && power >= 0.0, "pulse power must be finite and >= 0 W");
  require(std::isfinite(duration) && duration > 0.0, "pulse duration must be > 0 s");
  require(std::isfinite(start), "pulse start must be finite");
  PowerSchedule s;
  s.kind_ = Kind::pulse;
  s.power_ = power;
  s.duration_ = duration;
  s.start_ = start;
  return s;
}

PowerSchedule PowerSchedule::table(std::vector<double> times, std::vector<double> powers) {
  require(times.size() == powers.size(), "power table: times and powers differ in length");
  require(times.size() >= 2, "power table needs at least two rows");
  for (std::size_t i = 0; i < times.size(); ++i) {
    require(std::isfinite(times[i]) && std::isfinite(powers[i]) && powers[i] >= 0.0,
            "power table row " + std::to_string(i + 1) + ": time and power must be finite, power >= 0");
    if (i > 0)
      require(times[i] > times[i - 1],
              "power table row " + std::to_string(i + 1) + ": times must increase strictly");
  }
  PowerSchedule s;
  s.kind_ = Kind::table;
  s.times_ = std::move(times);
  s.powers_ = std::move(powers);
  return s;
}

double PowerSchedule::power(double t) const {
  switch (kind_) {
    case Kind::constant:
      return power_;
    case Kind::pulse:
      return (t >= start_ && t < start_ + duration_) ? power_ : 0.0;
    case Kind::table: {
      if (t < times_.front() || t > times_.back()) return 0.0;
      auto it = std::upper_bound(times_.begin(), times_.end(), t);
      std::size_t i = static_cast<std::size_t>(it - times_.begin());
      if (i >= times_.size()) return powers_.back();
      const double a = (t - times_[i - 1]) / (times_[i] - times_[i - 1]);
      return powers_[i - 1] + a * (powers_[i] - powers_[i - 1]);
    }
  }
  return 0.0;
}

double PowerSchedule::energy(double t0, double t1) const {
  if (!(t1 > t0)) return 0.0;
  switch (kind_) {
    case Kind::constant:
      return power_ * (t1 - t0);
    case Kind::pulse: {
      const double a = std::max(t0, start_), b = std::min(t1, start_ + duration_);
      return b > a ? power_ * (b - a) : 0.0;
    }
    case Kind::table: {
      double e = 0.0;
      for (std::size_t i = 1; i < times_.size(); ++i) {
        const double a = std::max(t0, times_[i - 1]), b = std::min(t1, times_[i]);
        if (b <= a) continue;
        const double pa = power(a), pb = power(b);  // linear on the piece: trapezoid is exact
        e += 0.5 * (pa + pb) * (b - a);
      }
      return e;
    }
  }
  return 0.0;
}

double PowerSchedule::peak_power() const {
  if (kind_ == Kind::table) return *std::max_element(powers_.begin(), powers_.end());
  return power_;
}

void Beam::validate() {
  require(std::isfinite(radius) && radius > 0.0, "beam radius must be > 0 m");
  require(is_finite(direction) && norm(direction) > 0.0, "beam direction must be a non-zero vector");
  direction = normalized(direction);
  require(is_finite(focal_point), "beam focal point must be finite");
  if (power_source == PowerSource::scan_path)
    require(path.has_value() && !path->empty(), "beam power source 'scan_path' needs a scan path");
}

double Beam::power_at(double t) const {
  if (power_source == PowerSource::scan_path && path) return path->power(t);
  return power.power(t);
}

double Beam::energy(double t0, double t1) const {
  if (power_source == PowerSource::scan_path && path) return path->energy(t0, t1);
  return power.energy(t0, t1);
}

Vec3 Beam::focal_point_at(double t) const {
  if (path && !path->empty()) return path->position(t);
  return focal_point;
}

BeamState Beam::state(double t) const {
  BeamState s;
  s.focal_point = focal_point_at(t);
  s.direction = direction;
  s.radius = radius;
  s.power = power_at(t);
  s.profile = profile;
  return s;
}

void orthonormal_basis(const Vec3& d, Vec3& e1, Vec3& e2) {
  // Pick the axis least aligned with d (Frisvad-style robustness without singularity).
  const Vec3 a = std::fabs(d.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  e1 = normalized(cross(a, d));
  e2 = cross(d, e1);
}

}  // namespace slmsim::laser
