#include "slmsim/dem/particles.hpp"

#include <type_traits>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"

namespace slmsim::dem {

void Particles::reserve(std::size_t n) {
  for_each_field(*this, [n](auto& v) { v.reserve(n); });
}

void Particles::add(const Vec3& x, double r, double density, double youngs_modulus, double poisson_ratio,
                    std::int32_t material_index, bool fixed, double initial_temperature) {
  require(r > 0.0, "particle radius must be positive");
  require(!(fixed == false && free_count != size()), "free particles must be added before wall particles");
  const double m = density * 4.0 / 3.0 * constants::pi * r * r * r;
  position.push_back(x);
  for (auto* v : {&velocity, &acceleration, &jerk, &snap, &rotation, &angular_velocity, &angular_acceleration,
                  &angular_jerk, &angular_snap, &force, &torque})
    v->push_back(Vec3{});
  radius.push_back(r);
  mass.push_back(m);
  inverse_mass.push_back(fixed ? 0.0 : 1.0 / m);
  inverse_inertia.push_back(fixed ? 0.0 : 1.0 / (0.4 * m * r * r));
  compliance.push_back((1.0 - poisson_ratio * poisson_ratio) / youngs_modulus);
  id.push_back(static_cast<std::int32_t>(size() - 1));
  material.push_back(material_index);
  wall.push_back(fixed ? 1 : 0);
  temperature.push_back(initial_temperature);
  enthalpy.push_back(0.0);
  absorbed_energy.push_back(0.0);
  state.push_back(0);
  if (!fixed) ++free_count;
}

void Particles::erase_if(const std::vector<std::uint8_t>& remove) {
  std::size_t out = 0;
  std::size_t new_free = 0;
  const std::size_t n = size();
  for (std::size_t i = 0; i < n; ++i) {
    if (remove[i]) continue;
    if (i < free_count) ++new_free;
    if (out != i) for_each_field(*this, [out, i](auto& v) { v[out] = v[i]; });
    ++out;
  }
  for_each_field(*this, [out](auto& v) { v.resize(out); });
  free_count = new_free;
}

}  // namespace slmsim::dem

namespace slmsim::dem {

void Particles::serialize(BinaryWriter& w) const {
  for_each_field(*this, [&w](const auto& v) { w.put_vector(v); });
  w.put<std::uint64_t>(free_count);
}

Particles Particles::deserialize(BinaryReader& r) {
  Particles p;
  for_each_field(p, [&r](auto& v) { v = r.get_vector<typename std::decay_t<decltype(v)>::value_type>(); });
  p.free_count = r.get<std::uint64_t>();
  const std::size_t n = p.radius.size();
  bool ok = p.free_count <= n;
  for_each_field(p, [&ok, n](const auto& v) { ok = ok && v.size() == n; });
  require(ok, "checkpoint: inconsistent particle arrays");
  return p;
}

}  // namespace slmsim::dem
