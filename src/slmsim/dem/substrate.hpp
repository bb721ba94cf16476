#pragma once
// A conducting substrate plate under a thermal-DEM bed (issue 18; docs/thermal_dem.md "Conducting
// substrate"): a block x0 ≤ x ≤ x1, y0 ≤ y ≤ y1, top − depth ≤ z ≤ top of one solid, on a regular
// finite-volume grid of cubic cells (edge `cell`), constant k, ρ, c. The heat equation
//
//   ρ c ∂Θ/∂t = k ∇²Θ,   −k ∂Θ/∂n = 0 on the sides,   Θ = Θ_b on the bottom face (or insulated),
//
// with the heat the particles give to the plate as a source in the top cell under each particle
// (the coupling of ThermalModel: the particle–plate conductance of the run's contact and gas laws,
// ThermalPlate, acting between the particle and that cell's temperature). Explicit Euler in
// sub-steps of at most `stability_fraction` of the stable step Δt_s = ρ c Δx² / (6k) (a held bottom
// face, conductance 2kΔx, is within that bound: its row sum is 5 + 2 = 7 < 12 half-faces); the heat
// deposited over a step enters spread evenly over its sub-steps. Every sum is serial and in cell
// order, so the result does not depend on the thread count. Energy: stored − initial = deposited +
// bottom (booked to rounding; ledger()). Units: SI.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "slmsim/core/binary.hpp"

namespace slmsim::dem {

struct SubstrateParameters {
  double x0 = 0.0, x1 = 0.0, y0 = 0.0, y1 = 0.0;  // m, the plate's extent in the plane
  double top = 0.0;                               // m, z of the plate's top (the bed lies on it)
  double depth = 200e-6;                          // m
  double cell = 10e-6;                            // m, edge of the cubic cells (rounded to fit)
  double conductivity = 16.0;                     // W/(m K)
  double density = 7950.0;                        // kg/m³
  double specific_heat = 500.0;                   // J/(kg K)
  double initial_temperature = 300.0;             // K
  bool bottom_held = true;                        // false: the bottom face is insulated too
  double bottom_temperature = 300.0;              // K
  double stability_fraction = 0.9;                // sub-step ≤ this × Δt_s
  /// Throws slmsim::Error naming the bad field.
  void validate() const;
};

struct SubstrateLedger {
  double deposited = 0.0;  // J, heat the particles gave to the plate (negative: drawn from it)
  double bottom = 0.0;     // J, heat in through the held bottom face (negative: out)
  double stored = 0.0;     // J, Σ ρ c V (Θ − Θ₀) of the cells
  double imbalance() const { return stored - deposited - bottom; }
};

class ConductingSubstrate {
 public:
  explicit ConductingSubstrate(const SubstrateParameters& p);

  std::size_t nx() const { return nx_; }
  std::size_t ny() const { return ny_; }
  std::size_t nz() const { return nz_; }
  std::size_t cell_count() const { return t_.size(); }
  double dx() const { return dx_; }
  double dy() const { return dy_; }
  double dz() const { return dz_; }
  /// Cell index (i, j, k), k = 0 the top layer.
  std::size_t index(std::size_t i, std::size_t j, std::size_t k) const { return (k * ny_ + j) * nx_ + i; }
  /// The top cell under the point (x, y); points beyond the extent take the nearest column.
  std::size_t top_cell(double x, double y) const;
  /// Centre of cell c.
  void centre(std::size_t c, double& x, double& y, double& z) const;
  double temperature(std::size_t c) const { return t_[c]; }
  const std::vector<double>& temperatures() const { return t_; }
  /// Heat (J) given to cell c during the coming step (negative: drawn from it).
  void deposit(std::size_t c, double joules);
  /// Advances by dt, the deposits entering evenly over it; returns the number of sub-steps.
  int step(double dt);
  /// Largest stable explicit step ρ c Δx_min² / (6k) (s).
  double stable_step() const { return stable_; }
  const SubstrateLedger& ledger() const { return ledger_; }
  const SubstrateParameters& parameters() const { return p_; }

  void serialize(BinaryWriter& w) const;
  /// Restores a checkpoint written by serialize() of a substrate with the same parameters.
  void restore(BinaryReader& r);

 private:
  SubstrateParameters p_;
  std::size_t nx_ = 1, ny_ = 1, nz_ = 1;
  double dx_ = 0.0, dy_ = 0.0, dz_ = 0.0, capacity_ = 0.0, stable_ = 0.0;
  std::vector<double> t_, next_, pending_;
  SubstrateLedger ledger_;
};

}  // namespace slmsim::dem
