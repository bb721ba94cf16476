#pragma once
// Reflectance models for a ray hitting an absorber (thesis §3.4 eq. 37, 48; docs/reference.md §1.1).
//
//  * static:  R fixed (thesis: "a global static parameter"); give R or the absorptivity 1 − R.
//  * zohdi:   real index ratio n̂ and permeability ratio μ̂ (Zohdi 2013, docs/reference.md §1.1):
//               s = sin θ, c = cos θ, q = sqrt(n̂² − s²)
//               r⊥ = (c − q/μ̂)/(c + q/μ̂),  r∥ = ((n̂²/μ̂)c − q)/((n̂²/μ̂)c + q),  R = (r⊥² + r∥²)/2
//             and R = 1 when s/n̂ > 1 (total internal reflection, only for n̂ < 1).
//  * fresnel: complex index N = n + iκ of the absorber, incidence from vacuum, unpolarised:
//               w = sqrt(N² − s²),  r_s = (c − w)/(c + w),  r_p = (N²c − w)/(N²c + w),
//               R = (|r_s|² + |r_p|²)/2;  at normal incidence R = ((n−1)² + κ²)/((n+1)² + κ²).
// θ is the angle between the incoming ray and the outward surface normal (eq. 48).
#include <algorithm>
#include <cmath>
#include <variant>

namespace slmsim::laser {

/// Zohdi reflectance R(cos θ; n̂, μ̂), 0 ≤ R ≤ 1 (inline: evaluated once per hit).
inline double zohdi_reflectance(double cos_incidence, double n_ratio, double mu_ratio = 1.0) {
  const double c = std::clamp(std::fabs(cos_incidence), 0.0, 1.0);
  const double s2 = std::max(0.0, 1.0 - c * c);
  const double q2 = n_ratio * n_ratio - s2;
  if (q2 <= 0.0) return 1.0;  // total internal reflection: s/n̂ ≥ 1
  const double q = std::sqrt(q2);
  // r⊥ = A/B, r∥ = C/D; R = (r⊥² + r∥²)/2 = (A²D² + C²B²)/(2B²D²): one division.
  const double qm = q / mu_ratio;
  const double A = c - qm, B = c + qm;
  const double a = n_ratio * n_ratio / mu_ratio * c;
  const double C = a - q, D = a + q;
  const double AD = A * D, CB = C * B, BD = B * D;
  return std::clamp((AD * AD + CB * CB) / (2.0 * BD * BD), 0.0, 1.0);
}
/// Unpolarised Fresnel reflectance of a medium with complex index n + iκ, from vacuum.
double fresnel_reflectance(double cos_incidence, double n, double kappa);

struct StaticReflectance {
  double reflectance = 0.0;
  double operator()(double /*cos_incidence*/) const { return reflectance; }
};
struct ZohdiReflectance {
  double n_ratio = 2.0;
  double mu_ratio = 1.0;
  double operator()(double cos_incidence) const {
    return zohdi_reflectance(cos_incidence, n_ratio, mu_ratio);
  }
};
struct FresnelReflectance {
  double n = 1.0;
  double kappa = 0.0;
  double operator()(double cos_incidence) const { return fresnel_reflectance(cos_incidence, n, kappa); }
};

/// One model per run; the tracer visits the variant once per step, outside the ray loop.
using ReflectanceModel = std::variant<StaticReflectance, ZohdiReflectance, FresnelReflectance>;

/// Static model from an absorptivity α (R = 1 − α).
inline StaticReflectance from_absorptivity(double absorptivity) { return {1.0 - absorptivity}; }
/// Throws slmsim::Error for parameters outside their range (R ∉ [0,1], n̂ ≤ 0, μ̂ ≤ 0, n ≤ 0, κ < 0).
void validate(const ReflectanceModel& model);
/// Evaluates any model (convenience; not for hot loops).
double reflectance(const ReflectanceModel& model, double cos_incidence);

}  // namespace slmsim::laser
