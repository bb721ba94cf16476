#include "slmsim/dem/contact.hpp"

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"

namespace slmsim::dem {

double tsuji_alpha(double restitution) {
  const double e = restitution;
  return 1.2728 - 4.2783 * e + 11.087 * e * e - 22.348 * e * e * e + 27.467 * std::pow(e, 4) -
         18.022 * std::pow(e, 5) + 4.8218 * std::pow(e, 6);
}

ContactModel::ContactModel(const ContactParameters& p) : params_(p) {
  require(p.damping_ratio >= 0.0 && p.damping_ratio < 1.0, "contact: damping ratio must be in [0, 1)");
  require(p.restitution > 0.0 && p.restitution <= 1.0, "contact: restitution must be in (0, 1]");
  require(p.friction >= 0.0, "contact: friction coefficient must not be negative");
  require(p.tangential_damping_ratio >= 0.0, "contact: tangential damping ratio must not be negative");
  switch (p.damping) {
    case DampingModel::none:
      damping_prefactor_ = 0.0;
      break;
    // 2ζ √(m* k_t), k_t = 2E*a  →  2ζ √2 √(E* m* a)
    case DampingModel::thesis:
      damping_prefactor_ = 2.0 * p.damping_ratio * std::sqrt(2.0);
      break;
    // √2 α(e) √(m* k_n), k_n = (4/3) E* a
    case DampingModel::tsuji:
      damping_prefactor_ = std::sqrt(2.0) * tsuji_alpha(p.restitution) * std::sqrt(4.0 / 3.0);
      break;
  }
  rotation_factor_ = p.rotation_in_relative_velocity ? 1.0 : 0.0;
  friction_ = p.friction;
  tangential_ratio_ = p.tangential_damping_ratio;
  tangential_absolute_ = p.tangential_damping;
}

double hertz_contact_time(double meff, double reff, double eeff, double impact_speed) {
  const double v = impact_speed;
  return 2.868 * std::pow(meff * meff / (reff * eeff * eeff * v), 0.2);
}

double hertz_max_overlap(double meff, double reff, double eeff, double impact_speed) {
  const double v = impact_speed;
  return std::pow(15.0 * meff * v * v / (16.0 * eeff * std::sqrt(reff)), 0.4);
}

double thesis_damping_restitution(double zeta) {
  const double z = zeta * std::sqrt(6.0 / 5.0);
  return std::exp(-constants::pi * z / std::sqrt(1.0 - z * z));
}

double rayleigh_time(double radius, double density, double youngs_modulus, double poisson_ratio) {
  const double nu = poisson_ratio;
  const double shear = youngs_modulus / (2.0 * (1.0 + nu));
  return constants::pi * radius * std::sqrt(density / shear) / (0.1631 * nu + 0.8766);
}

}  // namespace slmsim::dem
