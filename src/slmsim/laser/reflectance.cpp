#include "slmsim/laser/reflectance.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

#include "slmsim/core/error.hpp"

namespace slmsim::laser {

double fresnel_reflectance(double cos_incidence, double n, double kappa) {
  const double c = std::clamp(std::fabs(cos_incidence), 0.0, 1.0);
  const double s2 = std::max(0.0, 1.0 - c * c);
  const std::complex<double> N(n, kappa);
  const std::complex<double> N2 = N * N;
  const std::complex<double> w = std::sqrt(N2 - s2);  // principal root: Re ≥ 0
  const std::complex<double> rs = (c - w) / (c + w);
  const std::complex<double> rp = (N2 * c - w) / (N2 * c + w);
  return std::clamp(0.5 * (std::norm(rs) + std::norm(rp)), 0.0, 1.0);
}

void validate(const ReflectanceModel& model) {
  std::visit(
      [](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, StaticReflectance>) {
          require(m.reflectance >= 0.0 && m.reflectance <= 1.0, "static reflectance must lie in [0, 1]");
        } else if constexpr (std::is_same_v<T, ZohdiReflectance>) {
          require(m.n_ratio > 0.0 && std::isfinite(m.n_ratio), "refractive index ratio n must be > 0");
          require(m.mu_ratio > 0.0 && std::isfinite(m.mu_ratio), "permeability ratio mu must be > 0");
        } else {
          require(m.n > 0.0 && std::isfinite(m.n), "refractive index n must be > 0");
          require(m.kappa >= 0.0 && std::isfinite(m.kappa), "extinction index kappa must be >= 0");
        }
      },
      model);
}

double reflectance(const ReflectanceModel& model, double cos_incidence) {
  return std::visit([&](const auto& m) { return m(cos_incidence); }, model);
}

}  // namespace slmsim::laser
