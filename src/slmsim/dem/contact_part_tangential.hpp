#pragma once
// Contact part: the tangential force. `viscous` (thesis eq. 25–28, no history): the friction-limited
// viscous force F_t = −min(γ_t |v_t|, μ |F_n|) v_t/|v_t|; `linear_spring` and `mindlin`: a spring ξ
// in the history slot, Coulomb-limited (docs/dem_contact.md, "Tangential force").
#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/dem/contact_part.hpp"

namespace slmsim::dem::law {

enum class Tangential : int { viscous = 0, linear_spring = 1, mindlin = 2 };

struct TangentialPart {
  struct Parameters {
    double friction = 0.5;                  // μ
    double tangential_damping_ratio = 1.0;  // γ_t = ratio · d_n (if tangential_damping < 0)
    double tangential_damping = -1.0;       // γ_t in kg/s; negative: use the ratio
    bool rotation_in_relative_velocity = true;
    Tangential tangential = Tangential::viscous;
    double tangential_stiffness = 0.0;         // k_t in N/m (linear spring)
    double tangential_stiffness_ratio = -1.0;  // κ = k_t/(2E*a) (Mindlin); negative: 2(1−ν)/(2−ν)
    double poisson_ratio = 0.3;                // ν of Mindlin's default ratio (set from the material)
  };
  struct Coefficients {
    double rotation_factor = 1.0;       // 1: rotation enters the relative velocity at the contact, 0: not
    double friction = 0.0;              // μ
    double tangential_ratio = 0.0;      // γ_t = ratio · d_n where tangential_absolute < 0
    double tangential_absolute = -1.0;  // γ_t in kg/s, negative: use the ratio
  };
  struct HistoryCoefficients {
    Tangential tangential = Tangential::viscous;
    double tangential_stiffness = 0.0;        // k_t in N/m (linear spring)
    double tangential_stiffness_ratio = 0.0;  // κ: k_t = κ · 2E*a (Mindlin)
    bool any() const { return tangential != Tangential::viscous; }
  };

  // clang-format off
  template <class P>
  static std::vector<ContactKey> keys() { return {
        {.part = "tangential", .key = "friction", .type = KeyType::non_negative, .unit = "(Coulomb coefficient μ)", .fallback = 0.5, .metal_fallback = 0.4, .number = &P::friction, .docs_default = "`0.5`", .docs = "Coulomb coefficient μ of the tangential force"},
        {.part = "tangential", .key = "tangential_damping", .type = KeyType::optional_number, .unit = "γ_t in kg/s", .number = &P::tangential_damping, .check = [](const P&, double v) { return std::string(v < 0 ? "must not be negative (kg/s)" : ""); }, .docs_default = "—", .docs = "γ_t in kg/s (replaces the ratio when given)"},
        {.part = "tangential", .key = "tangential_damping_ratio", .type = KeyType::non_negative, .unit = "(factor on the normal damping)", .fallback = 1.0, .metal_fallback = 1.0, .unless = "tangential_damping", .number = &P::tangential_damping_ratio, .docs_default = "`1.0`", .docs = "γ_t as a multiple of the normal damping coefficient d(δ)"},
        {.part = "tangential", .key = "tangential_velocity", .type = KeyType::choice, .keyword_fallback = "contact_point", .metal_keyword_fallback = "contact_point", .keywords = {{"contact_point", "friction-limited viscous force from the contact-point velocity incl. rotation"}, {"translational", "the thesis's variant: translational relative velocity only (eq. 28-30)"}}, .set = [](P& p, const std::string& v) { p.rotation_in_relative_velocity = v == "contact_point"; }, .docs_default = "`\"contact_point\"`", .docs = "relative velocity at the contact point incl. rotation, or `translational` (thesis eq. 28)"},
        {.part = "tangential", .key = "tangential", .type = KeyType::choice, .keyword_fallback = "viscous", .metal_keyword_fallback = "mindlin", .keywords = {{"viscous", "no spring: the viscous regularised Coulomb force"}, {"linear_spring", "spring k_t xi with history + viscous part, Coulomb-limited (docs/dem_contact.md)"}, {"mindlin", "spring k_t = kappa 2 E* a (Mindlin) with history"}}, .set = [](P& p, const std::string& v) { p.tangential = v == "linear_spring" ? Tangential::linear_spring : v == "mindlin" ? Tangential::mindlin : Tangential::viscous; }, .docs_default = "`\"viscous\"`", .docs = "`viscous` (no spring), `linear_spring` or `mindlin`: a tangential spring with history, Coulomb-limited (docs/dem_contact.md)"},
        {.part = "tangential", .key = "tangential_stiffness", .type = KeyType::positive, .unit = "N/m", .fallback = 1.0, .metal_fallback = 1.0, .mode = "tangential", .valid_with = {"linear_spring"}, .needed_message = "tangential = \"linear_spring\" needs tangential_stiffness (N/m)", .number = &P::tangential_stiffness, .docs_default = "—", .docs = "`linear_spring`: k_t in N/m (required)"},
        {.part = "tangential", .key = "tangential_stiffness_ratio", .type = KeyType::positive, .unit = "(k_t / (2 E* a); Mindlin: 2(1 − ν)/(2 − ν))", .computed = [](const P& p) { return 2.0 * (1.0 - p.poisson_ratio) / (2.0 - p.poisson_ratio); }, .mode = "tangential", .valid_with = {"mindlin"}, .number = &P::tangential_stiffness_ratio, .docs_default = "2(1 − ν)/(2 − ν)", .docs = "`mindlin`: κ = k_t/(2E*a), from the material's ν by default"},
  }; }
  // clang-format on

  template <class P>
  static void configure(const P& p, Coefficients& c, HistoryCoefficients& h) {
    require(p.friction >= 0.0, "contact: friction coefficient must not be negative");
    require(p.tangential_damping_ratio >= 0.0, "contact: tangential damping ratio must not be negative");
    c.rotation_factor = p.rotation_in_relative_velocity ? 1.0 : 0.0;
    c.friction = p.friction;
    c.tangential_ratio = p.tangential_damping_ratio;
    c.tangential_absolute = p.tangential_damping;
    h.tangential = p.tangential;
    if (p.tangential == Tangential::linear_spring)
      require(p.tangential_stiffness > 0.0, "contact: a linear tangential spring needs a positive stiffness");
    h.tangential_stiffness = p.tangential_stiffness;
    require(p.poisson_ratio > -1.0 && p.poisson_ratio < 0.5, "contact: Poisson ratio must be in (-1, 0.5)");
    h.tangential_stiffness_ratio = p.tangential_stiffness_ratio >= 0.0
                                       ? p.tangential_stiffness_ratio
                                       : 2.0 * (1.0 - p.poisson_ratio) / (2.0 - p.poisson_ratio);
    if (p.tangential == Tangential::mindlin)
      require(h.tangential_stiffness_ratio > 0.0, "contact: the Mindlin stiffness ratio must be positive");
  }
};

/// γ_t from the normal damping coefficient d: the given kg/s, else ratio · d.
inline double tangential_gamma(const TangentialPart::Coefficients& c, double damping) {
  return c.tangential_absolute >= 0.0 ? c.tangential_absolute : c.tangential_ratio * damping;
}

/// Tangential force (eq. 25–28): F_t = −min(γ_t |v_t|, μ |F_n|) v_t/|v_t|, and 0 where |v_t| = 0.
/// v_t is the tangential relative velocity at the contact point; γ_t from the normal damping d.
inline Vector tangential_force(const TangentialPart::Coefficients& c, double vtx, double vty, double vtz,
                               double normal, double damping) {
  const double vt_norm = std::sqrt(vtx * vtx + vty * vty + vtz * vtz);
  const double gamma = tangential_gamma(c, damping);
  const double viscous = gamma * vt_norm, limit = c.friction * std::fabs(normal);
  const double magnitude = viscous < limit ? viscous : limit;
  const double safe_norm = vt_norm > 0.0 ? vt_norm : 1.0;
  const double scale = vt_norm > 0.0 ? -magnitude / safe_norm : 0.0;
  return {vtx * scale, vty * scale, vtz * scale};
}

/// The tangential relative velocity at the contact point, v_t = v_c − (v_c·n) n with
/// v_c = v_r − (l_i ω_i + l_j ω_j) × n (rotation_factor 0 drops the ω term).
inline Vector tangential_velocity(const TangentialPart::Coefficients& c, const Geometry& g, double vrx,
                                  double vry, double vrz, double wix, double wiy, double wiz, double wjx,
                                  double wjy, double wjz) {
  const double nx = g.nx, ny = g.ny, nz = g.nz, lever_i = g.lever_i, lever_j = g.lever_j;
  const double sx = (lever_i * wix + lever_j * wjx) * c.rotation_factor;
  const double sy = (lever_i * wiy + lever_j * wjy) * c.rotation_factor;
  const double sz = (lever_i * wiz + lever_j * wjz) * c.rotation_factor;
  const double vcx = vrx - (sy * nz - sz * ny);
  const double vcy = vry - (sz * nx - sx * nz);
  const double vcz = vrz - (sx * ny - sy * nx);
  const double vcn = vcx * nx + vcy * ny + vcz * nz;
  return {vcx - vcn * nx, vcy - vcn * ny, vcz - vcn * nz};
}

/// The tangential force with history (scalar path): viscous (as tangential_force on the load), or the
/// spring ξ (h.tangential) rotated into the tangent plane, advanced by v_t Δt, F_t = −k_t ξ − γ_t v_t,
/// set back onto the Coulomb cone μ·load when sliding. `kt` receives k_t (0 for viscous).
inline Vector tangential_force_history(const TangentialPart::Coefficients& c,
                                       const TangentialPart::HistoryCoefficients& hc, const Geometry& g,
                                       const Vector& vt, double eeff, double a, double load, double damping,
                                       double gamma, double dt, PairHistory& h, double& kt) {
  const double vtx = vt.x, vty = vt.y, vtz = vt.z;
  if (hc.tangential == Tangential::viscous) {
    kt = 0.0;
    return tangential_force(c, vtx, vty, vtz, load, damping);
  }
  kt = hc.tangential == Tangential::linear_spring ? hc.tangential_stiffness
                                                  : hc.tangential_stiffness_ratio * 2.0 * eeff * a;
  double* xi = h.tangential;
  rotate_into_plane(xi, g.nx, g.ny, g.nz);
  xi[0] += vtx * dt, xi[1] += vty * dt, xi[2] += vtz * dt;
  Vector ft{-kt * xi[0] - gamma * vtx, -kt * xi[1] - gamma * vty, -kt * xi[2] - gamma * vtz};
  const double trial = std::sqrt(ft.x * ft.x + ft.y * ft.y + ft.z * ft.z), limit = c.friction * load;
  if (trial > limit) {  // sliding: the force on the Coulomb cone, the spring stretched to match
    const double f = limit / trial;
    ft = {ft.x * f, ft.y * f, ft.z * f};
    xi[0] = -(ft.x + gamma * vtx) / kt, xi[1] = -(ft.y + gamma * vty) / kt,
    xi[2] = -(ft.z + gamma * vtz) / kt;
  }
  return ft;
}

}  // namespace slmsim::dem::law
