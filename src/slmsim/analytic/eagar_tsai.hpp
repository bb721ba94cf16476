#pragma once
// Quasi-steady temperature of a Gaussian surface heat source moving at constant speed over a
// semi-infinite body with constant properties and an adiabatic surface (Eagar & Tsai 1983, Weld. J.
// 62:346; docs/plate_track.md), and the melt pool it makes.
//
// Source: q(x, y) = P/(2πσ²) exp(−(x² + y²)/(2σ²)) (W/m², P the absorbed power), moving in +x at
// speed v. In the frame of the beam centre (ξ = x − v t, y, z ≥ 0 depth below the surface):
//
//   T − T₀ = P/(π ρc √(4πα)) ∫₀^∞ t^{-1/2}/(2αt + σ²) exp(−[(ξ + vt)² + y²]/(4αt + 2σ²) − z²/(4αt)) dt
//
// (the instantaneous surface point source, doubled by the adiabatic surface, convolved with the
// Gaussian and summed over the past positions of the beam). Evaluated with t = s² (which removes the
// t^{-1/2} endpoint singularity) on [0, s_c] and s = s_c/u on [s_c, ∞) (u ∈ (0, 1]; the integrand
// stays finite at u → 0 even for v = 0), s_c² a time at which the integrand is large, each part by
// adaptive Gauss–Kronrod (7/15) bisection until the summed error estimates fall below
// relative_tolerance × |I| (the estimate is returned). Limits (tests): σ → 0 gives Rosenthal's point
// source P/(2πkR) exp(−v(R + ξ)/(2α)); v → 0 on the axis gives the stationary Gaussian
// P/(2√(2π) kσ) erfcx(z/(√2 σ)).
// Units: SI (W, m, m/s, W/(m K), m²/s, K).
#include <cstddef>
#include <limits>

#include "slmsim/analytic/melt_pool.hpp"

namespace slmsim::analytic {

struct EagarTsaiParameters {
  double power = 0.0;         // absorbed power P (W)
  double speed = 0.0;         // v (m/s), ≥ 0
  double sigma = 0.0;         // σ (m) of the Gaussian (1/e² radius 2σ); 0: a point source
  double conductivity = 0.0;  // k (W/(m K))
  double diffusivity = 0.0;   // α = k/(ρ c) (m²/s)
  double ambient = 300.0;     // T₀ (K)
  // Time since the beam was switched on (s), the upper limit of the integral; infinite: the steady
  // state. The beam started at ξ = −v·duration from where it is now, on a body at T₀.
  double duration = std::numeric_limits<double>::infinity();
};

struct QuadratureResult {
  double value = 0.0;
  double error = 0.0;  // summed Gauss–Kronrod error estimates (same units as value)
  int intervals = 0;
  bool converged = false;
};

/// T(ξ, y, z) (K); depth z ≥ 0. relative_tolerance bounds the quadrature's estimated error.
double eagar_tsai_temperature(const EagarTsaiParameters& p, double xi, double y, double z,
                              double relative_tolerance = 1e-10, QuadratureResult* report = nullptr);

/// Rosenthal's moving point source on a semi-infinite body (the σ → 0 limit), R > 0.
double rosenthal_temperature(const EagarTsaiParameters& p, double xi, double y, double z);
/// Steady stationary Gaussian source on the axis at depth z (the v → 0 limit).
double stationary_gaussian_axis_temperature(const EagarTsaiParameters& p, double z);

/// The steady melt pool for a melting temperature: the surface axis y = z = 0 crosses it at
/// `front` and `rear` (length = front − rear), the width is 2 max_ξ y_m(ξ) (surface, z = 0) and the
/// depth max_ξ z_m(ξ) (on y = 0), each y_m, z_m a root of T = T_m, the maxima over ξ by sampling and
/// golden-section refinement. All zero (melted = false) if the peak stays below T_m.
struct MeltPool {
  bool melted = false;
  PoolExtent extent;                             // in ξ (melt_pool.hpp)
  double peak_temperature = 0.0, peak_at = 0.0;  // largest T on the axis and its ξ
};
/// length_tolerance: absolute accuracy of the roots and maximisers (m; default σ·1e-7 or 1e-12 m).
MeltPool eagar_tsai_melt_pool(const EagarTsaiParameters& p, double melting_temperature,
                              double length_tolerance = 0.0);

}  // namespace slmsim::analytic
