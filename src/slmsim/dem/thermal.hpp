#pragma once
// Thermal DEM (thesis §3.4, eq. 36–41; §1.3 latent heat; docs/reference.md §3.5–3.7). Full notes:
// docs/thermal_dem.md.
//
// Energy balance of particle i, written for the specific enthalpy H_i (J/kg) so that the
// apparent heat capacity (latent heats of melting and evaporation) is integrated exactly:
//
//   m_i dH_i/dt = Σ_j Q_ij + P_i − L_i                                  (eq. 36–37)
//   Q_ij = H_ij(Θ_i, Θ_j) (Θ_j − Θ_i)        conduction, law in conduction.hpp (eq. 38–40)
//   P_i                                       absorbed power (W), e.g. Σ_r H_ir of eq. 37
//   L_i = [h (Θ_i − Θ_env) + εσ (Θ_i⁴ − Θ_env⁴)] πR_i²   surface losses (docs/reference.md §3.7),
//         only for exposed particles and only when enabled (off by default, as in the thesis)
//   Θ_i = Θ(H_i)                              exact inverse of H(Θ) = ∫ c_app dΘ
//
// Time integration (one call of ThermalModel::step, positions fixed during the step):
//   trapezoidal (eq. 41 without its misprinted extra Δt):
//     H^{k+1}_{n+1} = H_n + Δt/(2m) [F(Θ_n) + F(Θ^k_{n+1})] + Δt P/m,   F = ΣQ − L,
//     H^0_{n+1} from explicit Euler; iterated until max_i |Θ^{k+1} − Θ^k| ≤ tolerance.
//   explicit_euler: H_{n+1} = H_n + Δt/m [F(Θ_n) + P].
// Both need Δt · max_i (Σ_j H_ij + L'_i)/C_i < 1 with C_i = m_i c_app(Θ_i): this is the
// monotone bound of explicit Euler and, by Gershgorin, the contraction bound of the
// trapezoidal fixed-point iteration (its Jacobian is Δt/2 · C⁻¹(ΣH − H_ij) with row sums
// Δt ΣH/C). Checked every step (throws slmsim::Error of kind physics).
//
// Determinism: the contact geometry of each Verlet pair goes into its own slot; each particle
// gathers its pairs in the incident order of the list, evaluating Q_ij with operands that
// commute exactly, so Q_ij = −Q_ji bit for bit; reductions are maxima or serial sums, so results
// are bit-identical for any number of OpenMP threads (tested for 1 and 2).
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "slmsim/dem/conduction.hpp"
#include "slmsim/dem/gas_conduction.hpp"
#include "slmsim/dem/particles.hpp"
#include "slmsim/dem/substrate.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/spatial/verlet_list.hpp"

namespace slmsim::dem {

enum class ThermalIntegrator { trapezoidal, explicit_euler };

const char* thermal_integrator_name(ThermalIntegrator integrator);

/// Which area of an exposed particle radiates and convects.
///   top_projection: πR² (the Zohdi-group code; default)   sphere: 4πR² (an isolated sphere)
enum class LossArea { top_projection, sphere };
const char* loss_area_name(LossArea a);

/// Convection and radiation of exposed ("top-layer") particles, docs/reference.md §3.7; the flux
/// laws are surface::loss_flux (surface/surface_physics.hpp), the same code as the OTM's.
struct SurfaceLossParameters {
  bool enabled = false;                  // the thesis runs without surface losses
  double convection_coefficient = 40.0;  // h, W/(m² K)
  double emissivity = 0.30;              // ε in [0, 1]
  double ambient_temperature = 363.0;    // Θ_env, K
  LossArea area = LossArea::top_projection;
};

/// Conduction through the gas between neighbouring particles and between particles and plates
/// (gas_conduction.hpp; docs/thermal_dem.md "Gas-phase conduction"). Off by default (thesis).
struct GasConductionParameters {
  bool enabled = false;
  GasKind gas = GasKind::argon;
  double pressure = 101325.0;  // Pa
  double accommodation = 0.8;  // thermal accommodation coefficient α in (0, 1]
  double envelope = 0.4;       // δ: fluid envelope thickness / R_e (Rong & Horio; Zhou, Yu & Zulli: 0.4)
};

/// An isothermal plate: the plane z = height, the particles on the side `above` (true: a substrate
/// under the bed; false: a lid over it). Particles exchange heat with it through their solid contact
/// (the run's conductance law with the plane as an infinite sphere) and, with gas conduction on,
/// through the gas lens. The plate is a semi-infinite body held at `temperature` (docs/thermal_dem.md
/// "Substrate").
struct ThermalPlate {
  double height = 0.0;         // m
  bool above = true;           // particles lie above the plane
  double temperature = 300.0;  // K
  double conductivity = 16.0;  // W/(m K), the plate's solid
  // A plate that conducts (dem/substrate.hpp; docs/thermal_dem.md "Conducting substrate"): a finite-volume
  // block of ThermalParameters::substrate under the plane, starting at `temperature`; each particle
  // exchanges with the top cell under it. At most one plate, with `above`.
  bool conducting = false;
};

struct ThermalParameters {
  ConductanceLaw law = ConductanceLaw::thesis;
  ContactRadiusModel contact_radius = ContactRadiusModel::intersection;
  ContactConductivity contact_conductivity = ContactConductivity::particle_temperatures;
  ThermalIntegrator integrator = ThermalIntegrator::trapezoidal;
  double tolerance = 1e-9;       // K, max |Θ^{k+1} − Θ^k| of the trapezoidal fixed-point iteration
  int max_iterations = 50;       // trapezoidal corrector passes per step before an Error
  bool check_stability = true;   // throw when Δt · max ΣH/C ≥ stability_limit
  double stability_limit = 1.0;  // in (0, 1]; Δt ≤ limit · min C/ΣH
  double neighbour_skin = 0.0;   // m, skin of the model's own Verlet list (the step overloads without a list)
  bool accumulate_absorbed_energy = true;  // add P·Δt to Particles::absorbed_energy
  SurfaceLossParameters surface;
  GasConductionParameters gas;
  std::vector<ThermalPlate> plates;
  // The block of the conducting plate (its x0, x1, y0, y1 equal: the bed's extent at initialise(); top:
  // the plate's height; initial and bottom temperature: the plate's).
  SubstrateParameters substrate;

  /// Throws slmsim::Error naming the bad field.
  void validate() const;
};

/// Energy ledger of the thermal model (J). Closes as
///   stored − initial_stored = absorbed + conducted + plates − surface_loss − carried_away
/// where `conducted` is the sum of all pair fluxes (zero up to rounding: Q_ij = −Q_ji).
struct ThermalLedger {
  double initial_stored = 0.0;  // Σ m H at initialise()
  double stored = 0.0;          // Σ m H of the particles present now
  double absorbed = 0.0;        // Σ P Δt
  double conducted = 0.0;       // Σ_i Σ_j Q_ij Δt (≈ 0)
  double surface_loss = 0.0;    // Σ L Δt (positive: lost to the environment)
  double carried_away = 0.0;    // Σ m H of particles removed as vapour
  double plates = 0.0;          // Σ heat from the isothermal plates into the particles (negative: out)
  /// stored change minus what the sources, losses and removals explain.
  double balance_error() const {
    return (stored - initial_stored) - (absorbed + conducted + plates - surface_loss - carried_away);
  }
};

struct ThermalStepReport {
  int iterations = 0;             // trapezoidal corrector passes (0 for explicit Euler)
  double last_change = 0.0;       // K, max |Θ^{k+1} − Θ^k| of the last pass
  double stability_number = 0.0;  // Δt · max_i ΣH_i/C_i at the start of the step (< 1 required)
  std::size_t contacts = 0;       // touching pairs
  std::size_t vaporised = 0;      // particles with H ≥ vaporised enthalpy after the step
};

struct PhaseCounts {
  std::size_t solid = 0, melting = 0, liquid = 0, evaporating = 0, vapour = 0;
};

struct StabilityEstimate {
  double critical_time_step = 0.0;  // s, min_i C_i / (Σ_j H_ij + L'_i); +inf without contacts or losses
  std::size_t limiting_particle = 0;
};

struct RemovalReport {
  std::size_t count = 0;
  double energy = 0.0;  // J, Σ m H of the removed particles (booked as carried away)
};

/// Enthalpy thresholds of the phases of one material (material::Material::phase_from_enthalpy
/// with the four enthalpies evaluated once).
struct PhaseThresholds {
  double melting_start = 0.0, melting_end = 0.0, boiling_start = 0.0, vaporised = 0.0;  // J/kg
  static PhaseThresholds of(const material::Material& m) {
    return {m.enthalpy(m.melting_temperature - 0.5 * m.melting_interval),
            m.enthalpy(m.melting_temperature + 0.5 * m.melting_interval),
            m.enthalpy(m.boiling_temperature - 0.5 * m.boiling_interval), m.vaporised_enthalpy()};
  }
  material::Phase phase(double h) const {
    if (h < melting_start) return material::Phase::solid;
    if (h < melting_end) return material::Phase::melting;
    if (h < boiling_start) return material::Phase::liquid;
    if (h < vaporised) return material::Phase::evaporating;
    return material::Phase::vapour;
  }
};

struct ThermalStepContext;  // thermal.cpp: the pointers and results of one step

class ThermalModel {
 public:
  /// `materials[k]` is the material of particles with Particles::material == k.
  ThermalModel(const ThermalParameters& parameters, std::vector<material::Material> materials);

  /// Sets enthalpy and state of every particle from its temperature and starts the ledger
  /// (initial_stored = Σ m H). Call once before the first step (and after changing
  /// temperatures by hand).
  void initialise(Particles& particles);

  /// One thermal step of Δt with the heat sources `power` (W per particle, size = particle
  /// count, ≥ 0). `list` must be a Verlet list built on the current positions (e.g.
  /// dem::System::neighbours()); pairs farther apart than r_i + r_j carry no heat.
  /// `exposed` (optional, size = particle count): 1 for particles with surface losses; when
  /// empty and losses are enabled, top_layer() is used (recomputed only when positions change).
  /// On an Error the particles are unchanged.
  ThermalStepReport step(Particles& particles, const spatial::VerletList& list, std::span<const double> power,
                         double dt, std::span<const std::uint8_t> exposed = {});
  /// Same with the model's own Verlet list (rebuilt when some particle moved more than half
  /// of ThermalParameters::neighbour_skin, or the particle count changed): the thermal-only mode.
  ThermalStepReport step(Particles& particles, std::span<const double> power, double dt,
                         std::span<const std::uint8_t> exposed = {});

  /// Particles whose enthalpy reached full vaporisation (state vapour).
  std::vector<std::uint8_t> vaporised_mask(const Particles& particles) const;
  /// Removes vaporised particles (Particles::erase_if), books their m·H as carried away and
  /// returns it. The caller must rebuild its neighbour lists (System::invalidate_neighbours()).
  RemovalReport remove_vaporised(Particles& particles);

  /// Δt_crit = min_i C_i/(Σ_j H_ij + L'_i) at the current state, L' = dL/dΘ of the surface losses.
  StabilityEstimate stable_time_step(const Particles& particles, const spatial::VerletList& list,
                                     std::span<const std::uint8_t> exposed = {}) const;
  /// Throws slmsim::Error (physics) when dt > stability_limit · Δt_crit, naming the particle.
  void check_time_step(const Particles& particles, const spatial::VerletList& list, double dt,
                       std::span<const std::uint8_t> exposed = {}) const;

  PhaseCounts phase_counts(const Particles& particles) const;
  const ThermalLedger& ledger() const { return ledger_; }
  /// Heat (J) from plate k into the particles since initialise() (not in checkpoints) and its power
  /// (W) over the last step.
  double plate_energy(std::size_t k) const { return plate_energy_.at(k); }
  double plate_power(std::size_t k) const { return plate_power_.at(k); }
  /// Restores the ledger of a checkpoint (the particle fields hold the rest of the state).
  void restore_ledger(const ThermalLedger& ledger) { ledger_ = ledger; }
  /// The conducting plate's block (null without one, or before initialise()).
  const ConductingSubstrate* substrate() const { return substrate_ ? &*substrate_ : nullptr; }
  /// Checkpoint of the conducting plate's cell temperatures (nothing without one).
  void serialize_substrate(BinaryWriter& w) const;
  void restore_substrate(BinaryReader& r);
  const ThermalParameters& parameters() const { return parameters_; }
  const std::vector<material::Material>& materials() const { return materials_; }
  const spatial::VerletList& own_neighbours() const { return own_list_; }

 private:
  void check_particles(const Particles& p) const;
  void exposure(const Particles& p, std::span<const std::uint8_t> exposed,
                std::vector<std::uint8_t>& out) const;
  // The stages of step(): checks, surface-loss flags, scratch and context, failure, ledger.
  void check_step_inputs(const Particles& p, const spatial::VerletList& list, std::span<const double> power,
                         double dt) const;
  void update_exposed(const Particles& p, std::span<const std::uint8_t> exposed);
  void bind_step(ThermalStepContext& c, Particles& p, const spatial::VerletList& list,
                 std::span<const double> power, double dt);
  void throw_step_failure(const ThermalStepContext& c, const Particles& p, double dt) const;
  void book_step(const Particles& p, std::span<const double> power, double dt);
  void bind_substrate(ThermalStepContext& c, const Particles& p, double dt);
  void start_substrate(const Particles& p);
  ThermalParameters parameters_;
  std::vector<material::Material> materials_;
  std::vector<double> vaporised_enthalpy_;  // per material
  ThermalLedger ledger_;
  spatial::VerletList own_list_;
  // Scratch (kept to avoid reallocation): per pair and per particle.
  std::vector<PhaseThresholds> phases_;  // per material
  std::vector<double> geometry_;
  std::vector<double> h_new_, t_a_, t_b_, k_a_, k_b_, q_old_, q_new_, l_old_, l_new_, stability_, slots_;
  std::vector<double> gas_, plate_h_, p_old_, p_new_, t_start_, t_used_;  // gas per pair, plates per particle
  std::vector<double> plate_energy_, plate_power_;
  std::optional<ConductingSubstrate> substrate_;  // the conducting plate's block
  std::size_t substrate_plate_ = 0;               // its index in parameters_.plates
  std::vector<double> plate_t_;                   // plate temperature per plate and particle (with a block)
  std::vector<std::size_t> substrate_cell_;       // top cell under each particle
  std::vector<std::uint8_t> exposed_;
  std::vector<Vec3> exposure_positions_;  // positions at the last top_layer() evaluation
  std::vector<double> exposure_radii_;
};

/// Exposed particles: those whose vertical ray upward from the centre meets no other sphere
/// (Θ-independent, O(N) with a column grid). Use as the surface-loss flags.
std::vector<std::uint8_t> top_layer(const Particles& particles);

/// Staggered thermo-mechanics: compliance_i = (1 − ν²)/E(Θ_i) from the particle's material,
/// so hot particles soften. dem::System precomputes pair constants from the compliances at
/// neighbour-list builds: the caller must refresh them afterwards (see docs/thermal_dem.md).
void update_compliance_from_temperature(Particles& particles, std::span<const material::Material> materials);

}  // namespace slmsim::dem
