#pragma once
// Conductance laws between two touching spheres (thesis §3.4 eq. 38–40; docs/reference.md §3.5).
//
// Every law is written as H_ij = G_ij · κ(k_i, k_j) with a purely geometric factor G_ij
// (computed once per step from the positions) and a conductivity combination κ (evaluated
// at every trapezoidal iterate, because k depends on the temperature):
//
//   thesis            Q_ij = K_ij A_ij (Θ_j − Θ_i)/|x_j − x_i|      (eq. 38)
//                     G = A/d,   κ = ½(k_i + k_j)   (arithmetic mean, as the Zohdi-group code)
//   batchelor_obrien  H = 4a k_i k_j/(k_i + k_j)  = 2ka for equal k    (constriction limit)
//                     G = 4a,    κ = k_i k_j/(k_i + k_j)
//   liggghts          H = 4 k_i k_j/(k_i + k_j) √A_c = 2k√π a for equal k  (fix heat/gran/conduction)
//                     G = 4√A,   κ = k_i k_j/(k_i + k_j)
//
// Contact radius a (A = πa²):
//   intersection  the circle where the two sphere surfaces intersect (eq. 39–40):
//                 l_i = ½(d − (r_j² − r_i²)/d),  a² = r_i² − l_i²  (symmetric in i, j)
//   hertz         a = √(R* δ), R* = r_i r_j/(r_i + r_j), δ = r_i + r_j − d
//                 (the elastic contact radius; ≈ a_geo/√2 for small overlaps)
//
// Units: m, W/(m K), W/K. Pure inline functions: no allocation, no state.
#include <algorithm>
#include <cmath>

#include "slmsim/core/constants.hpp"

namespace slmsim::dem {

enum class ConductanceLaw { thesis, batchelor_obrien, liggghts };
enum class ContactRadiusModel { intersection, hertz };
/// Which temperature the contact's conductivities are taken at (thesis: "K at the contact").
///   particle_temperatures: k_i = k_i(Θ_i), k_j = k_j(Θ_j)  (default; then combined as above)
///   mean_temperature:      k_i = k_i(½(Θ_i + Θ_j)), k_j = k_j(½(Θ_i + Θ_j))
enum class ContactConductivity { particle_temperatures, mean_temperature };

const char* conductance_law_name(ConductanceLaw law);
const char* contact_radius_model_name(ContactRadiusModel model);

/// Squared contact radius a² (m²) of spheres r_i, r_j at centre distance d; 0 when not touching.
inline double contact_radius_squared(ContactRadiusModel model, double ri, double rj, double d) {
  const double overlap = ri + rj - d;
  if (!(overlap > 0.0) || !(d > 0.0)) return 0.0;
  if (model == ContactRadiusModel::hertz) return ri * rj / (ri + rj) * overlap;
  const double li = 0.5 * (d - (rj * rj - ri * ri) / d);  // eq. 40
  return std::max(ri * ri - li * li, 0.0);                // eq. 39: A = π(r_i² − l_i²)
}

/// The law's geometric factor (m) from the squared contact radius a² and the distance `length` the
/// thesis law conducts over: πa²/length (thesis), 4a (batchelor_obrien), 4√(πa²) (liggghts).
inline double law_geometry(ConductanceLaw law, double a2, double length) {
  switch (law) {
    case ConductanceLaw::thesis:
      return constants::pi * a2 / length;
    case ConductanceLaw::batchelor_obrien:
      return 4.0 * std::sqrt(a2);
    case ConductanceLaw::liggghts:
      return 4.0 * std::sqrt(constants::pi * a2);
  }
  return 0.0;
}

/// Geometric factor G (m) such that H = G·κ(k_i, k_j); 0 when not touching.
inline double conductance_geometry(ConductanceLaw law, ContactRadiusModel model, double ri, double rj,
                                   double d) {
  const double a2 = contact_radius_squared(model, ri, rj, d);
  if (a2 <= 0.0) return 0.0;
  return law_geometry(law, a2, d);
}

/// Conductivity combination κ (W/(m K)) of the law.
inline double combined_conductivity(ConductanceLaw law, double ki, double kj) {
  if (law == ConductanceLaw::thesis) return 0.5 * (ki + kj);
  const double sum = ki + kj;
  return sum > 0.0 ? ki * kj / sum : 0.0;
}

/// Contact conductance H_ij (W/K) so that the heat flow into i is H_ij (Θ_j − Θ_i).
inline double contact_conductance(ConductanceLaw law, ContactRadiusModel model, double ri, double rj,
                                  double d, double ki, double kj) {
  return conductance_geometry(law, model, ri, rj, d) * combined_conductivity(law, ki, kj);
}

/// Geometric factor G (m) of a sphere (radius r, centre height h above a plane) touching the plane
/// (h < r), so that H = G·κ(k_sphere, k_plane) with the law's κ: the same laws as for two spheres
/// with the plane as a sphere of infinite radius (docs/reference.md §3.5: A = π(r² − h²), distance h):
///   a² = r² − h² (intersection) or r (r − h) (hertz);  thesis G = πa²/h, batchelor_obrien 4a,
///   liggghts 4√(πa²). 0 when not touching.
inline double plate_conductance_geometry(ConductanceLaw law, ContactRadiusModel model, double r, double h) {
  const double overlap = r - h;
  if (!(overlap > 0.0) || !(h > 0.0)) return 0.0;
  const double a2 = model == ContactRadiusModel::hertz ? r * overlap : r * r - h * h;
  return law_geometry(law, a2, h);
}

}  // namespace slmsim::dem
