#pragma once
// DEM particle store: structure of arrays with named fields (design.md "Named fields").
//
// Translation and rotation are integrated with the 5-value Gear predictor-corrector
// (thesis §3.1/§3.3). We store the *unscaled* derivatives (x, v, a, x''', x'''') and
// (φ, ω, ω', ω'', ω''') so that the state does not depend on Δt; the scaled Nordsieck
// form r_k = Δt^k/k!·x^(k) of docs/reference.md §3.1 is algebraically identical.
//
// Free particles come first, static wall particles (thesis §3.2: "walls are modeled
// with static particles") last: indices [0, free_count) are integrated.
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/vec3.hpp"

namespace slmsim::dem {

struct Particles {
  // Gear state, translation
  std::vector<Vec3> position, velocity, acceleration, jerk, snap;
  // Gear state, rotation (φ is the integrated rotation vector, meaningful for small angles only)
  std::vector<Vec3> rotation, angular_velocity, angular_acceleration, angular_jerk, angular_snap;
  // Per-particle properties
  std::vector<double> radius, mass, inverse_mass, inverse_inertia;
  std::vector<double> compliance;  // (1 − ν²)/E, so that 1/E* = compliance_i + compliance_j (eq. 21)
  std::vector<std::int32_t> id, material;
  std::vector<std::uint8_t> wall;  // 1 for static wall particles
  // Thermal fields (used by the thermal DEM; kept here so output and checkpoints see them)
  std::vector<double> temperature, enthalpy, absorbed_energy;
  std::vector<std::uint8_t> state;  // material::Phase
  // Force accumulators of the last evaluation
  std::vector<Vec3> force, torque;

  std::size_t size() const { return radius.size(); }
  std::size_t free_count = 0;

  /// Appends a particle; `fixed` particles must be added after all free ones.
  void add(const Vec3& x, double r, double density, double youngs_modulus, double poisson_ratio,
           std::int32_t material_index, bool fixed, double initial_temperature = 300.0);
  void reserve(std::size_t n);
  /// Every field, bit for bit (checkpoints).
  void serialize(BinaryWriter& w) const;
  static Particles deserialize(BinaryReader& r);
  /// Removes the particles flagged in `remove` (keeps order); used for vaporised particles.
  void erase_if(const std::vector<std::uint8_t>& remove);

  /// Calls f(v) on every per-particle field vector v of p (a Particles, const or not), in the
  /// checkpoint's order: the Vec3 fields, the doubles, id, material, wall, state. The one list of
  /// the fields: reserve, erase_if and the checkpoint go through it.
  template <class Self, class F>
  static void for_each_field(Self& p, F&& f) {
    for (auto* v :
         {&p.position, &p.velocity, &p.acceleration, &p.jerk, &p.snap, &p.rotation, &p.angular_velocity,
          &p.angular_acceleration, &p.angular_jerk, &p.angular_snap, &p.force, &p.torque})
      f(*v);
    for (auto* v : {&p.radius, &p.mass, &p.inverse_mass, &p.inverse_inertia, &p.compliance, &p.temperature,
                    &p.enthalpy, &p.absorbed_energy})
      f(*v);
    f(p.id);
    f(p.material);
    f(p.wall);
    f(p.state);
  }
};

}  // namespace slmsim::dem
