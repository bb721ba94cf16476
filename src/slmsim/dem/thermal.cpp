#include "slmsim/dem/thermal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/core/fpu.hpp"

namespace slmsim::dem {

const char* conductance_law_name(ConductanceLaw law) {
  switch (law) {
    case ConductanceLaw::thesis: return "thesis";
    case ConductanceLaw::batchelor_obrien: return "batchelor_obrien";
    case ConductanceLaw::liggghts: return "liggghts";
  }
  return "unknown";
}

const char* contact_radius_model_name(ContactRadiusModel model) {
  switch (model) {
    case ContactRadiusModel::intersection: return "intersection";
    case ContactRadiusModel::hertz: return "hertz";
  }
  return "unknown";
}

const char* thermal_integrator_name(ThermalIntegrator integrator) {
  switch (integrator) {
    case ThermalIntegrator::trapezoidal: return "trapezoidal";
    case ThermalIntegrator::explicit_euler: return "explicit_euler";
  }
  return "unknown";
}

void ThermalParameters::validate() const {
  require(std::isfinite(tolerance) && tolerance > 0.0,
          "thermal: tolerance (K) of the trapezoidal iteration must be a positive number");
  require(max_iterations >= 1, "thermal: max_iterations must be at least 1");
  require(std::isfinite(stability_limit) && stability_limit > 0.0 && stability_limit <= 1.0,
          "thermal: stability_limit must lie in (0, 1]");
  require(std::isfinite(neighbour_skin) && neighbour_skin >= 0.0, "thermal: neighbour_skin must not be negative");
  require(std::isfinite(surface.convection_coefficient) && surface.convection_coefficient >= 0.0,
          "thermal: surface convection_coefficient must not be negative");
  require(std::isfinite(surface.emissivity) && surface.emissivity >= 0.0 && surface.emissivity <= 1.0,
          "thermal: surface emissivity must lie in [0, 1]");
  require(std::isfinite(surface.ambient_temperature) && surface.ambient_temperature >= 0.0,
          "thermal: surface ambient_temperature must be a non-negative temperature in K");
}

ThermalModel::ThermalModel(ThermalParameters parameters, std::vector<material::Material> materials)
    : parameters_(parameters), materials_(std::move(materials)) {
  parameters_.validate();
  require(!materials_.empty(), "thermal: at least one material is needed");
  for (const auto& m : materials_) {
    require(m.density(m.reference_temperature) > 0.0, "thermal: material '" + m.name + "' needs a positive density");
    vaporised_enthalpy_.push_back(m.vaporised_enthalpy());
  }
}

void ThermalModel::check_particles(const Particles& p) const {
  const std::size_t n = p.size();
  require(p.temperature.size() == n && p.enthalpy.size() == n && p.state.size() == n && p.material.size() == n &&
              p.mass.size() == n,
          "thermal: particle fields have inconsistent sizes");
  for (std::size_t i = 0; i < n; ++i) {
    if (p.material[i] < 0 || static_cast<std::size_t>(p.material[i]) >= materials_.size()) {
      std::ostringstream s;
      s << "thermal: particle " << i << " has material index " << p.material[i] << ", but only "
        << materials_.size() << " material(s) were given";
      throw Error(s.str());
    }
    require(p.mass[i] > 0.0, "thermal: particle masses must be positive");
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
  ledger_.initial_stored = stored;
  ledger_.stored = stored;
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

namespace {

// Flux pass: every contact pair k writes H_k and the heat flow into its first particle,
// H_k (Θ_j − Θ_i), into its own slot. Orphaned worksharing (called inside a parallel region).
template <bool Thesis, bool MeanTemperature>
void flux_pass(std::size_t pairs, const std::int32_t* first, const std::int32_t* second, const double* geometry,
               const double* temperature, const double* conductivity, const std::int32_t* material_of,
               const material::Material* materials, double* flux, double* conductance) {
#pragma omp for schedule(static)
  for (std::size_t k = 0; k < pairs; ++k) {
    const double g = geometry[k];
    if (g == 0.0) {
      flux[k] = 0.0;
      conductance[k] = 0.0;
      continue;
    }
    const auto i = static_cast<std::size_t>(first[k]), j = static_cast<std::size_t>(second[k]);
    double ki, kj;
    if constexpr (MeanTemperature) {
      const double mean = 0.5 * (temperature[i] + temperature[j]);
      ki = materials[material_of[i]].conductivity(mean);
      kj = material_of[j] == material_of[i] ? ki : materials[material_of[j]].conductivity(mean);
    } else {
      ki = conductivity[i];
      kj = conductivity[j];
    }
    double kappa;
    if constexpr (Thesis) {
      kappa = 0.5 * (ki + kj);  // eq. 38, K_ij: arithmetic mean
    } else {
      const double s = ki + kj;
      kappa = s > 0.0 ? ki * kj / s : 0.0;  // series constriction resistances
    }
    const double h = g * kappa;
    conductance[k] = h;
    flux[k] = h * (temperature[j] - temperature[i]);
  }
}

void dispatch_flux_pass(const ThermalParameters& prm, std::size_t pairs, const std::int32_t* first,
                        const std::int32_t* second, const double* geometry, const double* temperature,
                        const double* conductivity, const std::int32_t* material_of,
                        const material::Material* materials, double* flux, double* conductance) {
  const bool thesis = prm.law == ConductanceLaw::thesis;
  const bool mean = prm.contact_conductivity == ContactConductivity::mean_temperature;
  if (thesis && mean)
    flux_pass<true, true>(pairs, first, second, geometry, temperature, conductivity, material_of, materials, flux,
                          conductance);
  else if (thesis)
    flux_pass<true, false>(pairs, first, second, geometry, temperature, conductivity, material_of, materials, flux,
                           conductance);
  else if (mean)
    flux_pass<false, true>(pairs, first, second, geometry, temperature, conductivity, material_of, materials, flux,
                           conductance);
  else
    flux_pass<false, false>(pairs, first, second, geometry, temperature, conductivity, material_of, materials, flux,
                            conductance);
}

// Surface loss L (W, positive = lost) and its derivative dL/dΘ of one exposed particle.
inline double surface_loss(const SurfaceLossParameters& s, double radius, double t) {
  const double area = constants::pi * radius * radius;
  const double te = s.ambient_temperature;
  return area * (s.convection_coefficient * (t - te) +
                 s.emissivity * constants::stefan_boltzmann * (t * t * t * t - te * te * te * te));
}
inline double surface_loss_derivative(const SurfaceLossParameters& s, double radius, double t) {
  const double area = constants::pi * radius * radius;
  return area * (s.convection_coefficient + 4.0 * s.emissivity * constants::stefan_boltzmann * t * t * t);
}

void check_list(const Particles& p, const spatial::VerletList& list) {
  require(list.incident_offset().size() == p.size() + 1,
          "thermal: the neighbour list was built for another particle count; rebuild it after removing particles");
}

}  // namespace

ThermalStepReport ThermalModel::step(Particles& particles, std::span<const double> power, double dt,
                                     std::span<const std::uint8_t> exposed) {
  if (own_list_.needs_rebuild(particles.position))
    own_list_.build(particles.position, particles.radius, particles.free_count, parameters_.neighbour_skin);
  return step(particles, own_list_, power, dt, exposed);
}

ThermalStepReport ThermalModel::step(Particles& p, const spatial::VerletList& list, std::span<const double> power,
                                     double dt, std::span<const std::uint8_t> exposed) {
  const std::size_t n = p.size();
  require(std::isfinite(dt) && dt > 0.0, "thermal: the time step must be a positive number");
  require(power.size() == n, "thermal: the heat sources need one power value (W) per particle");
  for (std::size_t i = 0; i < n; ++i)
    if (!(std::isfinite(power[i]) && power[i] >= 0.0)) {
      std::ostringstream s;
      s << "thermal: heat source of particle " << i << " is " << power[i]
        << " W; sources must be finite and non-negative (losses are the surface-loss terms)";
      throw Error(s.str());
    }
  check_particles(p);
  check_list(p, list);
  exposure(p, exposed, exposed_);

  const std::size_t pairs = list.pair_count();
  geometry_.resize(pairs);
  flux_.resize(pairs);
  conductance_.resize(pairs);
  for (auto* v : {&h_new_, &t_old_, &t_new_, &k_, &q_old_, &q_new_, &l_old_, &l_new_, &stability_}) v->resize(n);
  std::vector<double>& q_old = q_old_;  // conduction into i at Θ_n (W)
  std::vector<double>& q_new = q_new_;  // conduction into i at the latest iterate
  std::vector<double>& l_old = l_old_;  // surface loss at Θ_n (W)
  std::vector<double>& l_new = l_new_;
  std::vector<double>& stability = stability_;

  const ThermalParameters& prm = parameters_;
  const material::Material* mats = materials_.data();
  const std::int32_t* first = list.first().data();
  const std::int32_t* second = list.second().data();
  const std::int32_t* offset = list.incident_offset().data();
  const std::int32_t* incident = list.incident().data();
  const std::int32_t* material_of = p.material.data();
  const bool trapezoidal = prm.integrator == ThermalIntegrator::trapezoidal;
  const bool losses = prm.surface.enabled;
  const bool particle_k = prm.contact_conductivity == ContactConductivity::particle_temperatures;

  double max_stability = 0.0;
  double change = 0.0;
  bool unstable = false, converged = !trapezoidal;
  int iterations = 0;
  std::size_t contacts = 0;

  // Gathers the conduction slots of particle i in the incident order (fixed, thread-independent).
  const auto gather = [&](std::size_t i, double& heat, double& conductance_sum) {
    double q = 0.0, hs = 0.0;
    for (std::int32_t e = offset[i]; e < offset[i + 1]; ++e) {
      const std::int32_t entry = incident[e];
      const std::size_t k = static_cast<std::size_t>(entry >> 1);
      q += (entry & 1) == 0 ? flux_[k] : -flux_[k];
      hs += conductance_[k];
    }
    heat = q;
    conductance_sum = hs;
  };
  const auto update_temperature = [&](std::size_t i, double h) {
    const auto& m = mats[material_of[i]];
    const double t = m.temperature_from_enthalpy(h);
    t_new_[i] = t;
    if (particle_k) k_[i] = m.conductivity(t);
  };

#pragma omp parallel
  {
    flush_subnormals_to_zero();
    // 1. Contact geometry (eq. 39–40), once per step: positions are fixed during the step.
#pragma omp for schedule(static) reduction(+ : contacts)
    for (std::size_t k = 0; k < pairs; ++k) {
      const auto i = static_cast<std::size_t>(first[k]), j = static_cast<std::size_t>(second[k]);
      const double d = norm(p.position[i] - p.position[j]);
      geometry_[k] = conductance_geometry(prm.law, prm.contact_radius, p.radius[i], p.radius[j], d);
      if (geometry_[k] > 0.0) ++contacts;
    }
    // 2. Θ_n and k(Θ_n) from the enthalpy.
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const auto& m = mats[material_of[i]];
      const double t = m.temperature_from_enthalpy(p.enthalpy[i]);
      t_old_[i] = t;
      if (particle_k) k_[i] = m.conductivity(t);
    }
    // 3. Fluxes at Θ_n, gathered; stability number Δt (ΣH + L')/C.
    dispatch_flux_pass(prm, pairs, first, second, geometry_.data(), t_old_.data(), k_.data(), material_of, mats,
                       flux_.data(), conductance_.data());
#pragma omp for schedule(static) reduction(max : max_stability)
    for (std::size_t i = 0; i < n; ++i) {
      double q, hs;
      gather(i, q, hs);
      const double t = t_old_[i];
      double l = 0.0;
      if (losses && exposed_[i]) {
        l = surface_loss(prm.surface, p.radius[i], t);
        hs += surface_loss_derivative(prm.surface, p.radius[i], t);
      }
      const double capacity = p.mass[i] * mats[material_of[i]].apparent_heat_capacity()(t);
      stability[i] = capacity > 0.0 ? dt * hs / capacity : std::numeric_limits<double>::infinity();
      max_stability = std::max(max_stability, stability[i]);
      q_old[i] = q;
      l_old[i] = l;
    }
#pragma omp single
    unstable = prm.check_stability && !(max_stability < prm.stability_limit);
    // 4. Explicit Euler (the result for explicit_euler, the start H^0 of the trapezoidal iteration).
    if (!unstable) {
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        const double h = p.enthalpy[i] + dt / p.mass[i] * (q_old[i] - l_old[i] + power[i]);
        h_new_[i] = h;
        update_temperature(i, h);
        q_new[i] = q_old[i];
        l_new[i] = l_old[i];
      }
      // 5. Trapezoidal fixed-point iteration (eq. 41, without the misprinted extra Δt).
      while (!converged) {
        dispatch_flux_pass(prm, pairs, first, second, geometry_.data(), t_new_.data(), k_.data(), material_of,
                           mats, flux_.data(), conductance_.data());
#pragma omp single
        change = 0.0;
#pragma omp for schedule(static) reduction(max : change)
        for (std::size_t i = 0; i < n; ++i) {
          double q, hs;
          gather(i, q, hs);
          const double l = losses && exposed_[i] ? surface_loss(prm.surface, p.radius[i], t_new_[i]) : 0.0;
          const double h =
              p.enthalpy[i] + 0.5 * dt / p.mass[i] * ((q_old[i] - l_old[i]) + (q - l)) + dt / p.mass[i] * power[i];
          const double t_previous = t_new_[i];
          h_new_[i] = h;
          q_new[i] = q;
          l_new[i] = l;
          update_temperature(i, h);
          change = std::max(change, std::abs(t_new_[i] - t_previous));
        }
#pragma omp single
        {
          ++iterations;
          if (change <= prm.tolerance || iterations >= prm.max_iterations) converged = true;
        }
      }
    }
  }

  if (unstable) {
    const auto it = std::max_element(stability.begin(), stability.end());
    const std::size_t i = static_cast<std::size_t>(it - stability.begin());
    std::ostringstream s;
    s << "thermal: time step " << dt << " s is too large for heat conduction: particle " << i << " (id "
      << (i < p.id.size() ? p.id[i] : -1) << ", Θ = " << t_old_[i] << " K) has Δt·ΣH/C = " << *it
      << " ≥ " << prm.stability_limit << "; use Δt < " << dt * prm.stability_limit / *it
      << " s (the explicit step and the trapezoidal fixed-point iteration need Δt < min C/ΣH)";
    throw Error(s.str(), ErrorKind::physics);
  }
  if (trapezoidal && change > prm.tolerance) {
    std::ostringstream s;
    s << "thermal: the trapezoidal iteration did not converge in " << prm.max_iterations
      << " passes (last max |ΔΘ| = " << change << " K > tolerance " << prm.tolerance
      << " K); reduce the time step or raise max_iterations";
    throw Error(s.str(), ErrorKind::physics);
  }

  // 6. Commit and book the ledger (serial sums in particle order: thread-count independent).
  ThermalStepReport report;
  report.iterations = iterations;
  report.last_change = change;
  report.stability_number = max_stability;
  report.contacts = contacts;
  double absorbed = 0.0, conducted = 0.0, lost = 0.0, stored = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& m = materials_[static_cast<std::size_t>(material_of[i])];
    p.enthalpy[i] = h_new_[i];
    p.temperature[i] = t_new_[i];
    const material::Phase phase = m.phase_from_enthalpy(h_new_[i]);
    p.state[i] = static_cast<std::uint8_t>(phase);
    if (phase == material::Phase::vapour) ++report.vaporised;
    const double e = power[i] * dt;
    if (prm.accumulate_absorbed_energy) p.absorbed_energy[i] += e;
    absorbed += e;
    if (trapezoidal) {
      conducted += 0.5 * dt * (q_old[i] + q_new[i]);
      lost += 0.5 * dt * (l_old[i] + l_new[i]);
    } else {
      conducted += dt * q_old[i];
      lost += dt * l_old[i];
    }
    stored += p.mass[i] * h_new_[i];
  }
  ledger_.absorbed += absorbed;
  ledger_.conducted += conducted;
  ledger_.surface_loss += lost;
  ledger_.stored = stored;
  return report;
}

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
  const auto k_at = [&](std::size_t i, double t) {
    return materials_[static_cast<std::size_t>(p.material[i])].conductivity(t);
  };
  for (std::size_t k = 0; k < list.pair_count(); ++k) {
    const auto i = static_cast<std::size_t>(list.first()[k]), j = static_cast<std::size_t>(list.second()[k]);
    const double g = conductance_geometry(parameters_.law, parameters_.contact_radius, p.radius[i], p.radius[j],
                                          norm(p.position[i] - p.position[j]));
    if (g == 0.0) continue;
    const double ti = p.temperature[i], tj = p.temperature[j];
    const double tm = 0.5 * (ti + tj);
    const bool mean = parameters_.contact_conductivity == ContactConductivity::mean_temperature;
    const double h = g * combined_conductivity(parameters_.law, k_at(i, mean ? tm : ti), k_at(j, mean ? tm : tj));
    sum[i] += h;
    sum[j] += h;
  }
  StabilityEstimate est;
  est.critical_time_step = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    double hs = sum[i];
    if (parameters_.surface.enabled && flags[i])
      hs += surface_loss_derivative(parameters_.surface, p.radius[i], p.temperature[i]);
    if (hs <= 0.0) continue;
    const double c = p.mass[i] * materials_[static_cast<std::size_t>(p.material[i])].apparent_heat_capacity()(p.temperature[i]);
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

PhaseCounts ThermalModel::phase_counts(const Particles& p) const {
  PhaseCounts c;
  for (std::uint8_t s : p.state) switch (static_cast<material::Phase>(s)) {
      case material::Phase::solid: ++c.solid; break;
      case material::Phase::melting: ++c.melting; break;
      case material::Phase::liquid: ++c.liquid; break;
      case material::Phase::evaporating: ++c.evaporating; break;
      case material::Phase::vapour: ++c.vapour; break;
    }
  return c;
}

std::vector<std::uint8_t> top_layer(const Particles& p) {
  const std::size_t n = p.size();
  std::vector<std::uint8_t> exposed(n, 1);
  if (n == 0) return exposed;
  double xlo = std::numeric_limits<double>::max(), ylo = xlo, xhi = -xlo, yhi = -xlo, rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    xlo = std::min(xlo, p.position[i].x);
    xhi = std::max(xhi, p.position[i].x);
    ylo = std::min(ylo, p.position[i].y);
    yhi = std::max(yhi, p.position[i].y);
    rmax = std::max(rmax, p.radius[i]);
  }
  double cell = std::max(rmax, 1e-300);
  auto dims = [&](double h, double lo, double hi) { return static_cast<long long>((hi - lo) / h) + 1; };
  while (dims(cell, xlo, xhi) * dims(cell, ylo, yhi) > static_cast<long long>(4 * n + 16)) cell *= 1.5;
  const long long nx = dims(cell, xlo, xhi), ny = dims(cell, ylo, yhi);
  std::vector<std::int32_t> start(static_cast<std::size_t>(nx * ny) + 1, 0), items(n), column(n);
  for (std::size_t i = 0; i < n; ++i) {
    const long long cx = std::min(nx - 1, static_cast<long long>((p.position[i].x - xlo) / cell));
    const long long cy = std::min(ny - 1, static_cast<long long>((p.position[i].y - ylo) / cell));
    column[i] = static_cast<std::int32_t>(cy * nx + cx);
    ++start[static_cast<std::size_t>(column[i]) + 1];
  }
  for (std::size_t c = 0; c + 1 < start.size(); ++c) start[c + 1] += start[c];
  {
    std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) items[static_cast<std::size_t>(fill[static_cast<std::size_t>(column[i])]++)] = static_cast<std::int32_t>(i);
  }
  // A sphere j blocks i if the vertical ray up from i's top point (x_i, y_i, z_i + r_i) meets it.
  // Columns of width ≥ r_max: a blocking sphere's centre lies within r_j ≤ r_max horizontally.
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 xi = p.position[i];
    const double top = xi.z + p.radius[i];
    const long long cx = column[i] % nx, cy = column[i] / nx;
    bool blocked = false;
    for (long long dy = -1; dy <= 1 && !blocked; ++dy)
      for (long long dx = -1; dx <= 1 && !blocked; ++dx) {
        const long long x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
        const auto c = static_cast<std::size_t>(y * nx + x);
        for (std::int32_t e = start[c]; e < start[c + 1]; ++e) {
          const auto j = static_cast<std::size_t>(items[static_cast<std::size_t>(e)]);
          if (j == i) continue;
          const double rx = p.position[j].x - xi.x, ry = p.position[j].y - xi.y;
          const double rho2 = rx * rx + ry * ry, rj2 = p.radius[j] * p.radius[j];
          if (rho2 >= rj2) continue;
          if (p.position[j].z + std::sqrt(rj2 - rho2) > top) {
            blocked = true;
            break;
          }
        }
      }
    exposed[i] = blocked ? 0 : 1;
  }
  return exposed;
}

void update_compliance_from_temperature(Particles& p, std::span<const material::Material> materials) {
  const std::size_t n = p.size();
  require(p.compliance.size() == n && p.temperature.size() == n && p.material.size() == n,
          "update_compliance_from_temperature: particle fields have inconsistent sizes");
  for (std::size_t i = 0; i < n; ++i)
    require(p.material[i] >= 0 && static_cast<std::size_t>(p.material[i]) < materials.size(),
            "update_compliance_from_temperature: a particle's material index is out of range");
  int bad = 0;
#pragma omp parallel for schedule(static) reduction(| : bad)
  for (std::size_t i = 0; i < n; ++i) {
    const auto& m = materials[static_cast<std::size_t>(p.material[i])];
    const double e = m.youngs_modulus(p.temperature[i]);
    if (!(e > 0.0)) {
      bad = 1;
      continue;
    }
    p.compliance[i] = (1.0 - m.poisson_ratio * m.poisson_ratio) / e;
  }
  require(bad == 0, "update_compliance_from_temperature: the Young's modulus table gives a non-positive value");
}

}  // namespace slmsim::dem
