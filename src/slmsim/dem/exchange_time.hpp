#pragma once
// Conductive exchange time of the particles of a bed (issue 14, docs/thermal_dem.md):
//
//   τ_i = C_i / Σ_j H_ij,   C_i = m_i c_app(Θ_i),   H_ij the contact conductance of the model's
//   law and contact-radius model (conduction.hpp) at the particles' present temperatures.
//
// τ_i is the e-folding time with which particle i relaxes towards the temperature of its
// neighbours: a particle warms noticeably by conduction only over times comparable with τ_i.
// On the settled real-stiffness thesis bed the thesis's law (A k/d) gives τ of order 100 s,
// so during a laser pass of a millisecond no heat reaches a particle the beam misses.
// Serial and in list order: deterministic for any thread count.
#include <cstddef>
#include <vector>

#include "slmsim/dem/particles.hpp"
#include "slmsim/dem/thermal.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/spatial/verlet_list.hpp"

namespace slmsim::dem {

struct ExchangeTimeStatistics {
  std::size_t particles = 0;  // free particles considered (wall particles are not counted)
  std::size_t isolated = 0;   // free particles without a touching pair (τ = ∞, not in mean/median)
  std::size_t contacts = 0;   // touching pairs (free–free and free–wall)
  double mean = 0.0;          // s, arithmetic mean of τ_i over the connected free particles
  double median = 0.0;        // s, median of the same (mean of the two middle values for an even count)
  double minimum = 0.0;       // s
  double contact_radius_median = 0.0;  // m, median contact radius a of the touching pairs
};

/// τ_i = C_i/ΣH_i of every particle (+inf without contacts), in particle order.
std::vector<double> conductive_exchange_times(const Particles& particles, const spatial::VerletList& list,
                                              const ThermalParameters& parameters,
                                              const std::vector<material::Material>& materials);

/// Statistics of conductive_exchange_times over the free particles, and the median contact radius.
ExchangeTimeStatistics exchange_time_statistics(const Particles& particles, const spatial::VerletList& list,
                                                const ThermalParameters& parameters,
                                                const std::vector<material::Material>& materials);

}  // namespace slmsim::dem
