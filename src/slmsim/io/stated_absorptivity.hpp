#pragma once
// Internal to io/: the flat-surface absorptivity a scenario file states next to its reflectance
// keys (`rays.stated_absorptivity`, `reflectance.stated_absorptivity`; issue 14). The reader
// recomputes A₀ = 1 − R(0°) (normal incidence on a flat surface) from the model it built and
// refuses a file whose statement disagrees, so a comment can no longer drift from the keys.
#include "slmsim/io/toml_reader.hpp"
#include "slmsim/laser/reflectance.hpp"

namespace slmsim::io {

/// Largest accepted |stated − A₀| (the statement is checked to two decimals).
inline constexpr double kStatedAbsorptivityTolerance = 5e-3;

/// A₀ = 1 − R(cos θ = 1) of any reflectance model.
inline double flat_surface_absorptivity(const laser::ReflectanceModel& model) {
  return 1.0 - laser::reflectance(model, 1.0);
}

/// Reads the optional key `stated_absorptivity` of table `r` and fails (file, key, line; exit 2)
/// when it differs from A₀ of `model` by more than kStatedAbsorptivityTolerance.
void check_stated_absorptivity(TomlReader& r, const laser::ReflectanceModel& model);

}  // namespace slmsim::io
