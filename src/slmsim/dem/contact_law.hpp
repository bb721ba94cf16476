#pragma once
// The contact law, written once: small stateless parts (geometry, Hertz normal spring, normal
// damping, viscous regularised Coulomb tangential force, torques; one header per part,
// contact_part_*.hpp, listed in contact_parts.hpp) and their composition `evaluate_law`, in the
// shape of LAMMPS's granular sub-models. Every caller goes through these functions: the scalar
// ContactModel (contact.hpp), the packed sphere–sphere and sphere–plane kernels (contact_kernel.cpp,
// where the loop calls them per lane under `omp simd` and GCC vectorises the inlined code, four
// contacts per AVX2 instruction), and so System. The equations, their sources and the thesis's
// misprints are documented in contact.hpp.
//
// Rules for a part of the plain law (they keep the scalar and the packed results bit-identical):
// - straight-line arithmetic on doubles, no branches: a choice is a select `c ? a : b` of two
//   computed values (GCC turns it into a blend);
// - no FMA-dependent rounding: the kernels are compiled for baseline x86-64 and AVX2 (no FMA), so
//   every variant rounds every operation the same way;
// - no state: what a law must remember between steps (a tangential spring, rolling resistance)
//   goes into the pair's history slot (PairHistory), which the caller carries; those parts' functions
//   are composed by contact_law_history.hpp and run on the scalar path only.
#include <cmath>

#include "slmsim/dem/contact_parts.hpp"

namespace slmsim::dem::law {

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
