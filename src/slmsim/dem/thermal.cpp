#include "slmsim/dem/thermal.hpp"

#include <omp.h>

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
    case ConductanceLaw::thesis:
      return "thesis";
    case ConductanceLaw::batchelor_obrien:
      return "batchelor_obrien";
    case ConductanceLaw::liggghts:
      return "liggghts";
  }
  return "unknown";
}

const char* contact_radius_model_name(ContactRadiusModel model) {
  switch (model) {
    case ContactRadiusModel::intersection:
      return "intersection";
    case ContactRadiusModel::hertz:
      return "hertz";
  }
  return "unknown";
}

const char* thermal_integrator_name(ThermalIntegrator integrator) {
  switch (integrator) {
    case ThermalIntegrator::trapezoidal:
      return "trapezoidal";
    case ThermalIntegrator::explicit_euler:
      return "explicit_euler";
  }
  return "unknown";
}

void ThermalParameters::validate() const {
  require(std::isfinite(tolerance) && tolerance > 0.0,
          "thermal: tolerance (K) of the trapezoidal iteration must be a positive number");
  require(max_iterations >= 1, "thermal: max_iterations must be at least 1");
  require(std::isfinite(stability_limit) && stability_limit > 0.0 && stability_limit <= 1.0,
          "thermal: stability_limit must lie in (0, 1]");
  require(std::isfinite(neighbour_skin) && neighbour_skin >= 0.0,
          "thermal: neighbour_skin must not be negative");
  require(std::isfinite(surface.convection_coefficient) && surface.convection_coefficient >= 0.0,
          "thermal: surface convection_coefficient must not be negative");
  require(std::isfinite(surface.emissivity) && surface.emissivity >= 0.0 && surface.emissivity <= 1.0,
          "thermal: surface emissivity must lie in [0, 1]");
  require(std::isfinite(surface.ambient_temperature) && surface.ambient_temperature >= 0.0,
          "thermal: surface ambient_temperature must be a non-negative temperature in K");
}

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
          "thermal: the neighbour list was built for another particle count; rebuild it after removing "
          "particles");
}

// Below this many particles a step runs on one thread: the work per pass is then smaller than
// the cost of the barriers. Either way the arithmetic is the same (thread-count independent).
constexpr std::size_t parallel_threshold = 512;
constexpr std::size_t slot_stride = 8;  // doubles per thread slot (one cache line)

struct StepContext {
  std::size_t n = 0, pairs = 0;
  const std::int32_t *first, *second, *offset, *incident, *material_of;
  const material::Material* mats;
  const PhaseThresholds* phases;
  const Vec3* position;
  const double *radius, *mass, *power;
  const std::uint8_t* exposed;
  double *enthalpy, *temperature, *absorbed;
  std::uint8_t* state;
  const ThermalParameters* prm;
  double dt;
  // scratch, per pair and per particle
  double *geometry, *t_a, *t_b, *k_a, *k_b, *h_new, *q_old, *q_new, *l_old, *l_new, *stability;
  double *stability_slots, *change_slots;  // per thread, change_slots has two parities
  // results
  std::size_t contacts = 0, vaporised = 0;
  int iterations = 0;
  double change = 0.0, max_stability = 0.0;
  bool unstable = false, failed = false;
};

// Conduction into particle i, Σ_j H_ij (Θ_j − Θ_i), and Σ_j H_ij, gathered over the incident
// pairs of the Verlet list in their fixed order. Each pair is evaluated from both sides with
// operands that commute exactly (½(k_i + k_j), k_i k_j/(k_i + k_j), Θ_j − Θ_i = −(Θ_i − Θ_j)),
// so Q_ij = −Q_ji bit for bit.
template <bool Thesis, bool MeanTemperature>
inline double conduction_into(const StepContext& c, std::size_t i, const double* t, const double* k,
                              double& conductance_sum) {
  double q = 0.0, hs = 0.0;
  const double ti = t[i];
  for (std::int32_t e = c.offset[i]; e < c.offset[i + 1]; ++e) {
    const std::int32_t entry = c.incident[e];
    const auto pair = static_cast<std::size_t>(entry >> 1);
    const double g = c.geometry[pair];
    if (g == 0.0) continue;  // within the skin, not touching
    const auto j = static_cast<std::size_t>((entry & 1) == 0 ? c.second[pair] : c.first[pair]);
    double ki, kj;
    if constexpr (MeanTemperature) {
      const double mean = 0.5 * (ti + t[j]);
      ki = c.mats[c.material_of[i]].conductivity(mean);
      kj = c.material_of[j] == c.material_of[i] ? ki : c.mats[c.material_of[j]].conductivity(mean);
    } else {
      ki = k[i];
      kj = k[j];
    }
    double kappa;
    if constexpr (Thesis) {
      kappa = 0.5 * (ki + kj);  // eq. 38: K_ij, arithmetic mean
    } else {
      const double sum = ki + kj;
      kappa = sum > 0.0 ? ki * kj / sum : 0.0;  // series constriction resistances
    }
    const double h = g * kappa;
    hs += h;
    q += h * (t[j] - ti);
  }
  conductance_sum = hs;
  return q;
}

inline double max_over_threads(const double* slots, int threads) {
  double m = 0.0;
  for (int t = 0; t < threads; ++t) m = std::max(m, slots[static_cast<std::size_t>(t) * slot_stride]);
  return m;
}

template <bool Thesis, bool MeanTemperature>
void run_step(StepContext& c) {
  const ThermalParameters& prm = *c.prm;
  const std::size_t n = c.n, pairs = c.pairs;
  const double dt = c.dt;
  const bool trapezoidal = prm.integrator == ThermalIntegrator::trapezoidal;
  const bool losses = prm.surface.enabled;
  const bool particle_k = !MeanTemperature;
  std::size_t contacts = 0, vaporised = 0;
  int iterations = 0;
  double change = 0.0, max_stability = 0.0;
  bool unstable = false, failed = false;

#pragma omp parallel if (n >= parallel_threshold)
  {
    flush_subnormals_to_zero();
    const int threads = omp_get_num_threads();
    const std::size_t slot = static_cast<std::size_t>(omp_get_thread_num()) * slot_stride;
    // 1. Contact geometry (eq. 39–40), once per step: positions are fixed during a step.
#pragma omp for schedule(static) reduction(+ : contacts) nowait
    for (std::size_t k = 0; k < pairs; ++k) {
      const auto i = static_cast<std::size_t>(c.first[k]), j = static_cast<std::size_t>(c.second[k]);
      const double d = norm(c.position[i] - c.position[j]);
      c.geometry[k] = conductance_geometry(prm.law, prm.contact_radius, c.radius[i], c.radius[j], d);
      if (c.geometry[k] > 0.0) ++contacts;
    }
    // 2. Θ_n = Θ(H_n) and k(Θ_n).
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const auto& m = c.mats[c.material_of[i]];
      const double t = m.temperature_from_enthalpy(c.enthalpy[i]);
      c.t_a[i] = t;
      if (particle_k) c.k_a[i] = m.conductivity(t);
    }
    // 3. Fluxes at Θ_n; stability number Δt (ΣH + L')/C; explicit Euler, which is the result
    //    of explicit_euler and the start H^0 of the trapezoidal iteration.
    double local_stability = 0.0;
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < n; ++i) {
      const auto& m = c.mats[c.material_of[i]];
      double hs;
      const double q = conduction_into<Thesis, MeanTemperature>(c, i, c.t_a, c.k_a, hs);
      const double t = c.t_a[i];
      double l = 0.0;
      if (losses && c.exposed[i]) {
        l = surface_loss(prm.surface, c.radius[i], t);
        hs += surface_loss_derivative(prm.surface, c.radius[i], t);
      }
      const double capacity = c.mass[i] * m.apparent_heat_capacity()(t);
      const double s = capacity > 0.0 ? dt * hs / capacity : std::numeric_limits<double>::infinity();
      c.stability[i] = s;
      local_stability = std::max(local_stability, s);
      c.q_old[i] = q;
      c.l_old[i] = l;
      c.q_new[i] = q;
      c.l_new[i] = l;
      const double h = c.enthalpy[i] + dt / c.mass[i] * (q - l + c.power[i]);
      c.h_new[i] = h;
      const double tn = m.temperature_from_enthalpy(h);
      c.t_b[i] = tn;
      if (particle_k) c.k_b[i] = m.conductivity(tn);
    }
    c.stability_slots[slot] = local_stability;
#pragma omp barrier
    const double stability_number = max_over_threads(c.stability_slots, threads);
    const bool stop = prm.check_stability && !(stability_number < prm.stability_limit);
    // 4. Trapezoidal fixed-point iteration (eq. 41 without the misprinted extra Δt), Jacobi
    //    style between two temperature buffers; one barrier per pass.
    double* t_cur = c.t_b;
    double* t_next = c.t_a;
    double* k_cur = c.k_b;
    double* k_next = c.k_a;
    int passes = 0;
    double last_change = 0.0;
    bool done = stop || !trapezoidal;
    while (!done) {
      double local_change = 0.0;
#pragma omp for schedule(static) nowait
      for (std::size_t i = 0; i < n; ++i) {
        const auto& m = c.mats[c.material_of[i]];
        double hs;
        const double q = conduction_into<Thesis, MeanTemperature>(c, i, t_cur, k_cur, hs);
        const double l = losses && c.exposed[i] ? surface_loss(prm.surface, c.radius[i], t_cur[i]) : 0.0;
        const double h = c.enthalpy[i] + 0.5 * dt / c.mass[i] * ((c.q_old[i] - c.l_old[i]) + (q - l)) +
                         dt / c.mass[i] * c.power[i];
        c.h_new[i] = h;
        c.q_new[i] = q;
        c.l_new[i] = l;
        const double t = m.temperature_from_enthalpy(h);
        t_next[i] = t;
        if (particle_k) k_next[i] = m.conductivity(t);
        local_change = std::max(local_change, std::abs(t - t_cur[i]));
      }
      double* slots = c.change_slots + static_cast<std::size_t>(passes % 2) * slot_stride * 256;
      slots[slot] = local_change;
#pragma omp barrier
      last_change = max_over_threads(slots, threads);
      ++passes;
      std::swap(t_cur, t_next);
      std::swap(k_cur, k_next);
      done = last_change <= prm.tolerance || passes >= prm.max_iterations;
    }
    const bool diverged = trapezoidal && !stop && last_change > prm.tolerance;
    // 5. Commit (only when the step is valid, so an Error leaves the particles unchanged).
    if (!stop && !diverged) {
#pragma omp for schedule(static) reduction(+ : vaporised)
      for (std::size_t i = 0; i < n; ++i) {
        const double h = c.h_new[i];
        c.enthalpy[i] = h;
        c.temperature[i] = t_cur[i];
        const material::Phase phase = c.phases[c.material_of[i]].phase(h);
        c.state[i] = static_cast<std::uint8_t>(phase);
        if (phase == material::Phase::vapour) ++vaporised;
        if (prm.accumulate_absorbed_energy) c.absorbed[i] += c.power[i] * dt;
        // Per-particle energies of the step, summed serially by the caller.
        if (trapezoidal) {
          c.q_old[i] = 0.5 * dt * (c.q_old[i] + c.q_new[i]);
          c.l_old[i] = 0.5 * dt * (c.l_old[i] + c.l_new[i]);
        } else {
          c.q_old[i] = dt * c.q_old[i];
          c.l_old[i] = dt * c.l_old[i];
        }
      }
    }
#pragma omp single
    {
      max_stability = stability_number;
      unstable = stop;
      failed = diverged;
      iterations = passes;
      change = last_change;
    }
  }
  c.contacts = contacts;
  c.vaporised = vaporised;
  c.iterations = iterations;
  c.change = change;
  c.max_stability = max_stability;
  c.unstable = unstable;
  c.failed = failed;
}

}  // namespace

ThermalStepReport ThermalModel::step(Particles& particles, std::span<const double> power, double dt,
                                     std::span<const std::uint8_t> exposed) {
  // Same criterion as VerletList::needs_rebuild, checked serially (cheaper than a parallel
  // region for the small systems of the thermal-only mode).
  bool rebuild = !own_list_.built_for(particles.size());
  if (!rebuild) {
    const auto& reference = own_list_.reference();
    const double limit2 = 0.25 * own_list_.skin() * own_list_.skin();
    for (std::size_t i = 0; i < particles.size() && !rebuild; ++i)
      rebuild = norm2(particles.position[i] - reference[i]) > limit2;
  }
  if (rebuild)
    own_list_.build(particles.position, particles.radius, particles.free_count, parameters_.neighbour_skin);
  return step(particles, own_list_, power, dt, exposed);
}

ThermalStepReport ThermalModel::step(Particles& p, const spatial::VerletList& list,
                                     std::span<const double> power, double dt,
                                     std::span<const std::uint8_t> exposed) {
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
  if (parameters_.surface.enabled && exposed.empty()) {
    // top_layer() only when the positions changed since it was last computed.
    bool same = exposure_positions_.size() == n;
    for (std::size_t i = 0; i < n && same; ++i) {
      const Vec3 d = p.position[i] - exposure_positions_[i];
      same = d.x == 0.0 && d.y == 0.0 && d.z == 0.0 && exposure_radii_[i] == p.radius[i];
    }
    if (!same) {
      exposed_ = top_layer(p);
      exposure_positions_ = p.position;
      exposure_radii_ = p.radius;
    }
  } else {
    exposure(p, exposed, exposed_);
    exposure_positions_.clear();
  }

  const std::size_t pairs = list.pair_count();
  geometry_.resize(pairs);
  for (auto* v : {&h_new_, &t_a_, &t_b_, &k_a_, &k_b_, &q_old_, &q_new_, &l_old_, &l_new_, &stability_})
    v->resize(n);
  const std::size_t max_threads = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
  require(max_threads <= 256, "thermal: at most 256 OpenMP threads are supported");
  slots_.resize(3 * 256 * slot_stride);

  StepContext c;
  c.n = n;
  c.pairs = pairs;
  c.first = list.first().data();
  c.second = list.second().data();
  c.offset = list.incident_offset().data();
  c.incident = list.incident().data();
  c.material_of = p.material.data();
  c.mats = materials_.data();
  c.phases = phases_.data();
  c.position = p.position.data();
  c.radius = p.radius.data();
  c.mass = p.mass.data();
  c.power = power.data();
  c.exposed = exposed_.data();
  c.enthalpy = p.enthalpy.data();
  c.temperature = p.temperature.data();
  c.absorbed = p.absorbed_energy.data();
  c.state = p.state.data();
  c.prm = &parameters_;
  c.dt = dt;
  c.geometry = geometry_.data();
  c.t_a = t_a_.data();
  c.t_b = t_b_.data();
  c.k_a = k_a_.data();
  c.k_b = k_b_.data();
  c.h_new = h_new_.data();
  c.q_old = q_old_.data();
  c.q_new = q_new_.data();
  c.l_old = l_old_.data();
  c.l_new = l_new_.data();
  c.stability = stability_.data();
  c.stability_slots = slots_.data();
  c.change_slots = slots_.data() + 256 * slot_stride;

  const bool thesis = parameters_.law == ConductanceLaw::thesis;
  const bool mean = parameters_.contact_conductivity == ContactConductivity::mean_temperature;
  if (thesis && mean)
    run_step<true, true>(c);
  else if (thesis)
    run_step<true, false>(c);
  else if (mean)
    run_step<false, true>(c);
  else
    run_step<false, false>(c);

  if (c.unstable) {
    const auto it = std::max_element(stability_.begin(), stability_.end());
    const std::size_t i = static_cast<std::size_t>(it - stability_.begin());
    std::ostringstream s;
    s << "thermal: time step " << dt << " s is too large for heat conduction: particle " << i << " (id "
      << p.id[i] << ", Θ = " << p.temperature[i] << " K) has Δt·ΣH/C = " << *it << " ≥ "
      << parameters_.stability_limit << "; use Δt < " << dt * parameters_.stability_limit / *it
      << " s (the explicit step and the trapezoidal fixed-point iteration need Δt < min C/ΣH)";
    throw Error(s.str(), ErrorKind::physics);
  }
  if (c.failed) {
    std::ostringstream s;
    s << "thermal: the trapezoidal iteration did not converge in " << parameters_.max_iterations
      << " passes (last max |ΔΘ| = " << c.change << " K > tolerance " << parameters_.tolerance
      << " K); reduce the time step or raise max_iterations";
    throw Error(s.str(), ErrorKind::physics);
  }

  // Ledger: serial sums in particle order (thread-count independent).
  double absorbed = 0.0, conducted = 0.0, lost = 0.0, stored = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    absorbed += power[i] * dt;
    conducted += q_old_[i];
    lost += l_old_[i];
    stored += p.mass[i] * p.enthalpy[i];
  }
  ledger_.absorbed += absorbed;
  ledger_.conducted += conducted;
  ledger_.surface_loss += lost;
  ledger_.stored = stored;

  ThermalStepReport report;
  report.iterations = c.iterations;
  report.last_change = c.change;
  report.stability_number = c.max_stability;
  report.contacts = c.contacts;
  report.vaporised = c.vaporised;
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
    const double g = conductance_geometry(parameters_.law, parameters_.contact_radius, p.radius[i],
                                          p.radius[j], norm(p.position[i] - p.position[j]));
    if (g == 0.0) continue;
    const double ti = p.temperature[i], tj = p.temperature[j];
    const double tm = 0.5 * (ti + tj);
    const bool mean = parameters_.contact_conductivity == ContactConductivity::mean_temperature;
    const double h =
        g * combined_conductivity(parameters_.law, k_at(i, mean ? tm : ti), k_at(j, mean ? tm : tj));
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

PhaseCounts ThermalModel::phase_counts(const Particles& p) const {
  PhaseCounts c;
  for (std::uint8_t s : p.state) switch (static_cast<material::Phase>(s)) {
      case material::Phase::solid:
        ++c.solid;
        break;
      case material::Phase::melting:
        ++c.melting;
        break;
      case material::Phase::liquid:
        ++c.liquid;
        break;
      case material::Phase::evaporating:
        ++c.evaporating;
        break;
      case material::Phase::vapour:
        ++c.vapour;
        break;
    }
  return c;
}

std::vector<std::uint8_t> top_layer(const Particles& p) {
  const std::size_t n = p.size();
  std::vector<std::uint8_t> exposed(n, 1);
  if (n == 0) return exposed;
  double xlo = std::numeric_limits<double>::max(), ylo = xlo;
  double xhi = std::numeric_limits<double>::lowest(), yhi = xhi, rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    xlo = std::min(xlo, p.position[i].x);
    xhi = std::max(xhi, p.position[i].x);
    ylo = std::min(ylo, p.position[i].y);
    yhi = std::max(yhi, p.position[i].y);
    rmax = std::max(rmax, p.radius[i]);
  }
  double cell = std::max(rmax, 1e-300);
  auto dims = [&](double h, double lo, double hi) { return static_cast<long long>((hi - lo) / h) + 1; };
  while (dims(cell, xlo, xhi) * dims(cell, ylo, yhi) > 4 * static_cast<long long>(n) + 16) cell *= 1.5;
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
    for (std::size_t i = 0; i < n; ++i)
      items[static_cast<std::size_t>(fill[static_cast<std::size_t>(column[i])]++)] =
          static_cast<std::int32_t>(i);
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
    if (p.material[i] < 0 || static_cast<std::size_t>(p.material[i]) >= materials.size())
      throw Error("update_compliance_from_temperature: a particle's material index is out of range");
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
  require(bad == 0,
          "update_compliance_from_temperature: the Young's modulus table gives a non-positive value");
}

}  // namespace slmsim::dem
