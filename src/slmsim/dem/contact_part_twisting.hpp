#pragma once
// Contact part: twisting resistance (Marshall 2009, J. Comput. Phys. 228, 1541–1561, as LAMMPS's
// `twisting marshall`): k_tw = ½ k_t a², γ_tw = ½ γ_t a², limited to ⅔ a μ·load (docs/dem_contact.md).
// Needs a tangential spring; history path only.
#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/dem/contact_part.hpp"
#include "slmsim/dem/contact_part_tangential.hpp"

namespace slmsim::dem::law {

struct TwistingPart {
  struct Parameters {
    bool twisting = false;  // twisting resistance (needs a tangential spring)
  };
  struct Coefficients {};
  struct HistoryCoefficients {
    bool twisting = false;
    bool any() const { return twisting; }
  };

  // clang-format off
  template <class P>
  static std::vector<ContactKey> keys() { return {
        {.part = "rolling", .key = "twisting", .type = KeyType::boolean, .flag = &P::twisting, .check = [](const P& p, double v) { return std::string(v != 0.0 && p.tangential == Tangential::viscous ? "twisting resistance needs tangential = \"linear_spring\" or \"mindlin\"" : ""); }, .docs_default = "`false`", .docs = "twisting resistance (Marshall 2009; needs a tangential spring)"},
  }; }
  // clang-format on

  template <class P>
  static void configure(const P& p, Coefficients&, HistoryCoefficients& h) {
    require(!p.twisting || p.tangential != Tangential::viscous,
            "contact: twisting resistance needs a tangential spring (linear_spring or mindlin)");
    h.twisting = p.twisting;
  }
};

/// The twisting torque M (on i along n; −M n on j) for the spin Ω = (ω_i − ω_j)·n, with the tangential
/// spring's k_t and γ_t, contact radius a, friction μ and load; advances h.twist by Ω Δt.
inline double twisting_torque(const Geometry& g, double ox, double oy, double oz, double kt, double gamma,
                              double a, double friction, double load, double dt, PairHistory& h) {
  const double spin = ox * g.nx + oy * g.ny + oz * g.nz;
  const double ktw = 0.5 * kt * a * a, gtw = 0.5 * gamma * a * a, limit = 2.0 / 3.0 * a * friction * load;
  h.twist += spin * dt;
  double m = -ktw * h.twist - gtw * spin;
  if (std::fabs(m) > limit) {
    m = m > 0.0 ? limit : -limit;
    h.twist = -(m + gtw * spin) / ktw;
  }
  return m;
}

}  // namespace slmsim::dem::law
