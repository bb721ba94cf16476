#include "slmsim/dem/thermal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/dem/thermal_detail.hpp"

namespace slmsim::dem {

ThermalModel::ThermalModel(const ThermalParameters& parameters, std::vector<material::Material> materials)
    : parameters_(parameters), materials_(std::move(materials)) {
  parameters_.validate();
  require(!materials_.empty(), "thermal: at least one material is needed");
  for (const auto& m : materials_) {
    require(m.density(m.reference_temperature) > 0.0,
            "thermal: material '" + m.name + "' needs a positive density");
    vaporised_enthalpy_.push_back(m.vaporised_enthalpy());
    phases_.push_back(PhaseThresholds::of(m));
  }
}

void ThermalModel::check_particles(const Particles& p) const {
  const std::size_t n = p.size();
  require(p.temperature.size() == n && p.enthalpy.size() == n && p.state.size() == n &&
              p.material.size() == n && p.mass.size() == n,
          "thermal: particle fields have inconsistent sizes");
  for (std::size_t i = 0; i < n; ++i) {
    if (p.material[i] < 0 || static_cast<std::size_t>(p.material[i]) >= materials_.size()) {
      std::ostringstream s;
      s << "thermal: particle " << i << " has material index " << p.material[i] << ", but only "
        << materials_.size() << " material(s) were given";
      throw Error(s.str());
    }
    if (!(p.mass[i] > 0.0)) throw Error("thermal: particle masses must be positive");
  }
}

void ThermalModel::initialise(Particles& p) {
  check_particles(p);
  const std::size_t n = p.size();
  double stored = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    require(std::isfinite(p.temperature[i]) && p.temperature[i] > 0.0,
            "thermal: initial temperatures must be positive (K)");
    const auto& m = materials_[static_cast<std::size_t>(p.material[i])];
    p.enthalpy[i] = m.enthalpy(p.temperature[i]);
    p.state[i] = static_cast<std::uint8_t>(m.phase_from_enthalpy(p.enthalpy[i]));
    stored += p.mass[i] * p.enthalpy[i];
  }
  ledger_ = ThermalLedger{};
  plate_energy_.assign(parameters_.plates.size(), 0.0);
  plate_power_.assign(parameters_.plates.size(), 0.0);
  start_substrate(p);
  ledger_.initial_stored = stored;
  ledger_.stored = stored;
}

void ThermalModel::start_substrate(const Particles& p) {
  substrate_.reset();
  for (std::size_t k = 0; k < parameters_.plates.size(); ++k) {
    const ThermalPlate& pl = parameters_.plates[k];
    if (!pl.conducting) continue;
    SubstrateParameters s = parameters_.substrate;
    if (s.x0 == s.x1 || s.y0 == s.y1) {  // the bed's extent in the plane
      s.x0 = s.y0 = std::numeric_limits<double>::infinity();
      s.x1 = s.y1 = -s.x0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        s.x0 = std::min(s.x0, p.position[i].x - p.radius[i]);
        s.x1 = std::max(s.x1, p.position[i].x + p.radius[i]);
        s.y0 = std::min(s.y0, p.position[i].y - p.radius[i]);
        s.y1 = std::max(s.y1, p.position[i].y + p.radius[i]);
      }
      require(p.size() > 0,
              "thermal: a conducting substrate without an extent needs particles to take it from");
    }
    s.top = pl.height;
    s.initial_temperature = pl.temperature;
    s.bottom_temperature = pl.temperature;
    substrate_.emplace(s);
    substrate_plate_ = k;
  }
}

void ThermalModel::serialize_substrate(BinaryWriter& w) const {
  if (substrate_) substrate_->serialize(w);
}

void ThermalModel::restore_substrate(BinaryReader& r) {
  if (substrate_) substrate_->restore(r);
}

void ThermalModel::exposure(const Particles& p, std::span<const std::uint8_t> exposed,
                            std::vector<std::uint8_t>& out) const {
  const std::size_t n = p.size();
  if (!parameters_.surface.enabled) {
    out.assign(n, 0);
    return;
  }
  if (exposed.empty()) {
    out = top_layer(p);
    return;
  }
  require(exposed.size() == n, "thermal: the exposed-particle flags need one entry per particle");
  out.assign(exposed.begin(), exposed.end());
}

using namespace thermal_detail;

std::vector<std::uint8_t> ThermalModel::vaporised_mask(const Particles& p) const {
  check_particles(p);
  std::vector<std::uint8_t> mask(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i)
    mask[i] = p.enthalpy[i] >= vaporised_enthalpy_[static_cast<std::size_t>(p.material[i])] ? 1 : 0;
  return mask;
}

RemovalReport ThermalModel::remove_vaporised(Particles& p) {
  const std::vector<std::uint8_t> mask = vaporised_mask(p);
  RemovalReport r;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (mask[i]) {
      ++r.count;
      r.energy += p.mass[i] * p.enthalpy[i];
    }
  if (r.count == 0) return r;
  p.erase_if(mask);
  double stored = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) stored += p.mass[i] * p.enthalpy[i];
  ledger_.carried_away += r.energy;
  ledger_.stored = stored;
  return r;
}

StabilityEstimate ThermalModel::stable_time_step(const Particles& p, const spatial::VerletList& list,
                                                 std::span<const std::uint8_t> exposed) const {
  check_particles(p);
  check_list(p, list);
  std::vector<std::uint8_t> flags;
  exposure(p, exposed, flags);
  const std::size_t n = p.size();
  std::vector<double> sum(n, 0.0);
  const GasProperties gas = GasProperties::of(parameters_.gas.gas);
  const auto k_at = [&](std::size_t i, double t) {
    return materials_[static_cast<std::size_t>(p.material[i])].conductivity(t);
  };
  for (std::size_t k = 0; k < list.pair_count(); ++k) {
    const auto i = static_cast<std::size_t>(list.first()[k]), j = static_cast<std::size_t>(list.second()[k]);
    const double d = norm(p.position[i] - p.position[j]);
    const double g =
        conductance_geometry(parameters_.law, parameters_.contact_radius, p.radius[i], p.radius[j], d);
    const double ti = p.temperature[i], tj = p.temperature[j];
    const double hg = parameters_.gas.enabled
                          ? pair_gas_conductance(parameters_.gas, gas, p.radius[i], p.radius[j], d, ti, tj)
                          : 0.0;
    if (g == 0.0 && hg == 0.0) continue;
    const double tm = 0.5 * (ti + tj);
    const bool mean = parameters_.contact_conductivity == ContactConductivity::mean_temperature;
    const double h =
        g * combined_conductivity(parameters_.law, k_at(i, mean ? tm : ti), k_at(j, mean ? tm : tj)) + hg;
    sum[i] += h;
    sum[j] += h;
  }
  for (const auto& pl : parameters_.plates)
    for (std::size_t i = 0; i < n; ++i)
      sum[i] += plate_conductance(parameters_, gas, pl, p.position[i], p.radius[i], p.temperature[i],
                                  k_at(i, p.temperature[i]), pl.temperature);
  StabilityEstimate est;
  est.critical_time_step = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    double hs = sum[i];
    if (parameters_.surface.enabled && flags[i])
      hs += surface_loss_derivative(parameters_.surface, p.radius[i], p.temperature[i]);
    if (hs <= 0.0) continue;
    const double c = p.mass[i] * materials_[static_cast<std::size_t>(p.material[i])].apparent_heat_capacity()(
                                     p.temperature[i]);
    const double t = c / hs;
    if (t < est.critical_time_step) {
      est.critical_time_step = t;
      est.limiting_particle = i;
    }
  }
  return est;
}

void ThermalModel::check_time_step(const Particles& p, const spatial::VerletList& list, double dt,
                                   std::span<const std::uint8_t> exposed) const {
  require(std::isfinite(dt) && dt > 0.0, "thermal: the time step must be a positive number");
  const StabilityEstimate est = stable_time_step(p, list, exposed);
  if (dt > parameters_.stability_limit * est.critical_time_step) {
    std::ostringstream s;
    s << "thermal: time step " << dt << " s exceeds the stable step " << parameters_.stability_limit << " × "
      << est.critical_time_step << " s = min C/ΣH, limited by particle " << est.limiting_particle;
    throw Error(s.str(), ErrorKind::physics);
  }
}

}  // namespace slmsim::dem