// ThermalModel::step: one explicit or trapezoidal step of the thermal DEM, run as a few passes over
// the pairs and particles in one OpenMP parallel region (see docs/thermal_dem.md).
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "slmsim/core/error.hpp"
#include "slmsim/core/fpu.hpp"
#include "slmsim/dem/thermal.hpp"
#include "slmsim/dem/thermal_detail.hpp"

namespace slmsim::dem {

using namespace thermal_detail;

namespace {

// Below this many particles a step runs on one thread: the work per pass is then smaller than
// the cost of the barriers. Either way the arithmetic is the same (thread-count independent).
constexpr std::size_t parallel_threshold = 512;
constexpr std::size_t slot_stride = 8;  // doubles per thread slot (one cache line)

}  // namespace

// The pointers and results of one step (declared in thermal.hpp, bound by ThermalModel::bind_step).
struct ThermalStepContext {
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
  // gas conduction (per pair, at Θ_n) and plates (per plate and particle, at Θ_n)
  double *gas, *plate_h, *p_old, *p_new, *t_start, *t_used;
  const ThermalPlate* plates;
  const double* plate_t =
      nullptr;  // per plate and particle (a conducting plate); null: plates[k].temperature
  std::size_t plate_count = 0;
  GasProperties gas_properties;
  // results
  std::size_t contacts = 0, vaporised = 0;
  int iterations = 0;
  double change = 0.0, max_stability = 0.0;
  bool unstable = false, failed = false;
};

namespace {

using StepContext = ThermalStepContext;

// Conduction into particle i, Σ_j H_ij (Θ_j − Θ_i), and Σ_j H_ij, gathered over the incident
// pairs of the Verlet list in their fixed order. Each pair is evaluated from both sides with
// operands that commute exactly (½(k_i + k_j), k_i k_j/(k_i + k_j), Θ_j − Θ_i = −(Θ_i − Θ_j)),
// so Q_ij = −Q_ji bit for bit.
template <bool Thesis, bool MeanTemperature, bool Gas>
inline double conduction_into(const StepContext& c, std::size_t i, const double* t, const double* k,
                              double& conductance_sum) {
  double q = 0.0, hs = 0.0;
  const double ti = t[i];
  for (std::int32_t e = c.offset[i]; e < c.offset[i + 1]; ++e) {
    const std::int32_t entry = c.incident[e];
    const auto pair = static_cast<std::size_t>(entry >> 1);
    const double g = c.geometry[pair];
    double hg = 0.0;
    if constexpr (Gas) {
      hg = c.gas[pair];
      if (g == 0.0 && hg == 0.0) continue;  // beyond the gas lens
    } else if (g == 0.0) {
      continue;  // within the skin, not touching
    }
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
    double h = g * kappa;
    if constexpr (Gas) h += hg;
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

// Heat from the plates into particle i at temperature t (W), and Σ H_plate.
inline double plate_flux(const StepContext& c, std::size_t i, double t, double& conductance_sum) {
  double q = 0.0, hs = 0.0;
  for (std::size_t k = 0; k < c.plate_count; ++k) {
    const double h = c.plate_h[k * c.n + i];
    hs += h;
    q += h * ((c.plate_t ? c.plate_t[k * c.n + i] : c.plates[k].temperature) - t);
  }
  conductance_sum = hs;
  return q;
}

// The per-pair and per-particle bodies of run_step's passes, in pass order. Each is called
// from inside run_step's parallel region, under its `omp for`.

// 1. Contact geometry (eq. 39–40), once per step: positions are fixed during a step. True on contact.
inline bool pair_geometry(const StepContext& c, std::size_t k) {
  const auto i = static_cast<std::size_t>(c.first[k]), j = static_cast<std::size_t>(c.second[k]);
  const double d = norm(c.position[i] - c.position[j]);
  c.geometry[k] = conductance_geometry(c.prm->law, c.prm->contact_radius, c.radius[i], c.radius[j], d);
  return c.geometry[k] > 0.0;
}

// 2. Θ_n = Θ(H_n), k(Θ_n) and the plate conductances at Θ_n.
template <bool MeanTemperature>
inline void start_particle(const StepContext& c, std::size_t i) {
  const auto& m = c.mats[c.material_of[i]];
  const double t = m.temperature_from_enthalpy(c.enthalpy[i]);
  c.t_a[i] = t;
  c.t_start[i] = t;
  c.t_used[i] = t;
  if (!MeanTemperature || c.plate_count > 0) {
    const double k = m.conductivity(t);
    if constexpr (!MeanTemperature) c.k_a[i] = k;
    for (std::size_t pl = 0; pl < c.plate_count; ++pl)
      c.plate_h[pl * c.n + i] =
          plate_conductance(*c.prm, c.gas_properties, c.plates[pl], c.position[i], c.radius[i], t, k,
                            c.plate_t ? c.plate_t[pl * c.n + i] : c.plates[pl].temperature);
  }
}

// 2b. Gas conductance of pair k at Θ_n (fixed over the step, like the geometry).
inline void pair_gas(const StepContext& c, std::size_t k) {
  const auto i = static_cast<std::size_t>(c.first[k]), j = static_cast<std::size_t>(c.second[k]);
  c.gas[k] = pair_gas_conductance(c.prm->gas, c.gas_properties, c.radius[i], c.radius[j],
                                  norm(c.position[i] - c.position[j]), c.t_a[i], c.t_a[j]);
}

// 3. Fluxes at Θ_n; stability number Δt (ΣH + L')/C (returned); explicit Euler, which is the
//    result of explicit_euler and the start H^0 of the trapezoidal iteration.
template <bool Thesis, bool MeanTemperature, bool Gas>
inline double explicit_particle(const StepContext& c, std::size_t i) {
  const ThermalParameters& prm = *c.prm;
  const double dt = c.dt;
  const auto& m = c.mats[c.material_of[i]];
  double hs;
  const double q = conduction_into<Thesis, MeanTemperature, Gas>(c, i, c.t_a, c.k_a, hs);
  const double t = c.t_a[i];
  double l = 0.0;
  if (prm.surface.enabled && c.exposed[i]) {
    l = surface_loss(prm.surface, c.radius[i], t);
    hs += surface_loss_derivative(prm.surface, c.radius[i], t);
  }
  double pf = 0.0;
  if (c.plate_count > 0) {
    double hp;
    pf = plate_flux(c, i, t, hp);
    hs += hp;
  }
  c.p_old[i] = pf;
  c.p_new[i] = pf;
  const double capacity = c.mass[i] * m.apparent_heat_capacity()(t);
  const double s = capacity > 0.0 ? dt * hs / capacity : std::numeric_limits<double>::infinity();
  c.stability[i] = s;
  c.q_old[i] = q;
  c.l_old[i] = l;
  c.q_new[i] = q;
  c.l_new[i] = l;
  const double h = c.enthalpy[i] + dt / c.mass[i] * (q - l + pf + c.power[i]);
  c.h_new[i] = h;
  const double tn = m.temperature_from_enthalpy(h);
  c.t_b[i] = tn;
  if constexpr (!MeanTemperature) c.k_b[i] = m.conductivity(tn);
  return s;
}

// 4. One trapezoidal fixed-point pass for particle i (eq. 41 without the misprinted extra Δt),
//    from the iterate (t_cur, k_cur) into (t_next, k_next); returns |ΔΘ|.
template <bool Thesis, bool MeanTemperature, bool Gas>
inline double trapezoidal_particle(const StepContext& c, std::size_t i, const double* t_cur,
                                   const double* k_cur, double* t_next, double* k_next) {
  const ThermalParameters& prm = *c.prm;
  const double dt = c.dt;
  const auto& m = c.mats[c.material_of[i]];
  double hs;
  const double q = conduction_into<Thesis, MeanTemperature, Gas>(c, i, t_cur, k_cur, hs);
  const double l =
      prm.surface.enabled && c.exposed[i] ? surface_loss(prm.surface, c.radius[i], t_cur[i]) : 0.0;
  double pf = 0.0, hp;
  if (c.plate_count > 0) {
    pf = plate_flux(c, i, t_cur[i], hp);
    c.p_new[i] = pf;
    c.t_used[i] = t_cur[i];
  }
  const double h = c.enthalpy[i] +
                   0.5 * dt / c.mass[i] * ((c.q_old[i] - c.l_old[i] + c.p_old[i]) + (q - l + pf)) +
                   dt / c.mass[i] * c.power[i];
  c.h_new[i] = h;
  c.q_new[i] = q;
  c.l_new[i] = l;
  const double t = m.temperature_from_enthalpy(h);
  t_next[i] = t;
  if constexpr (!MeanTemperature) k_next[i] = m.conductivity(t);
  return std::abs(t - t_cur[i]);
}

// 5. Commit particle i (Θ from the last iterate t) and turn its fluxes into the step's energies,
//    summed serially by the caller. True when it vaporised.
inline bool commit_particle(const StepContext& c, std::size_t i, const double* t, bool trapezoidal) {
  const double dt = c.dt;
  const double h = c.h_new[i];
  c.enthalpy[i] = h;
  c.temperature[i] = t[i];
  const material::Phase phase = c.phases[c.material_of[i]].phase(h);
  c.state[i] = static_cast<std::uint8_t>(phase);
  if (c.prm->accumulate_absorbed_energy) c.absorbed[i] += c.power[i] * dt;
  if (trapezoidal) {
    c.q_old[i] = 0.5 * dt * (c.q_old[i] + c.q_new[i]);
    c.l_old[i] = 0.5 * dt * (c.l_old[i] + c.l_new[i]);
    c.p_old[i] = 0.5 * dt * (c.p_old[i] + c.p_new[i]);
  } else {
    c.q_old[i] = dt * c.q_old[i];
    c.l_old[i] = dt * c.l_old[i];
    c.p_old[i] = dt * c.p_old[i];
  }
  return phase == material::Phase::vapour;
}

// The passes of one step in one parallel region (barriers only where a pass reads what another
// thread wrote); the arithmetic does not depend on the thread count.
template <bool Thesis, bool MeanTemperature, bool Gas>
void run_step(StepContext& c) {
  const ThermalParameters& prm = *c.prm;
  const std::size_t n = c.n, pairs = c.pairs;
  const bool trapezoidal = prm.integrator == ThermalIntegrator::trapezoidal;
  std::size_t contacts = 0, vaporised = 0;
  int iterations = 0;
  double change = 0.0, max_stability = 0.0;
  bool unstable = false, failed = false;

#pragma omp parallel if (n >= parallel_threshold)
  {
    flush_subnormals_to_zero();
    const int threads = omp_get_num_threads();
    const std::size_t slot = static_cast<std::size_t>(omp_get_thread_num()) * slot_stride;
#pragma omp for schedule(static) reduction(+ : contacts) nowait
    for (std::size_t k = 0; k < pairs; ++k)
      if (pair_geometry(c, k)) ++contacts;
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) start_particle<MeanTemperature>(c, i);
    if constexpr (Gas) {
#pragma omp for schedule(static)
      for (std::size_t k = 0; k < pairs; ++k) pair_gas(c, k);
    }
    double local_stability = 0.0;
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < n; ++i)
      local_stability = std::max(local_stability, explicit_particle<Thesis, MeanTemperature, Gas>(c, i));
    c.stability_slots[slot] = local_stability;
#pragma omp barrier
    const double stability_number = max_over_threads(c.stability_slots, threads);
    const bool stop = prm.check_stability && !(stability_number < prm.stability_limit);
    // Trapezoidal fixed-point iteration, Jacobi style between two temperature buffers; one
    // barrier per pass.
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
      for (std::size_t i = 0; i < n; ++i)
        local_change = std::max(local_change, trapezoidal_particle<Thesis, MeanTemperature, Gas>(
                                                  c, i, t_cur, k_cur, t_next, k_next));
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
    // Commit only when the step is valid, so an Error leaves the particles unchanged.
    if (!stop && !diverged) {
#pragma omp for schedule(static) reduction(+ : vaporised)
      for (std::size_t i = 0; i < n; ++i)
        if (commit_particle(c, i, t_cur, trapezoidal)) ++vaporised;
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
  // With gas conduction the list must hold every pair within the gas reach 2δ r_max: its skin is
  // 1.25 times the reach plus neighbour_skin, and it is rebuilt once a particle moved half of what the
  // reach leaves free (never in the thermal-only mode, where positions are fixed).
  const double reach =
      parameters_.gas.enabled ? gas_reach(largest_radius(particles), parameters_.gas.envelope) : 0.0;
  const double skin = reach > 0.0 ? 1.25 * reach + parameters_.neighbour_skin : parameters_.neighbour_skin;
  bool rebuild = !own_list_.built_for(particles.size()) || own_list_.skin() < skin;
  if (!rebuild) {
    const auto& reference = own_list_.reference();
    const double free = 0.5 * (own_list_.skin() - reach);
    const double limit2 = free * free;
    for (std::size_t i = 0; i < particles.size() && !rebuild; ++i)
      rebuild = norm2(particles.position[i] - reference[i]) > limit2;
  }
  if (rebuild) own_list_.build(particles.position, particles.radius, particles.free_count, skin);
  return step(particles, own_list_, power, dt, exposed);
}

void ThermalModel::check_step_inputs(const Particles& p, const spatial::VerletList& list,
                                     std::span<const double> power, double dt) const {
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
  if (parameters_.gas.enabled && n > 0) {
    const double reach = gas_reach(largest_radius(p), parameters_.gas.envelope);
    if (list.skin() < reach) {
      std::ostringstream s;
      s << "thermal: gas conduction needs a neighbour list that holds every pair within the gas reach "
        << reach << " m (skin " << list.skin() << " m); use the step without a list (the model's own list)";
      throw Error(s.str());
    }
  }
}

void ThermalModel::update_exposed(const Particles& p, std::span<const std::uint8_t> exposed) {
  const std::size_t n = p.size();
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
}

void ThermalModel::bind_step(ThermalStepContext& c, Particles& p, const spatial::VerletList& list,
                             std::span<const double> power, double dt) {
  const std::size_t n = p.size();
  const std::size_t pairs = list.pair_count();
  const std::size_t plate_count = parameters_.plates.size();
  // Each scratch buffer, its size and the context's pointer to it.
  const struct {
    std::vector<double>* buffer;
    std::size_t size;
    double** pointer;
  } scratch[] = {
      {&geometry_, pairs, &c.geometry},
      {&gas_, parameters_.gas.enabled ? pairs : 0, &c.gas},
      {&plate_h_, plate_count * n, &c.plate_h},
      {&h_new_, n, &c.h_new},
      {&t_a_, n, &c.t_a},
      {&t_b_, n, &c.t_b},
      {&k_a_, n, &c.k_a},
      {&k_b_, n, &c.k_b},
      {&q_old_, n, &c.q_old},
      {&q_new_, n, &c.q_new},
      {&l_old_, n, &c.l_old},
      {&l_new_, n, &c.l_new},
      {&stability_, n, &c.stability},
      {&p_old_, n, &c.p_old},
      {&p_new_, n, &c.p_new},
      {&t_start_, n, &c.t_start},
      {&t_used_, n, &c.t_used},
  };
  for (const auto& b : scratch) b.buffer->resize(b.size);
  for (const auto& b : scratch) *b.pointer = b.buffer->data();
  plate_energy_.resize(plate_count, 0.0);
  plate_power_.resize(plate_count, 0.0);
  const std::size_t max_threads = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
  require(max_threads <= 256, "thermal: at most 256 OpenMP threads are supported");
  slots_.resize(3 * 256 * slot_stride);
  c.stability_slots = slots_.data();
  c.change_slots = slots_.data() + 256 * slot_stride;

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
  c.plates = parameters_.plates.data();
  c.plate_count = plate_count;
  c.gas_properties = GasProperties::of(parameters_.gas.gas);
  bind_substrate(c, p, dt);
}

// The conducting plate: each particle sees the temperature of the top cell under it, held over the step
// (explicit on the plate's side). The cell's side of that coupling is stable when Δt Σ_i H_i < C_cell
// over the particles on the cell; checked here, before anything changes (docs/thermal_dem.md).
void ThermalModel::bind_substrate(ThermalStepContext& c, const Particles& p, double dt) {
  if (!substrate_) return;
  const std::size_t n = p.size(), plates = parameters_.plates.size(), k = substrate_plate_;
  plate_t_.resize(plates * n);
  substrate_cell_.resize(n);
  for (std::size_t pl = 0; pl < plates; ++pl)
    std::fill_n(plate_t_.begin() + static_cast<std::ptrdiff_t>(pl * n), n,
                parameters_.plates[pl].temperature);
  std::vector<double> load(substrate_->nx() * substrate_->ny(), 0.0);
  const ThermalPlate& pl = parameters_.plates[k];
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t cell = substrate_->top_cell(p.position[i].x, p.position[i].y);
    substrate_cell_[i] = cell;
    plate_t_[k * n + i] = substrate_->temperature(cell);
    const auto& m = materials_[static_cast<std::size_t>(p.material[i])];
    const double t = m.temperature_from_enthalpy(p.enthalpy[i]);
    load[cell] += plate_conductance(parameters_, c.gas_properties, pl, p.position[i], p.radius[i], t,
                                    m.conductivity(t), plate_t_[k * n + i]);
  }
  const double capacity = parameters_.substrate.density * parameters_.substrate.specific_heat *
                          substrate_->dx() * substrate_->dy() * substrate_->dz();
  const auto worst = std::max_element(load.begin(), load.end());
  if (worst != load.end() && dt * *worst >= parameters_.stability_limit * capacity) {
    std::ostringstream s;
    s << "thermal: time step " << dt
      << " s is too large for the conducting substrate: the particles on its cell " << (worst - load.begin())
      << " have ΣH = " << *worst << " W/K against the cell's heat capacity " << capacity << " J/K; use Δt < "
      << parameters_.stability_limit * capacity / *worst << " s or larger cells (thermal.substrate_cell)";
    throw Error(s.str(), ErrorKind::physics);
  }
  c.plate_t = plate_t_.data();
}

void ThermalModel::throw_step_failure(const ThermalStepContext& c, const Particles& p, double dt) const {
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
}

void ThermalModel::book_step(const Particles& p, std::span<const double> power, double dt) {
  const std::size_t n = p.size();
  // Ledger: serial sums in particle order (thread-count independent).
  double absorbed = 0.0, conducted = 0.0, lost = 0.0, stored = 0.0, from_plates = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    absorbed += power[i] * dt;
    conducted += q_old_[i];
    lost += l_old_[i];
    from_plates += p_old_[i];
    stored += p.mass[i] * p.enthalpy[i];
  }
  // Each plate's share, with the temperatures its flux was evaluated at (Θ_n and the last iterate).
  const bool trapezoidal = parameters_.integrator == ThermalIntegrator::trapezoidal;
  for (std::size_t k = 0; k < parameters_.plates.size(); ++k) {
    const bool block = substrate_ && k == substrate_plate_;
    double e = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double h = plate_h_[k * n + i];
      if (h == 0.0) continue;
      const double tp = block ? plate_t_[k * n + i] : parameters_.plates[k].temperature;
      const double ei =
          trapezoidal ? 0.5 * dt * h * ((tp - t_start_[i]) + (tp - t_used_[i])) : dt * h * (tp - t_start_[i]);
      e += ei;
      if (block) substrate_->deposit(substrate_cell_[i], -ei);  // what the particle took, the cell gave
    }
    plate_energy_[k] += e;
    plate_power_[k] = e / dt;
  }
  if (substrate_) substrate_->step(dt);  // its own ledger: substrate()->ledger()
  ledger_.plates += from_plates;
  ledger_.absorbed += absorbed;
  ledger_.conducted += conducted;
  ledger_.surface_loss += lost;
  ledger_.stored = stored;
}

ThermalStepReport ThermalModel::step(Particles& p, const spatial::VerletList& list,
                                     std::span<const double> power, double dt,
                                     std::span<const std::uint8_t> exposed) {
  check_step_inputs(p, list, power, dt);
  update_exposed(p, exposed);
  ThermalStepContext c;
  bind_step(c, p, list, power, dt);

  const bool thesis = parameters_.law == ConductanceLaw::thesis;
  const bool mean = parameters_.contact_conductivity == ContactConductivity::mean_temperature;
  const auto dispatch = [&]<bool Gas>() {
    if (thesis && mean)
      run_step<true, true, Gas>(c);
    else if (thesis)
      run_step<true, false, Gas>(c);
    else if (mean)
      run_step<false, true, Gas>(c);
    else
      run_step<false, false, Gas>(c);
  };
  if (parameters_.gas.enabled)
    dispatch.template operator()<true>();
  else
    dispatch.template operator()<false>();

  throw_step_failure(c, p, dt);
  book_step(p, power, dt);

  ThermalStepReport report;
  report.iterations = c.iterations;
  report.last_change = c.change;
  report.stability_number = c.max_stability;
  report.contacts = c.contacts;
  report.vaporised = c.vaporised;
  return report;
}

}  // namespace slmsim::dem
