#pragma once
// Contact part: the normal elastic force. Hertz (thesis eq. 20), optionally with cohesion: JKR
// (Johnson, Kendall & Roberts 1971) with its range and hysteresis, or DMT (Derjaguin, Muller &
// Toporov 1975); docs/dem_contact.md, "Cohesion". The plain law uses the Hertz functions (packed
// and scalar lanes); cohesion runs on the history path.
#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/dem/contact_part.hpp"

namespace slmsim::dem::law {

enum class Cohesion : int { none = 0, dmt = 1, jkr = 2 };

struct NormalPart {
  struct Parameters {
    bool clip_attractive = false;  // clip a net attractive normal force to zero
    Cohesion cohesion = Cohesion::none;
    double work_of_adhesion = 0.0;        // w in J/m² (= 2γ for two surfaces of energy γ), pairs
    double wall_work_of_adhesion = -1.0;  // w against walls; negative: work_of_adhesion
  };
  struct Coefficients {
    bool clip_attractive = false;  // clip a net attractive normal force to zero
  };
  struct HistoryCoefficients {
    Cohesion cohesion = Cohesion::none;
    bool any() const { return cohesion != Cohesion::none; }
  };

  // clang-format off
  // The metal default w = 2 × 0.1 mJ/m²: twice the effective surface energy calibrated by Meier et al. (2019).
  template <class P>
  static std::vector<ContactKey> keys() { return {
        {.part = "cohesion", .key = "cohesion", .type = KeyType::choice, .keyword_fallback = "none", .metal_keyword_fallback = "jkr", .keywords = {{"none", "no cohesion"}, {"jkr", "JKR adhesion, pull-off 3/2 pi w R*, hysteresis"}, {"dmt", "DMT adhesion, constant 2 pi w R* while touching"}}, .set = [](P& p, const std::string& v) { p.cohesion = v == "jkr" ? Cohesion::jkr : v == "dmt" ? Cohesion::dmt : Cohesion::none; }, .docs_default = "`\"none\"`", .docs = "`none`, `jkr` or `dmt` adhesion"},
        {.part = "cohesion", .key = "work_of_adhesion", .type = KeyType::non_negative, .unit = "J/m² (w = 2γ)", .fallback = 0.0, .metal_fallback = 2e-4, .mode = "cohesion", .valid_with = {"jkr", "dmt"}, .number = &P::work_of_adhesion, .docs_default = "`0`", .docs = "w in J/m² (w = 2γ for a surface energy γ), particle–particle"},
        {.part = "cohesion", .key = "wall_work_of_adhesion", .type = KeyType::non_negative, .unit = "J/m²", .computed = [](const P& p) { return p.work_of_adhesion; }, .mode = "cohesion", .valid_with = {"jkr", "dmt"}, .number = &P::wall_work_of_adhesion, .docs_default = "`work_of_adhesion`", .docs = "w in J/m², particle–wall"},
        {.part = "cohesion", .key = "clip_attractive", .type = KeyType::boolean, .flag = &P::clip_attractive, .check = [](const P& p, double v) { return std::string(v != 0.0 && p.cohesion != Cohesion::none ? "clip_attractive = true cannot be combined with cohesion" : ""); }, .docs_default = "`false`", .docs = "clip a net attractive normal force to zero"},
  }; }
  // clang-format on

  template <class P>
  static void configure(const P& p, Coefficients& c, HistoryCoefficients& h) {
    c.clip_attractive = p.clip_attractive;
    require(p.work_of_adhesion >= 0.0, "contact: work of adhesion must not be negative");
    require(p.cohesion == Cohesion::none || !p.clip_attractive,
            "contact: clip_attractive cannot be combined with cohesion");
    h.cohesion = p.cohesion;
  }
};

/// Hertz contact radius a = √(R* δ).
inline double hertz_contact_radius(double reff, double overlap) { return std::sqrt(reff * overlap); }

/// Hertz normal spring (eq. 20): (4/3) E* √R* δ^{3/2} = (4/3) E* a δ.
inline double hertz_elastic_force(double eeff, double contact_radius, double overlap) {
  return (4.0 / 3.0) * eeff * contact_radius * overlap;
}

/// Normal force F_n = elastic + d δ̇ (δ̇ > 0 while approaching), clipped at 0 where asked.
inline double normal_force(const NormalPart::Coefficients& c, double elastic, double damping,
                           double overlap_rate) {
  const double normal = elastic + damping * overlap_rate;
  const double clip = c.clip_attractive ? 0.0 : -HUGE_VAL;
  return normal < clip ? 0.0 : normal;
}

/// JKR: the critical contact radius a_c = (π w R*²/(8E*))^{1/3} where dδ/da = 0, and the
/// pull-off overlap δ_c = −3 a_c²/R* (< 0) at which a receding contact breaks.
inline double jkr_pulloff_overlap(double w, double reff, double eeff) {
  const double ac = std::cbrt(kPi * w * reff * reff / (8.0 * eeff));
  return -3.0 * ac * ac / reff;
}

/// JKR contact radius a(δ) on the stable branch (a > a_c): the root of
/// δ = a²/R* − √(2π w a/E*). Newton's method in u = √a on f(u) = u⁴/R* − c u − δ,
/// c = √(2π w/E*). f is convex, and increasing on the stable branch u > u_c = √a_c (f'(u_c) = 0), so
/// from a start right of the root the iterates decrease monotonically onto it, and from a start on
/// the stable branch left of it one Newton step lands right of it. The start: the contact radius
/// `previous` of the last step where given (> 0; the root moves little in a step, so 2-3 iterations
/// instead of 5-6 and no cube root: docs/dem_contact.md, "Cost per contact"), else (or where f' ≤ 0
/// there) u₀ = max((2cR*)^{1/3}, (2R*|δ|)^{1/4}), where f(u₀) ≥ 0.
inline double jkr_contact_radius(double w, double reff, double eeff, double overlap, double previous = 0.0) {
  const double c = std::sqrt(2.0 * kPi * w / eeff);
  const auto cold = [&] {
    return std::fmax(std::cbrt(2.0 * c * reff), std::sqrt(std::sqrt(2.0 * reff * std::fabs(overlap))));
  };
  double u = std::sqrt(previous);
  const double u3 = u * u * u;
  if (!(previous > 0.0 && 4.0 * u3 / reff - c > 0.0)) {
    u = cold();
  } else if (const double f = u3 * u / reff - c * u - overlap; f < 0.0) {
    // Left of the root: one step to its right. Near the fold (f' → 0, a contact about to break that
    // approaches again) that step may overshoot far, and the descent would be slow: the cold start then.
    const double next = u - f / (4.0 * u3 / reff - c);
    u = next < 2.0 * u ? next : cold();
  }
  for (int k = 0; k < 60; ++k) {
    const double u3 = u * u * u;
    const double f = u3 * u / reff - c * u - overlap;
    const double step = f / (4.0 * u3 / reff - c);
    u -= step;
    // Exact arithmetic gives steps > 0 down to the root. Newton converges quadratically: after a step
    // below 1e-8 u the error left is about (f''/2f') step² ≈ 1e-16 u, so stop there (or where rounding
    // ends the descent).
    if (!(step > 1e-8 * u)) break;
  }
  return u * u;
}

/// JKR normal force (repulsive positive) at contact radius a: 4E*a³/(3R*) − √(8π w E* a³).
inline double jkr_force(double w, double reff, double eeff, double a) {
  const double a3 = a * a * a;
  return 4.0 * eeff * a3 / (3.0 * reff) - std::sqrt(8.0 * kPi * w * eeff * a3);
}

/// The range of the contact beyond touching (m, ≥ 0): |δ_c| for JKR, 0 otherwise.
inline double cohesion_range(const NormalPart::HistoryCoefficients& h, double w, double reff, double eeff) {
  return h.cohesion == Cohesion::jkr && w > 0.0 ? -jkr_pulloff_overlap(w, reff, eeff) : 0.0;
}

/// The normal elastic part of the history law at overlap δ (negative within the JKR range, `range`
/// = cohesion_range(), |δ_c| for JKR): whether the pair is in contact (h.contact: established before,
/// for JKR's hysteresis; reset where not), its contact radius a (kept in h.contact: JKR's next start),
/// elastic force and pull-off force (0 without cohesion).
struct NormalElastic {
  double a, elastic, pulloff;
};
inline bool normal_elastic_history(const NormalPart::HistoryCoefficients& hc, double w, double range,
                                   double reff, double eeff, double overlap, PairHistory& h,
                                   NormalElastic& out) {
  if (hc.cohesion == Cohesion::jkr && w > 0.0) {
    const bool touching = overlap > 0.0 || (h.contact != 0.0 && overlap > -range);
    if (!touching) {
      h = PairHistory{};
      return false;
    }
    const double a = jkr_contact_radius(w, reff, eeff, overlap, h.contact);
    out = {a, jkr_force(w, reff, eeff, a), 1.5 * kPi * w * reff};
  } else {
    if (!(overlap > 0.0)) {
      h = PairHistory{};
      return false;
    }
    const double a = hertz_contact_radius(reff, overlap);
    out = {a, hertz_elastic_force(eeff, a, overlap), 0.0};
    if (hc.cohesion == Cohesion::dmt) {
      out.pulloff = 2.0 * kPi * w * reff;
      out.elastic -= out.pulloff;
    }
  }
  h.contact = out.a;
  return true;
}

}  // namespace slmsim::dem::law
