#pragma once
// Gear predictor-corrector, 5-value form (thesis §3.1 eq. 12–14, §3.3 eq. 31–35;
// docs/reference.md §3.1), for translation and rotation.
//
// Convention: we store unscaled derivatives (x, ẋ, ẍ, x⁽³⁾, x⁽⁴⁾). In the scaled (Nordsieck)
// form r_k = Δt^k/k! x^(k) the predictor is the Pascal-triangle matrix and the corrector
// r_k += c_k Δ with Δ = (Δt²/2)(a_new − a_pred). Unscaled, eq. 33 reads
//   x^(α) += c_α · α!/Δt^α · Δt²/2 · Δa:
//   x += c0 Δt²/2 Δa,  ẋ += c1 Δt/2 Δa,  ẍ += c2 Δa,  x⁽³⁾ += 3 c3/Δt Δa,  x⁽⁴⁾ += 12 c4/Δt² Δa.
// Coefficients (eq. 34): (19/90, 3/4, 1, 1/2, 1/12), the set for velocity-dependent forces
// (Pöschel & Schwager 2005); (19/120, …) of Allen & Tildesley is selectable for conservative forces.
#include "slmsim/dem/particles.hpp"

namespace slmsim::dem {

struct GearCoefficients {
  double c0 = 19.0 / 90.0, c1 = 0.75, c2 = 1.0, c3 = 0.5, c4 = 1.0 / 12.0;
  static GearCoefficients velocity_dependent() { return {}; }
  static GearCoefficients conservative() { return {19.0 / 120.0, 0.75, 1.0, 0.5, 1.0 / 12.0}; }
};

/// Taylor predictor for a single 5-value state (used by the particle loop and by tests).
inline void gear_predict(Vec3& x, Vec3& v, Vec3& a, Vec3& b, const Vec3& c, double dt) {
  const double h2 = dt * dt / 2.0, h3 = h2 * dt / 3.0, h4 = h3 * dt / 4.0;
  x += dt * v + h2 * a + h3 * b + h4 * c;
  v += dt * a + h2 * b + h3 * c;
  a += dt * b + h2 * c;
  b += dt * c;
}

inline void gear_correct(Vec3& x, Vec3& v, Vec3& a, Vec3& b, Vec3& c, const Vec3& a_new, double dt,
                         const GearCoefficients& k) {
  const Vec3 da = a_new - a;
  const double h2 = dt * dt / 2.0;
  x += (k.c0 * h2) * da;
  v += (k.c1 * dt / 2.0) * da;
  a += k.c2 * da;
  b += (3.0 * k.c3 / dt) * da;
  c += (12.0 * k.c4 / (dt * dt)) * da;
}

/// Predicts all free particles (translation and rotation). OpenMP-parallel.
void predict(Particles& p, double dt);
/// Corrects all free particles from p.force/p.torque. OpenMP-parallel.
void correct(Particles& p, double dt, const GearCoefficients& k);

}  // namespace slmsim::dem

namespace slmsim::dem {

/// Flat, vectorisable forms over `n` doubles (3 per particle): the same arithmetic as
/// gear_predict/gear_correct component by component. Used by System::step inside its
/// parallel region (orphaned worksharing: call from every thread, or serially). wait = false
/// skips the barrier at the end of the loop (for a following loop over other arrays).
void predict_flat(double* x, double* v, double* a, double* b, const double* c, std::size_t n, double dt,
                  bool wait = true);
/// a_new[d] = force[d] * inverse_mass3[d].
void correct_flat(double* x, double* v, double* a, double* b, double* c, const double* force,
                  const double* inverse_mass3, std::size_t n, double dt, const GearCoefficients& k,
                  bool wait = true);

}  // namespace slmsim::dem
