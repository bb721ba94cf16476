#pragma once
// Contact part: the normal damping (thesis eq. 22 corrected, or Tsuji et al. 1992 from a target
// restitution; docs/theory.md, docs/reference.md §3.3). Both are d = C √(E* m* a), C fixed per model.
#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/dem/contact_part.hpp"

namespace slmsim::dem {

enum class DampingModel { none, thesis, tsuji };

/// Tsuji et al. damping factor α(e) (Marshall 2009 eq. 53).
inline double tsuji_alpha(double restitution) {
  const double e = restitution;
  return 1.2728 - 4.2783 * e + 11.087 * e * e - 22.348 * e * e * e + 27.467 * std::pow(e, 4) -
         18.022 * std::pow(e, 5) + 4.8218 * std::pow(e, 6);
}

namespace law {

struct DampingPart {
  struct Parameters {
    DampingModel damping = DampingModel::thesis;
    double damping_ratio = 0.7;  // ζ (thesis), dimensionless
    double restitution = 0.5;    // target e for Tsuji damping
  };
  struct Coefficients {
    double damping_prefactor = 0.0;  // C in d = C √(E* m* a)
  };
  struct HistoryCoefficients {
    bool any() const { return false; }
  };

  // clang-format off
  template <class P>
  static std::vector<ContactKey> keys() { return {
        {.part = "damping", .key = "damping", .type = KeyType::choice, .keyword_fallback = "thesis", .metal_keyword_fallback = "tsuji", .keywords = {{"thesis", "d = 2 zeta sqrt(2 E* m* a), a = sqrt(R* d) (eq. 22 corrected); e depends on zeta only"}, {"tsuji", "d = sqrt2 alpha(e) sqrt(m* k_n), from a target restitution (Tsuji 1992)"}, {"none", "elastic Hertz contact"}}, .set = [](P& p, const std::string& v) { p.damping = v == "none" ? DampingModel::none : v == "tsuji" ? DampingModel::tsuji : DampingModel::thesis; }, .docs_default = "`\"thesis\"`", .docs = "`thesis` (eq. 22 corrected), `tsuji` (from a restitution), `none`"},
        {.part = "damping", .key = "damping_ratio", .type = KeyType::number, .unit = "ζ in [0, 1)", .fallback = 0.7, .metal_fallback = 0.7, .mode = "damping", .valid_with = {"thesis"}, .number = &P::damping_ratio, .check = [](const P&, double v) { return std::string(v < 0 || v >= 1 ? "accepted: ζ in [0, 1)" : ""); }, .docs_default = "`0.7`", .docs = "ζ in [0, 1) of the thesis damping"},
        {.part = "damping", .key = "restitution", .type = KeyType::number, .unit = "e in (0, 1]", .fallback = 0.5, .metal_fallback = 0.7, .mode = "damping", .valid_with = {"tsuji"}, .number = &P::restitution, .check = [](const P&, double v) { return std::string(v <= 0 || v > 1 ? "accepted: e in (0, 1]" : ""); }, .docs_default = "`0.5`", .docs = "target e in (0, 1] of the Tsuji damping"},
  }; }
  // clang-format on

  template <class P>
  static void configure(const P& p, Coefficients& c, HistoryCoefficients&) {
    require(p.damping_ratio >= 0.0 && p.damping_ratio < 1.0, "contact: damping ratio must be in [0, 1)");
    require(p.restitution > 0.0 && p.restitution <= 1.0, "contact: restitution must be in (0, 1]");
    switch (p.damping) {
      case DampingModel::none:
        c.damping_prefactor = 0.0;
        break;
      // 2ζ √(m* k_t), k_t = 2E*a  →  2ζ √2 √(E* m* a)
      case DampingModel::thesis:
        c.damping_prefactor = 2.0 * p.damping_ratio * std::sqrt(2.0);
        break;
      // √2 α(e) √(m* k_n), k_n = (4/3) E* a
      case DampingModel::tsuji:
        c.damping_prefactor = std::sqrt(2.0) * tsuji_alpha(p.restitution) * std::sqrt(4.0 / 3.0);
        break;
    }
  }
};

/// Normal damping coefficient (eq. 22, corrected; kg/s): d = C √(E* m* a).
inline double normal_damping(const DampingPart::Coefficients& c, double eeff, double meff,
                             double contact_radius) {
  return c.damping_prefactor * std::sqrt(eeff * meff * contact_radius);
}

}  // namespace law
}  // namespace slmsim::dem
