#include "slmsim/io/stated_absorptivity.hpp"

#include <fmt/format.h>

#include <cmath>
#include <string>
#include <type_traits>
#include <variant>

namespace slmsim::io {

namespace {

// How A₀ follows from the model's parameters, for the message.
std::string explain(const laser::ReflectanceModel& model, double stated) {
  return std::visit(
      [stated](const auto& m) -> std::string {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, laser::StaticReflectance>) {
          return fmt::format("the static reflectance R = {:g} absorbs A₀ = 1 − R = {:.4g}", m.reflectance,
                             1.0 - m.reflectance);
        } else if constexpr (std::is_same_v<T, laser::ZohdiReflectance>) {
          const double r0 = laser::zohdi_reflectance(1.0, m.n_ratio, m.mu_ratio);
          std::string s = fmt::format(
              "Zohdi's reflectance with n_ratio = {:g}, mu_ratio = {:g} has R(0°) = ((n̂ − μ̂)/(n̂ + μ̂))² = "
              "{:.4g}, "
              "so A₀ = {:.4g}",
              m.n_ratio, m.mu_ratio, r0, 1.0 - r0);
          if (stated > 0.0 && stated < 1.0) {
            const double q = std::sqrt(1.0 - stated);
            s += fmt::format(
                "; for A₀ = {:g} with mu_ratio = {:g} take n_ratio = {:.4g} (n̂ = μ̂ (1 + √(1 − A₀))/(1 − √(1 "
                "− A₀)))",
                stated, m.mu_ratio, m.mu_ratio * (1.0 + q) / (1.0 - q));
          }
          return s;
        } else {
          const double r0 = laser::fresnel_reflectance(1.0, m.n, m.kappa);
          return fmt::format(
              "the Fresnel reflectance with n = {:g}, kappa = {:g} has R(0°) = ((n − 1)² + κ²)/((n + 1)² + "
              "κ²) = "
              "{:.4g}, so A₀ = {:.4g}",
              m.n, m.kappa, r0, 1.0 - r0);
        }
      },
      model);
}

}  // namespace

void check_stated_absorptivity(TomlReader& r, const laser::ReflectanceModel& model) {
  const auto stated =
      r.optional_number("stated_absorptivity",
                        "the flat-surface absorptivity 1 − R(0°) that the reflectance keys give, in [0, 1]");
  if (!stated) return;
  if (!(*stated >= 0.0 && *stated <= 1.0))
    r.fail("stated_absorptivity",
           fmt::format("{:g} is not an absorptivity; accepted: a number in [0, 1]", *stated));
  const double a0 = flat_surface_absorptivity(model);
  if (std::fabs(*stated - a0) > kStatedAbsorptivityTolerance)
    r.fail("stated_absorptivity",
           fmt::format("the file states A₀ = {:g}, but {}; accepted: a statement within ±{:g} of {:.4g}, or "
                       "reflectance keys that give the stated value",
                       *stated, explain(model, *stated), kStatedAbsorptivityTolerance, a0));
}

}  // namespace slmsim::io
