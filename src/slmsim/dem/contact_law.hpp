#pragma once
// The contact law, written once: small stateless parts (geometry, Hertz normal spring, normal
// damping, viscous regularised Coulomb tangential force, torques) and their composition
// `evaluate_law`, in the shape of LAMMPS's granular sub-models. Every caller goes through these
// functions: the scalar ContactModel (contact.hpp), the packed sphere–sphere and sphere–plane
// kernels (contact_kernel.cpp, where the loop calls them per lane under `omp simd` and GCC
// vectorises the inlined code, four contacts per AVX2 instruction), and so System. The equations,
// their sources and the thesis's misprints are documented in contact.hpp.
//
// Rules for a part (they keep the scalar and the packed results bit-identical):
// - straight-line arithmetic on doubles, no branches: a choice is a select `c ? a : b` of two
//   computed values (GCC turns it into a blend);
// - no FMA-dependent rounding: the kernels are compiled for baseline x86-64 and AVX2 (no FMA), so
//   every variant rounds every operation the same way;
// - no state: what a law must remember between steps (a tangential spring, rolling resistance)
//   goes into the pair's history slot (PairHistory), which the caller carries; those parts are in
//   contact_law_history.hpp and run on the scalar path only.
#include <cmath>

namespace slmsim::dem::law {

/// The model coefficients, from ContactParameters (ContactModel's constructor turns the user's
/// parameters into these once).
struct Coefficients {
  double damping_prefactor;    // C in d = C √(E* m* a)
  double rotation_factor;      // 1: rotation enters the relative velocity at the contact, 0: not
  double friction;             // μ
  double tangential_ratio;     // γ_t = ratio · d_n where tangential_absolute < 0
  double tangential_absolute;  // γ_t in kg/s, negative: use the ratio
  bool clip_attractive;        // clip a net attractive normal force to zero
};

/// Per-pair state carried from step to step by the parts with history (contact_law_history.hpp):
/// the plain Hertz/viscous-Coulomb law of evaluate_law has none and ignores the slot. System keeps
/// one slot per Verlet pair and per (particle, wall) where the law has history (docs/dem_contact.md);
/// `size` is the number of doubles a slot holds.
struct PairHistory {
  static constexpr int size = 8;
  double contact = 0.0;                    // 1 while the contact is established, else 0
  double tangential[3] = {0.0, 0.0, 0.0};  // tangential spring displacement ξ, m
  double rolling[3] = {0.0, 0.0, 0.0};     // rolling spring angle θ_r (EPSD), rad
  double twist = 0.0;                      // twisting angle θ_tw, rad
};
static_assert(sizeof(PairHistory) == PairHistory::size * sizeof(double));

enum class Cohesion : int { none = 0, dmt = 1, jkr = 2 };
enum class Tangential : int { viscous = 0, linear_spring = 1, mindlin = 2 };
enum class Rolling : int { none = 0, constant_torque = 1, epsd = 2 };

/// The coefficients of the parts with history (ContactModel's constructor fills them).
struct HistoryCoefficients {
  Cohesion cohesion = Cohesion::none;
  Tangential tangential = Tangential::viscous;
  Rolling rolling = Rolling::none;
  bool twisting = false;
  double tangential_stiffness = 0.0;        // k_t in N/m (linear spring)
  double tangential_stiffness_ratio = 0.0;  // κ: k_t = κ · 2E*a (Mindlin)
  double rolling_friction = 0.0;            // μ_r (dimensionless): limit torque μ_r R* F_n
  double rolling_stiffness_factor = 0.0;    // EPSD: k_r = factor · μ_r² · k_n · R*²
  double rolling_damping_ratio = 0.0;       // EPSD: C_r = η_r · 2 √(I_r k_r), I_r = 1.4 m* R*²
  bool any() const {
    return cohesion != Cohesion::none || tangential != Tangential::viscous || rolling != Rolling::none ||
           twisting;
  }
};

/// Geometry of a contact: unit normal n (from j to i), overlap δ, distances l_i, l_j of the
/// contact point from the centres.
struct Geometry {
  double nx, ny, nz, overlap, lever_i, lever_j;
};

/// Sphere–sphere geometry from the separation d = x_i − x_j (|d| < r_i + r_j):
/// δ = r_i + r_j − |d|, l_i = ½(|d| − (r_j² − r_i²)/|d|) (the radical plane, eq. 40), l_j = |d| − l_i.
inline Geometry sphere_geometry(double dx, double dy, double dz, double radius_sum, double radius_sq_diff) {
  const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double inv_dist = 1.0 / dist;
  const double lever_i = 0.5 * (dist - radius_sq_diff * inv_dist);
  return {dx * inv_dist, dy * inv_dist, dz * inv_dist, radius_sum - dist, lever_i, dist - lever_i};
}

/// Sphere–plane geometry: the plane's unit normal (into the domain), the centre's distance `dist`
/// to it (< r): δ = r − dist, the contact point at l_i = dist, the plane as a body with l_j = 0.
inline Geometry plane_geometry(double nx, double ny, double nz, double dist, double radius) {
  return {nx, ny, nz, radius - dist, dist, 0.0};
}

/// Hertz contact radius a = √(R* δ).
inline double hertz_contact_radius(double reff, double overlap) { return std::sqrt(reff * overlap); }

/// Hertz normal spring (eq. 20): (4/3) E* √R* δ^{3/2} = (4/3) E* a δ.
inline double hertz_elastic_force(double eeff, double contact_radius, double overlap) {
  return (4.0 / 3.0) * eeff * contact_radius * overlap;
}

/// Normal damping coefficient (eq. 22, corrected; kg/s): d = C √(E* m* a).
inline double normal_damping(const Coefficients& c, double eeff, double meff, double contact_radius) {
  return c.damping_prefactor * std::sqrt(eeff * meff * contact_radius);
}

/// Normal force F_n = elastic + d δ̇ (δ̇ > 0 while approaching), clipped at 0 where asked.
inline double normal_force(const Coefficients& c, double elastic, double damping, double overlap_rate) {
  const double normal = elastic + damping * overlap_rate;
  const double clip = c.clip_attractive ? 0.0 : -HUGE_VAL;
  return normal < clip ? 0.0 : normal;
}

/// Tangential force (eq. 25–28): F_t = −min(γ_t |v_t|, μ |F_n|) v_t/|v_t|, and 0 where |v_t| = 0.
/// v_t is the tangential relative velocity at the contact point; γ_t from the normal damping d.
struct Vector {
  double x, y, z;
};
inline Vector tangential_force(const Coefficients& c, double vtx, double vty, double vtz, double normal,
                               double damping) {
  const double vt_norm = std::sqrt(vtx * vtx + vty * vty + vtz * vtz);
  const double gamma = c.tangential_absolute >= 0.0 ? c.tangential_absolute : c.tangential_ratio * damping;
  const double viscous = gamma * vt_norm, limit = c.friction * std::fabs(normal);
  const double magnitude = viscous < limit ? viscous : limit;
  const double safe_norm = vt_norm > 0.0 ? vt_norm : 1.0;
  const double scale = vt_norm > 0.0 ? -magnitude / safe_norm : 0.0;
  return {vtx * scale, vty * scale, vtz * scale};
}

/// The tangential relative velocity at the contact point, v_t = v_c − (v_c·n) n with
/// v_c = v_r − (l_i ω_i + l_j ω_j) × n (rotation_factor 0 drops the ω term).
inline Vector tangential_velocity(const Coefficients& c, const Geometry& g, double vrx, double vry,
                                  double vrz, double wix, double wiy, double wiz, double wjx, double wjy,
                                  double wjz) {
  const double nx = g.nx, ny = g.ny, nz = g.nz, lever_i = g.lever_i, lever_j = g.lever_j;
  const double sx = (lever_i * wix + lever_j * wjx) * c.rotation_factor;
  const double sy = (lever_i * wiy + lever_j * wjy) * c.rotation_factor;
  const double sz = (lever_i * wiz + lever_j * wjz) * c.rotation_factor;
  const double vcx = vrx - (sy * nz - sz * ny);
  const double vcy = vry - (sz * nx - sx * nz);
  const double vcz = vrz - (sx * ny - sy * nx);
  const double vcn = vcx * nx + vcy * ny + vcz * nz;
  return {vcx - vcn * nx, vcy - vcn * ny, vcz - vcn * nz};
}

/// What a contact gives: the force on i (on j: its negative) and the torques on i and j.
struct Result {
  double fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz;
};

/// The whole law at a contact of geometry g: relative velocity v_i − v_j (vr), angular velocities
/// ω_i, ω_j (w_j = 0 for a plane), effective radius R*, modulus E* and mass m*. The relative
/// velocity at the contact point is v_c = v_r − (l_i ω_i + l_j ω_j) × n (rotation_factor 0 drops the
/// ω term), v_t = v_c − (v_c·n) n; the torques are τ_i = −l_i (n × F_t), τ_j = −l_j (n × F_t).
inline Result evaluate_law(const Coefficients& c, const Geometry& g, double reff, double eeff, double meff,
                           double vrx, double vry, double vrz, double wix, double wiy, double wiz, double wjx,
                           double wjy, double wjz, PairHistory& /*history: none for this law*/) {
  const double nx = g.nx, ny = g.ny, nz = g.nz, lever_i = g.lever_i, lever_j = g.lever_j;
  const double a = hertz_contact_radius(reff, g.overlap);
  const double elastic = hertz_elastic_force(eeff, a, g.overlap);
  const double overlap_rate = -(vrx * nx + vry * ny + vrz * nz);  // δ̇ (eq. 23)
  const double damping = normal_damping(c, eeff, meff, a);
  const double normal = normal_force(c, elastic, damping, overlap_rate);
  const Vector vt = tangential_velocity(c, g, vrx, vry, vrz, wix, wiy, wiz, wjx, wjy, wjz);
  const Vector ft = tangential_force(c, vt.x, vt.y, vt.z, normal, damping);
  const double cx = ny * ft.z - nz * ft.y, cy = nz * ft.x - nx * ft.z, cz = nx * ft.y - ny * ft.x;  // n × F_t
  return {normal * nx + ft.x, normal * ny + ft.y, normal * nz + ft.z, -lever_i * cx, -lever_i * cy,
          -lever_i * cz,      -lever_j * cx,      -lever_j * cy,      -lever_j * cz};
}

}  // namespace slmsim::dem::law
