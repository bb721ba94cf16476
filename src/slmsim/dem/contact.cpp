#include "slmsim/dem/contact.hpp"

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/dem/contact_law_history.hpp"

namespace slmsim::dem {

ContactModel::ContactModel(const ContactParameters& p) : params_(p) {
  // Each part checks its parameters and sets its coefficients (contact_parts.hpp).
  law::ContactParts::configure(p, coefficients_, history_);
}

double ContactModel::pair_range(double reff, double eeff) const {
  return law::cohesion_range(history_, work_of_adhesion(), reff, eeff);
}

double ContactModel::wall_range(double reff, double eeff) const {
  return law::cohesion_range(history_, wall_work_of_adhesion(), reff, eeff);
}

bool ContactModel::sphere_sphere(const PairConstants& c, double range, const Vec3& xi, const Vec3& xj,
                                 const Vec3& vi, const Vec3& vj, const Vec3& wi, const Vec3& wj, double dt,
                                 law::PairHistory& h, PairForce& out) const {
  const Vec3 d = xi - xj;
  const double reach = c.radius_sum + range;
  if (norm2(d) >= reach * reach) {
    h = law::PairHistory{};
    return false;
  }
  const law::Geometry g = law::sphere_geometry(d.x, d.y, d.z, c.radius_sum, c.radius_sq_diff);
  return evaluate_history(work_of_adhesion(), range, g, c.reff, c.eeff, c.meff, vi - vj, wi, wj, dt, h, out);
}

bool ContactModel::sphere_plane(double range, const Vec3& xi, double ri, const Vec3& vi, const Vec3& wi,
                                double inv_mi, double compliance_i, double compliance_wall, const Vec3& point,
                                const Vec3& normal, double dt, law::PairHistory& h, PairForce& out) const {
  const double dist = dot(xi - point, normal);
  const double eeff = 1.0 / (compliance_i + compliance_wall);
  if (dist >= ri + range) {
    h = law::PairHistory{};
    return false;
  }
  return evaluate_history(wall_work_of_adhesion(), range,
                          law::plane_geometry(normal.x, normal.y, normal.z, dist, ri), ri, eeff, 1.0 / inv_mi,
                          vi, wi, Vec3{}, dt, h, out);
}

bool ContactModel::evaluate_history(double w, double range, const law::Geometry& g, double reff, double eeff,
                                    double meff, const Vec3& vrel, const Vec3& wi, const Vec3& wj, double dt,
                                    law::PairHistory& h, PairForce& out) const {
  law::Result r;
  if (!law::evaluate_history_law(coefficients(), history_, w, range, g, reff, eeff, meff, vrel.x, vrel.y,
                                 vrel.z, wi.x, wi.y, wi.z, wj.x, wj.y, wj.z, dt, h, r))
    return false;
  out.force = {r.fx, r.fy, r.fz};
  out.torque_i = {r.tix, r.tiy, r.tiz};
  out.torque_j = {r.tjx, r.tjy, r.tjz};
  out.overlap = g.overlap;
  return true;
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
