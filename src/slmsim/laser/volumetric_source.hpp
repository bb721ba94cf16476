#pragma once
// Volumetric Gaussian Beer–Lambert heat source (thesis §2.1, eq. 5–10; docs/reference.md §2).
//
//   r(r, z) = α P · I_z(z) · I_r(r)                                       [W/m³]   (eq. 5, 6)
//   I_z(z)  = e^{-βz} / ((1/β)(1 − e^{-βD}))   for 0 ≤ z ≤ D, else 0       [1/m]    (eq. 7)
//   β       = 3(1 − ε) / (2 ε D)                                          [1/m]    (eq. 8)
//   I_r(r)  = e^{-2r²/R²} / ((π R²/2)(1 − e^{-2}))  for r ≤ R, else 0      [1/m²]   (eq. 9)
//             (top-hat beams: I_r = 1/(πR²))
// z is the depth of an absorber's centre below the local bed surface, r its distance to the
// beam axis. Deposited power per absorber: H_i = r_i · V_i [W].
//
// Volume correction (eq. 10, after Chiumenti et al.): the discretised points do not fill the
// heat-affected zone, so Σ r_i V_i ≠ αP. The corrected source rescales all r_i by one factor
// so that Σ H_i = αP · f_cov exactly, where f_cov ∈ [0, 1] is the fraction of the beam's
// power (∫ I_r dA) that falls on columns where the surface function reports a body. With the
// beam fully on the body f_cov = 1 and the deposit is αP to rounding; half off an edge, about
// αP/2 (no concentration of the whole power on a few edge particles).
//
// Decision: the thesis uses the symbol D both for the penetration depth in eq. 7 and in eq. 8;
// Gusarov's β uses the particle diameter. Both are accepted: `extinction_length` (D in eq. 8)
// defaults to the penetration depth; `extinction_coefficient` > 0 overrides β directly.
// The depth is measured along z, so the beam must point along −z (checked).
#include <cstddef>
#include <span>
#include <vector>

#include "slmsim/laser/beam.hpp"
#include "slmsim/laser/geometry.hpp"

namespace slmsim::laser {

/// Thesis eq. 8: β = 3(1 − ε)/(2 ε D) (1/m).
double extinction_coefficient(double porosity, double length);
/// Thesis eq. 7: normalised Beer–Lambert depth density on [0, D] (1/m).
double depth_density(double depth, double beta, double penetration_depth);

/// Height of the bed surface z_s(x, y) (m): a plane, or the highest sphere top in a column grid.
class SurfaceHeight {
 public:
  static SurfaceHeight plane(double height);
  /// Column grid with square cells of `cell_size` (0: the mean absorber radius) over the
  /// absorbers' xy extent; a cell's height is the highest sphere surface above its centre
  /// (a sphere always marks the cell holding its own centre with z + r). Pin holes (an empty
  /// cell with ≥ 5 of 8 covered neighbours) are closed with the highest neighbour, twice.
  static SurfaceHeight from_absorbers(const AbsorberView& absorbers, double cell_size = 0.0);

  /// z_s(x, y); -infinity where no body lies below (outside the grid or an empty column).
  double at(double x, double y) const;
  bool covered(double x, double y) const;
  bool is_plane() const { return nx_ == 0; }

 private:
  double plane_height_ = 0.0;
  double x0_ = 0.0, y0_ = 0.0, cell_ = 1.0;
  int nx_ = 0, ny_ = 0;
  std::vector<double> heights_;
};

struct BeerLambertParameters {
  double absorptivity = 0.0;            // α (−)
  double porosity = 0.4;                // ε in (0, 1)
  double penetration_depth = 0.0;       // D (m): depth of the heat-affected zone, eq. 7
  double extinction_length = 0.0;       // D in eq. 8 (m); 0: = penetration_depth (thesis)
  double extinction_coefficient = 0.0;  // β (1/m); > 0 overrides eq. 8
  bool volume_correction = true;        // eq. 10
};

struct VolumetricDeposit {
  double emitted_power = 0.0;      // P (W)
  double target_power = 0.0;       // α P f_cov (W): what a corrected source deposits
  double uncorrected_power = 0.0;  // Σ r_i V_i before correction (W)
  double deposited_power = 0.0;    // Σ H_i (W), summed in absorber order
  double correction_factor = 1.0;  // eq. 10 factor applied (1 when uncorrected)
  double coverage = 0.0;           // f_cov
  std::size_t heated_count = 0;    // absorbers with H_i > 0
};

class VolumetricSource {
 public:
  explicit VolumetricSource(BeerLambertParameters parameters);
  const BeerLambertParameters& parameters() const { return parameters_; }
  double beta() const { return beta_; }

  /// Power density r at depth z below the surface and distance r to the axis (W/m³, eq. 5).
  double power_density(const BeamState& beam, double radial_distance, double depth) const;

  /// Writes H_i (W) for every absorber into `power_out` (overwritten; size = absorbers).
  VolumetricDeposit evaluate(const BeamState& beam, const AbsorberView& absorbers,
                             const SurfaceHeight& surface, std::span<double> power_out) const;

  /// f_cov: fraction of ∫ I_r dA over the beam disc lying above covered columns
  /// (polar quadrature, 24 rings × 48 sectors; exactly 1 when every sample is covered).
  static double coverage(const BeamState& beam, const SurfaceHeight& surface);

 private:
  BeerLambertParameters parameters_;
  double beta_ = 0.0;
};

}  // namespace slmsim::laser
