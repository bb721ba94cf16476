#include "slmsim/dem/exchange_time.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "slmsim/core/error.hpp"
#include "slmsim/dem/conduction.hpp"

namespace slmsim::dem {

namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// ΣH_i of every particle, and the contact radius of every touching pair.
std::vector<double> conductance_sums(const Particles& p, const spatial::VerletList& list,
                                     const ThermalParameters& par,
                                     const std::vector<material::Material>& mats,
                                     std::vector<double>* radii) {
  require(list.built_for(p.size()), "exchange times: the neighbour list was not built for these particles");
  std::vector<double> sum(p.size(), 0.0);
  const auto k_at = [&](std::size_t i, double t) {
    return mats.at(static_cast<std::size_t>(p.material[i])).conductivity(t);
  };
  const bool mean_t = par.contact_conductivity == ContactConductivity::mean_temperature;
  for (std::size_t k = 0; k < list.pair_count(); ++k) {
    const auto i = static_cast<std::size_t>(list.first()[k]), j = static_cast<std::size_t>(list.second()[k]);
    const double d = norm(p.position[i] - p.position[j]);
    const double g = conductance_geometry(par.law, par.contact_radius, p.radius[i], p.radius[j], d);
    if (g == 0.0) continue;
    const double ti = p.temperature[i], tj = p.temperature[j], tm = 0.5 * (ti + tj);
    const double h = g * combined_conductivity(par.law, k_at(i, mean_t ? tm : ti), k_at(j, mean_t ? tm : tj));
    sum[i] += h;
    sum[j] += h;
    if (radii)
      radii->push_back(std::sqrt(contact_radius_squared(par.contact_radius, p.radius[i], p.radius[j], d)));
  }
  return sum;
}

}  // namespace

std::vector<double> conductive_exchange_times(const Particles& p, const spatial::VerletList& list,
                                              const ThermalParameters& par,
                                              const std::vector<material::Material>& mats) {
  const std::vector<double> sum = conductance_sums(p, list, par, mats, nullptr);
  std::vector<double> tau(p.size(), std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!(sum[i] > 0.0)) continue;
    const auto& m = mats.at(static_cast<std::size_t>(p.material[i]));
    tau[i] = p.mass[i] * m.apparent_heat_capacity()(p.temperature[i]) / sum[i];
  }
  return tau;
}

ExchangeTimeStatistics exchange_time_statistics(const Particles& p, const spatial::VerletList& list,
                                                const ThermalParameters& par,
                                                const std::vector<material::Material>& mats) {
  std::vector<double> radii;
  const std::vector<double> sum = conductance_sums(p, list, par, mats, &radii);
  ExchangeTimeStatistics s;
  s.contacts = radii.size();
  s.contact_radius_median = median_of(radii);
  std::vector<double> tau;
  double total = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.wall[i]) continue;
    ++s.particles;
    if (!(sum[i] > 0.0)) {
      ++s.isolated;
      continue;
    }
    const auto& m = mats.at(static_cast<std::size_t>(p.material[i]));
    tau.push_back(p.mass[i] * m.apparent_heat_capacity()(p.temperature[i]) / sum[i]);
    total += tau.back();
  }
  if (!tau.empty()) {
    s.mean = total / static_cast<double>(tau.size());
    s.minimum = *std::min_element(tau.begin(), tau.end());
    s.median = median_of(std::move(tau));
  }
  return s;
}

}  // namespace slmsim::dem
