#pragma once
// Contact part: rolling resistance against the relative rolling rotation ω_r = (ω_i − ω_j)_t,
// limited to μ_r R* · load: `constant_torque` and `epsd` (Ai, Chen, Rotter & Ooi 2011, models A
// and C; docs/dem_contact.md, "Rolling resistance"). History path only.
#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/dem/contact_part.hpp"

namespace slmsim::dem::law {

enum class Rolling : int { none = 0, constant_torque = 1, epsd = 2 };

struct RollingPart {
  struct Parameters {
    Rolling rolling = Rolling::none;
    double rolling_friction = 0.0;           // μ_r (dimensionless)
    double rolling_stiffness_factor = 2.25;  // EPSD: k_r = factor μ_r² k_n R*² (Ai et al. 2011)
    double rolling_damping_ratio = 0.3;      // EPSD: η_r
  };
  struct Coefficients {};
  struct HistoryCoefficients {
    Rolling rolling = Rolling::none;
    double rolling_friction = 0.0;          // μ_r (dimensionless): limit torque μ_r R* F_n
    double rolling_stiffness_factor = 0.0;  // EPSD: k_r = factor · μ_r² · k_n · R*²
    double rolling_damping_ratio = 0.0;     // EPSD: C_r = η_r · 2 √(I_r k_r), I_r = 1.4 m* R*²
    bool any() const { return rolling != Rolling::none; }
  };

  // clang-format off
  template <class P>
  static std::vector<ContactKey> keys() { return {
        {.part = "rolling", .key = "rolling", .type = KeyType::choice, .keyword_fallback = "none", .metal_keyword_fallback = "epsd", .keywords = {{"none", "no rolling resistance"}, {"constant_torque", "torque mu_r R* F_n against the rolling rotation"}, {"epsd", "elastic-plastic spring-dashpot torque (Ai et al. 2011)"}}, .set = [](P& p, const std::string& v) { p.rolling = v == "epsd" ? Rolling::epsd : v == "constant_torque" ? Rolling::constant_torque : Rolling::none; }, .docs_default = "`\"none\"`", .docs = "`none`, `constant_torque` or `epsd` rolling resistance"},
        {.part = "rolling", .key = "rolling_friction", .type = KeyType::non_negative, .unit = "(μ_r, dimensionless)", .fallback = 0.1, .metal_fallback = 0.05, .mode = "rolling", .valid_with = {"constant_torque", "epsd"}, .number = &P::rolling_friction, .docs_default = "`0.1`", .docs = "μ_r (dimensionless): limit torque μ_r R* F_n"},
        {.part = "rolling", .key = "rolling_stiffness_factor", .type = KeyType::positive, .unit = "(k_r = factor μ_r² k_n R*²)", .fallback = 2.25, .metal_fallback = 2.25, .mode = "rolling", .valid_with = {"epsd"}, .number = &P::rolling_stiffness_factor, .docs_default = "`2.25`", .docs = "`epsd`: k_r = factor · μ_r² k_n R*²"},
        {.part = "rolling", .key = "rolling_damping_ratio", .type = KeyType::non_negative, .unit = "(η_r, dimensionless)", .fallback = 0.3, .metal_fallback = 0.3, .mode = "rolling", .valid_with = {"epsd"}, .number = &P::rolling_damping_ratio, .docs_default = "`0.3`", .docs = "`epsd`: η_r of the rolling dashpot"},
  }; }
  // clang-format on

  template <class P>
  static void configure(const P& p, Coefficients&, HistoryCoefficients& h) {
    h.rolling = p.rolling;
    require(p.rolling_friction >= 0.0, "contact: rolling friction must not be negative");
    require(p.rolling_stiffness_factor > 0.0, "contact: rolling stiffness factor must be positive");
    require(p.rolling_damping_ratio >= 0.0, "contact: rolling damping ratio must not be negative");
    h.rolling_friction = p.rolling_friction;
    h.rolling_stiffness_factor = p.rolling_stiffness_factor;
    h.rolling_damping_ratio = p.rolling_damping_ratio;
  }
};

/// The rolling torque on i (−M on j) for the relative angular velocity (ox, oy, oz) = ω_i − ω_j at
/// a contact of normal n, contact radius a and normal load `load`; EPSD advances h.rolling by Δt.
inline Vector rolling_torque(const RollingPart::HistoryCoefficients& hc, const Geometry& g, double ox,
                             double oy, double oz, double reff, double eeff, double meff, double a,
                             double load, double dt, PairHistory& h) {
  const double nx = g.nx, ny = g.ny, nz = g.nz;
  const double on = ox * nx + oy * ny + oz * nz;
  const double rx = ox - on * nx, ry = oy - on * ny, rz = oz - on * nz;
  const double limit = hc.rolling_friction * reff * load;
  double mx, my, mz;
  if (hc.rolling == Rolling::constant_torque) {
    const double rn = std::sqrt(rx * rx + ry * ry + rz * rz);
    const double s = rn > 0.0 ? -limit / rn : 0.0;
    mx = rx * s, my = ry * s, mz = rz * s;
  } else {  // EPSD: elastic spring up to the limit torque, damped while elastic
    const double kn = 2.0 * eeff * a;
    const double kr =
        hc.rolling_stiffness_factor * hc.rolling_friction * hc.rolling_friction * kn * reff * reff;
    double* th = h.rolling;
    rotate_into_plane(th, nx, ny, nz);
    th[0] += rx * dt, th[1] += ry * dt, th[2] += rz * dt;
    mx = -kr * th[0], my = -kr * th[1], mz = -kr * th[2];
    const double mk = std::sqrt(mx * mx + my * my + mz * mz);
    if (mk > limit) {  // fully mobilised: the limit torque, no damping (Ai et al. 2011, f = 0)
      const double f = limit / mk;
      mx *= f, my *= f, mz *= f;
      th[0] = -mx / kr, th[1] = -my / kr, th[2] = -mz / kr;
    } else {
      const double cr = hc.rolling_damping_ratio * 2.0 * std::sqrt(1.4 * meff * reff * reff * kr);
      mx -= cr * rx, my -= cr * ry, mz -= cr * rz;
    }
  }
  return {mx, my, mz};
}

}  // namespace slmsim::dem::law
