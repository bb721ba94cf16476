#include "slmsim/dem/time_step.hpp"

#include <algorithm>
#include <cmath>

#include "slmsim/core/constants.hpp"
#include "slmsim/dem/contact.hpp"

namespace slmsim::dem {

double stable_time_step(const material::Material& m, double scale, double r_min, double height, double g,
                        double steps_per_contact) {
  const double E = m.youngs_modulus(m.reference_temperature) * scale;
  const double nu = m.poisson_ratio;
  const double mass = m.density(m.reference_temperature) * 4.0 / 3.0 * constants::pi * r_min * r_min * r_min;
  const double v = std::max(std::sqrt(2.0 * g * height), 0.05);
  return hertz_contact_time(0.5 * mass, 0.5 * r_min, E / (2.0 * (1.0 - nu * nu)), v) / steps_per_contact;
}

}  // namespace slmsim::dem
