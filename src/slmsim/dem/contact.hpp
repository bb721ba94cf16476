#pragma once
// Contact law between two spheres (thesis §3.2, eq. 16–30), composed of parts in the
// LAMMPS-granular spirit: Hertz normal spring + nonlinear damping + friction-limited
// tangential damping with its torque. The parts are written once in contact_law.hpp and shared
// with the batched kernels (contact_kernel.hpp). The constructor turns user parameters into
// coefficients once; the per-pair function is pure (no I/O, no allocation).
//
// Normal (eq. 20–21):  F_n = (4/3) E* √R* δ^{3/2} + d δ̇,   1/R* = 1/R_i + 1/R_j,
//                      1/E* = (1−ν_i²)/E_i + (1−ν_j²)/E_j,  δ = R_i + R_j − |x_i − x_j| (eq. 17)
// Damping (eq. 22, corrected): d = 2ζ √(2 E* m* a) with a = √(R* δ), i.e. 2ζ√(2E*m*)(R*δ)^{1/4}.
//   The δ^{1/4} placement in the thesis's eq. 22 is garbled; this form is ζ times the critical
//   damping of the local tangent stiffness k_t = 2E*a, whose restitution depends only on ζ
//   (docs/reference.md §3.3 (a)). Alternative: Tsuji et al. (1992) from a target restitution e,
//   d = √2 α(e) √(m* k_n), k_n = (4/3)E*a (docs/reference.md §3.3 (b)). Both are C·√(E* m* a).
// Tangential (eq. 25–28): F_t = −min(γ |v_t|, μ |F_n|) t,  t = v_t/|v_t|, where the relative
//   velocity at the contact point includes rotation by default,
//   v_c = v_i − v_j − (l_i ω_i + l_j ω_j) × n,  v_t = v_c − (v_c·n) n.
//   Eq. 30 as printed, v^norm = (v·n) v, is wrong: the normal part is (v·n) n.
//   The translational-only variant of the thesis (no ω term) is an option.
// Torque (eq. 18–19): the force acts at the contact point, which lies on the radical plane of
//   the two spheres at distance l_i = ½(d − (R_j² − R_i²)/d) from x_i (eq. 40). The thesis's
//   lever r_i + δ/2 in eq. 18 has the wrong sign of the δ/2 term (the contact point lies
//   *inside* sphere i, at r_i − δ/2 for equal radii); l_i is the exact value.
//   τ_i = (−l_i n) × F_t,  τ_j = (l_j n) × (−F_t).
// n points from j to i; forces are those acting on i.
#include <cmath>

#include "slmsim/core/vec3.hpp"
#include "slmsim/dem/contact_law.hpp"

namespace slmsim::dem {

// ContactParameters (every part's user parameters) and tsuji_alpha() are in contact_parts.hpp and
// contact_part_damping.hpp.

struct PairForce {
  Vec3 force;  // on i
  Vec3 torque_i;
  Vec3 torque_j;
  double overlap;
};

class ContactModel {
 public:
  ContactModel() : ContactModel(ContactParameters{}) {}
  explicit ContactModel(const ContactParameters& p);
  const ContactParameters& parameters() const { return params_; }

  /// Sphere–sphere contact; returns false (and leaves `out` untouched) without overlap.
  /// inv_m: inverse masses (0 for a static wall particle).
  inline bool sphere_sphere(const Vec3& xi, const Vec3& xj, double ri, double rj, const Vec3& vi,
                            const Vec3& vj, const Vec3& wi, const Vec3& wj, double inv_mi, double inv_mj,
                            double compliance_i, double compliance_j, PairForce& out) const {
    return sphere_sphere(pair_constants(ri, rj, inv_mi, inv_mj, compliance_i, compliance_j), xi, xj, vi, vj,
                         wi, wj, out);
  }

  /// Per-pair constants that do not change between neighbour-list builds.
  struct PairConstants {
    double radius_sum, reff, eeff, meff, radius_sq_diff;  // radius_sq_diff = r_j² − r_i²
    double inv_min_radius;                                // 1/min(r_i, r_j), for the overlap statistics
  };
  static PairConstants pair_constants(double ri, double rj, double inv_mi, double inv_mj, double compliance_i,
                                      double compliance_j) {
    return {ri + rj,
            ri * rj / (ri + rj),
            1.0 / (compliance_i + compliance_j),
            1.0 / (inv_mi + inv_mj),
            rj * rj - ri * ri,
            1.0 / (ri < rj ? ri : rj)};
  }
  /// The coefficients of the law, for the parts of contact_law.hpp and the batched kernels.
  using Coefficients = law::Coefficients;
  const Coefficients& coefficients() const { return coefficients_; }
  /// Same law as sphere_sphere() with the pair constants precomputed.
  inline bool sphere_sphere(const PairConstants& c, const Vec3& xi, const Vec3& xj, const Vec3& vi,
                            const Vec3& vj, const Vec3& wi, const Vec3& wj, PairForce& out) const {
    const Vec3 d = xi - xj;
    if (norm2(d) >= c.radius_sum * c.radius_sum) return false;
    const law::Geometry g = law::sphere_geometry(d.x, d.y, d.z, c.radius_sum, c.radius_sq_diff);
    evaluate(g, c.reff, c.eeff, c.meff, vi - vj, wi, wj, out);
    return true;
  }

  /// Sphere against a static plane through `point` with unit normal `normal` (into the domain).
  inline bool sphere_plane(const Vec3& xi, double ri, const Vec3& vi, const Vec3& wi, double inv_mi,
                           double compliance_i, double compliance_wall, const Vec3& point, const Vec3& normal,
                           PairForce& out) const {
    const double dist = dot(xi - point, normal);
    if (dist >= ri) return false;
    const double eeff = 1.0 / (compliance_i + compliance_wall);
    evaluate(law::plane_geometry(normal.x, normal.y, normal.z, dist, ri), ri, eeff, 1.0 / inv_mi, vi, wi,
             Vec3{}, out);
    return true;
  }

  /// Whether the law has a part with history or range (then System evaluates it on the scalar path).
  bool has_history() const { return history_.any(); }
  const law::HistoryCoefficients& history_coefficients() const { return history_; }
  double work_of_adhesion() const { return params_.work_of_adhesion; }
  double wall_work_of_adhesion() const {
    return params_.wall_work_of_adhesion < 0.0 ? params_.work_of_adhesion : params_.wall_work_of_adhesion;
  }
  /// How far beyond touching a contact may last (m): the JKR pull-off distance, else 0.
  double pair_range(double reff, double eeff) const;
  double wall_range(double reff, double eeff) const;

  /// The law with history (contact_law_history.hpp) between two spheres: advances the pair's
  /// history `h` by `dt`; returns false (history reset, `out` untouched) without contact.
  bool sphere_sphere(const PairConstants& c, const Vec3& xi, const Vec3& xj, const Vec3& vi, const Vec3& vj,
                     const Vec3& wi, const Vec3& wj, double dt, law::PairHistory& h, PairForce& out) const {
    return sphere_sphere(c, pair_range(c.reff, c.eeff), xi, xj, vi, vj, wi, wj, dt, h, out);
  }
  /// The same with the pair's pair_range(c.reff, c.eeff) given (System keeps it per candidate).
  bool sphere_sphere(const PairConstants& c, double range, const Vec3& xi, const Vec3& xj, const Vec3& vi,
                     const Vec3& vj, const Vec3& wi, const Vec3& wj, double dt, law::PairHistory& h,
                     PairForce& out) const;
  /// The same against a static plane (see the plain sphere_plane).
  bool sphere_plane(const Vec3& xi, double ri, const Vec3& vi, const Vec3& wi, double inv_mi,
                    double compliance_i, double compliance_wall, const Vec3& point, const Vec3& normal,
                    double dt, law::PairHistory& h, PairForce& out) const {
    return sphere_plane(wall_range(ri, 1.0 / (compliance_i + compliance_wall)), xi, ri, vi, wi, inv_mi,
                        compliance_i, compliance_wall, point, normal, dt, h, out);
  }
  /// The same with the wall_range(ri, E*) given (System keeps it per wall candidate).
  bool sphere_plane(double range, const Vec3& xi, double ri, const Vec3& vi, const Vec3& wi, double inv_mi,
                    double compliance_i, double compliance_wall, const Vec3& point, const Vec3& normal,
                    double dt, law::PairHistory& h, PairForce& out) const;

  /// Local damping coefficient d(δ) of the normal law (kg/s), for tests and the time-step estimate.
  double normal_damping(double overlap, double reff, double eeff, double meff) const {
    return law::normal_damping(coefficients(), eeff, meff, law::hertz_contact_radius(reff, overlap));
  }

 private:
  inline void evaluate(const law::Geometry& g, double reff, double eeff, double meff, const Vec3& vrel,
                       const Vec3& wi, const Vec3& wj, PairForce& out) const {
    law::PairHistory history;
    const law::Result r = law::evaluate_law(coefficients(), g, reff, eeff, meff, vrel.x, vrel.y, vrel.z, wi.x,
                                            wi.y, wi.z, wj.x, wj.y, wj.z, history);
    out.force = {r.fx, r.fy, r.fz};
    out.torque_i = {r.tix, r.tiy, r.tiz};
    out.torque_j = {r.tjx, r.tjy, r.tjz};
    out.overlap = g.overlap;
  }

  bool evaluate_history(double w, double range, const law::Geometry& g, double reff, double eeff, double meff,
                        const Vec3& vrel, const Vec3& wi, const Vec3& wj, double dt, law::PairHistory& h,
                        PairForce& out) const;

  ContactParameters params_;
  law::Coefficients coefficients_;
  law::HistoryCoefficients history_;
};

/// Analytical undamped Hertz collision (docs/reference.md §3.2).
double hertz_contact_time(double meff, double reff, double eeff, double impact_speed);
double hertz_max_overlap(double meff, double reff, double eeff, double impact_speed);
/// Restitution of the thesis damping law: e = exp(−π ζ'/√(1−ζ'²)), ζ' = ζ√(6/5) (docs/reference.md §3.3,
/// fit ≤ 1e-5).
double thesis_damping_restitution(double zeta);
/// Rayleigh time π R √(ρ/G) / (0.1631 ν + 0.8766).
double rayleigh_time(double radius, double density, double youngs_modulus, double poisson_ratio);

}  // namespace slmsim::dem
