#pragma once
// The keys of a scenario's [contact] table, declared once, part by part, by the parts of the contact
// law that read them (contact_law.hpp: damping, friction, tangential velocity; contact_law_history.hpp:
// tangential springs, rolling, twisting, cohesion): name, defaults, unit, the line docs/scenarios.md
// gives it, the model it is valid with, and where its value goes in ContactParameters.
// Everything else is fed from this list: the one reader (io::read_contact reads the keys in this
// order, skipping those whose model is not chosen), `slmsim list-models` (io/model_table.cpp: the
// keywords of the choices), the "valid only with" messages and --set's dropping of another model's
// keys (io/suggest.cpp: `mode` and `valid_with`), and the docs test (ContactKeys in
// tests/unit/test_dem_contact.cpp: the [contact] rows of docs/scenarios.md are these keys with these
// defaults and lines). A new part's keys are one function below, added to contact_keys().
#include <string>
#include <utility>
#include <vector>

#include "slmsim/dem/contact.hpp"

namespace slmsim::dem {

/// A value of a choice key and what it selects (a row of `slmsim list-models`).
struct ContactKeyword {
  std::string name{}, doc{};
};

struct ContactKey {
  enum class Type { choice, number, non_negative, positive, optional_number, boolean };
  std::string part{};  // list-models' group
  std::string key{};   // in [contact]
  Type type = Type::number;
  std::string unit{};  // what the reader's messages say it takes
  // Defaults with contact.preset = "thesis" and = "metal_powder": a number (a boolean as 0/1), or a
  // keyword for a choice; `computed` (if set) gives the default from what was read before instead.
  double fallback = 0.0, metal_fallback = 0.0;
  std::string keyword_fallback{}, metal_keyword_fallback{};
  double (*computed)(const ContactParameters&) = nullptr;
  // Read only when the choice `mode` (read before) has one of the values `valid_with`; empty: always.
  std::string mode{};
  std::vector<std::string> valid_with{};
  std::string unless{};                    // read only when this optional key was not given
  std::string needed_message{};            // non-empty: the key must be given (else an error at `mode`)
  std::vector<ContactKeyword> keywords{};  // a choice's accepted values, in list-models order
  // Where the value goes (one of them), and a check of it: a message naming what is accepted, or empty.
  double ContactParameters::*number = nullptr;
  bool ContactParameters::*flag = nullptr;
  void (*set)(ContactParameters&, const std::string& keyword) = nullptr;
  std::string (*check)(const ContactParameters&, double value) = nullptr;
  // docs/scenarios.md's row: the default cell and the description cell.
  std::string docs_default{}, docs{};
};

namespace contact_parts {

using T = ContactKey::Type;
using P = ContactParameters;

// One function per part, one row per key (designated fields of ContactKey), in reading order.
// clang-format off

// contact.preset: the defaults of the keys below (docs/dem_contact.md, "Metal-powder defaults").
inline std::vector<ContactKey> preset_keys() {
  return {
      {.part = "contact", .key = "preset", .type = T::choice, .keyword_fallback = "thesis", .metal_keyword_fallback = "metal_powder", .keywords = {{"thesis", "defaults of the thesis (plain Hertz law, zeta = 0.7)"}, {"metal_powder", "metal-powder defaults: e = 0.7, mu = 0.4, Mindlin, EPSD rolling, JKR (docs/dem_contact.md)"}}, .docs_default = "`\"thesis\"`", .docs = "`thesis` (the defaults in this table) or `metal_powder` (other defaults for the keys below: e = 0.7 Tsuji damping, μ = 0.4, Mindlin, EPSD rolling μ_r = 0.05, JKR w = 2e-4 J/m²; docs/dem_contact.md)"},
  };
}

// The normal damping (law::normal_damping, contact_law.hpp).
inline std::vector<ContactKey> damping_keys() {
  return {
      {.part = "damping", .key = "damping", .type = T::choice, .keyword_fallback = "thesis", .metal_keyword_fallback = "tsuji", .keywords = {{"thesis", "d = 2 zeta sqrt(2 E* m* a), a = sqrt(R* d) (eq. 22 corrected); e depends on zeta only"}, {"tsuji", "d = sqrt2 alpha(e) sqrt(m* k_n), from a target restitution (Tsuji 1992)"}, {"none", "elastic Hertz contact"}}, .set = [](P& p, const std::string& v) { p.damping = v == "none" ? DampingModel::none : v == "tsuji" ? DampingModel::tsuji : DampingModel::thesis; }, .docs_default = "`\"thesis\"`", .docs = "`thesis` (eq. 22 corrected), `tsuji` (from a restitution), `none`"},
      {.part = "damping", .key = "damping_ratio", .type = T::number, .unit = "ζ in [0, 1)", .fallback = 0.7, .metal_fallback = 0.7, .mode = "damping", .valid_with = {"thesis"}, .number = &P::damping_ratio, .check = [](const P&, double v) { return std::string(v < 0 || v >= 1 ? "accepted: ζ in [0, 1)" : ""); }, .docs_default = "`0.7`", .docs = "ζ in [0, 1) of the thesis damping"},
      {.part = "damping", .key = "restitution", .type = T::number, .unit = "e in (0, 1]", .fallback = 0.5, .metal_fallback = 0.7, .mode = "damping", .valid_with = {"tsuji"}, .number = &P::restitution, .check = [](const P&, double v) { return std::string(v <= 0 || v > 1 ? "accepted: e in (0, 1]" : ""); }, .docs_default = "`0.5`", .docs = "target e in (0, 1] of the Tsuji damping"},
  };
}

// The tangential force (law::tangential_force, contact_law.hpp; the springs with history:
// contact_law_history.hpp).
inline std::vector<ContactKey> tangential_keys() {
  return {
      {.part = "tangential", .key = "friction", .type = T::non_negative, .unit = "(Coulomb coefficient μ)", .fallback = 0.5, .metal_fallback = 0.4, .number = &P::friction, .docs_default = "`0.5`", .docs = "Coulomb coefficient μ of the tangential force"},
      {.part = "tangential", .key = "tangential_damping", .type = T::optional_number, .unit = "γ_t in kg/s", .number = &P::tangential_damping, .check = [](const P&, double v) { return std::string(v < 0 ? "must not be negative (kg/s)" : ""); }, .docs_default = "—", .docs = "γ_t in kg/s (replaces the ratio when given)"},
      {.part = "tangential", .key = "tangential_damping_ratio", .type = T::non_negative, .unit = "(factor on the normal damping)", .fallback = 1.0, .metal_fallback = 1.0, .unless = "tangential_damping", .number = &P::tangential_damping_ratio, .docs_default = "`1.0`", .docs = "γ_t as a multiple of the normal damping coefficient d(δ)"},
      {.part = "tangential", .key = "tangential_velocity", .type = T::choice, .keyword_fallback = "contact_point", .metal_keyword_fallback = "contact_point", .keywords = {{"contact_point", "friction-limited viscous force from the contact-point velocity incl. rotation"}, {"translational", "the thesis's variant: translational relative velocity only (eq. 28-30)"}}, .set = [](P& p, const std::string& v) { p.rotation_in_relative_velocity = v == "contact_point"; }, .docs_default = "`\"contact_point\"`", .docs = "relative velocity at the contact point incl. rotation, or `translational` (thesis eq. 28)"},
      {.part = "tangential", .key = "tangential", .type = T::choice, .keyword_fallback = "viscous", .metal_keyword_fallback = "mindlin", .keywords = {{"viscous", "no spring: the viscous regularised Coulomb force"}, {"linear_spring", "spring k_t xi with history + viscous part, Coulomb-limited (docs/dem_contact.md)"}, {"mindlin", "spring k_t = kappa 2 E* a (Mindlin) with history"}}, .set = [](P& p, const std::string& v) { p.tangential = v == "linear_spring" ? law::Tangential::linear_spring : v == "mindlin" ? law::Tangential::mindlin : law::Tangential::viscous; }, .docs_default = "`\"viscous\"`", .docs = "`viscous` (no spring), `linear_spring` or `mindlin`: a tangential spring with history, Coulomb-limited (docs/dem_contact.md)"},
      {.part = "tangential", .key = "tangential_stiffness", .type = T::positive, .unit = "N/m", .fallback = 1.0, .metal_fallback = 1.0, .mode = "tangential", .valid_with = {"linear_spring"}, .needed_message = "tangential = \"linear_spring\" needs tangential_stiffness (N/m)", .number = &P::tangential_stiffness, .docs_default = "—", .docs = "`linear_spring`: k_t in N/m (required)"},
      {.part = "tangential", .key = "tangential_stiffness_ratio", .type = T::positive, .unit = "(k_t / (2 E* a); Mindlin: 2(1 − ν)/(2 − ν))", .computed = [](const P& p) { return 2.0 * (1.0 - p.poisson_ratio) / (2.0 - p.poisson_ratio); }, .mode = "tangential", .valid_with = {"mindlin"}, .number = &P::tangential_stiffness_ratio, .docs_default = "2(1 − ν)/(2 − ν)", .docs = "`mindlin`: κ = k_t/(2E*a), from the material's ν by default"},
  };
}

// Rolling and twisting resistance (contact_law_history.hpp).
inline std::vector<ContactKey> rolling_keys() {
  return {
      {.part = "rolling", .key = "rolling", .type = T::choice, .keyword_fallback = "none", .metal_keyword_fallback = "epsd", .keywords = {{"none", "no rolling resistance"}, {"constant_torque", "torque mu_r R* F_n against the rolling rotation"}, {"epsd", "elastic-plastic spring-dashpot torque (Ai et al. 2011)"}}, .set = [](P& p, const std::string& v) { p.rolling = v == "epsd" ? law::Rolling::epsd : v == "constant_torque" ? law::Rolling::constant_torque : law::Rolling::none; }, .docs_default = "`\"none\"`", .docs = "`none`, `constant_torque` or `epsd` rolling resistance"},
      {.part = "rolling", .key = "rolling_friction", .type = T::non_negative, .unit = "(μ_r, dimensionless)", .fallback = 0.1, .metal_fallback = 0.05, .mode = "rolling", .valid_with = {"constant_torque", "epsd"}, .number = &P::rolling_friction, .docs_default = "`0.1`", .docs = "μ_r (dimensionless): limit torque μ_r R* F_n"},
      {.part = "rolling", .key = "rolling_stiffness_factor", .type = T::positive, .unit = "(k_r = factor μ_r² k_n R*²)", .fallback = 2.25, .metal_fallback = 2.25, .mode = "rolling", .valid_with = {"epsd"}, .number = &P::rolling_stiffness_factor, .docs_default = "`2.25`", .docs = "`epsd`: k_r = factor · μ_r² k_n R*²"},
      {.part = "rolling", .key = "rolling_damping_ratio", .type = T::non_negative, .unit = "(η_r, dimensionless)", .fallback = 0.3, .metal_fallback = 0.3, .mode = "rolling", .valid_with = {"epsd"}, .number = &P::rolling_damping_ratio, .docs_default = "`0.3`", .docs = "`epsd`: η_r of the rolling dashpot"},
      {.part = "rolling", .key = "twisting", .type = T::boolean, .flag = &P::twisting, .check = [](const P& p, double v) { return std::string(v != 0.0 && p.tangential == law::Tangential::viscous ? "twisting resistance needs tangential = \"linear_spring\" or \"mindlin\"" : ""); }, .docs_default = "`false`", .docs = "twisting resistance (Marshall 2009; needs a tangential spring)"},
  };
}

// Cohesion (contact_law_history.hpp). The metal default w = 2 × 0.1 mJ/m²: twice the effective
// surface energy calibrated by Meier et al. (2019).
inline std::vector<ContactKey> cohesion_keys() {
  return {
      {.part = "cohesion", .key = "cohesion", .type = T::choice, .keyword_fallback = "none", .metal_keyword_fallback = "jkr", .keywords = {{"none", "no cohesion"}, {"jkr", "JKR adhesion, pull-off 3/2 pi w R*, hysteresis"}, {"dmt", "DMT adhesion, constant 2 pi w R* while touching"}}, .set = [](P& p, const std::string& v) { p.cohesion = v == "jkr" ? law::Cohesion::jkr : v == "dmt" ? law::Cohesion::dmt : law::Cohesion::none; }, .docs_default = "`\"none\"`", .docs = "`none`, `jkr` or `dmt` adhesion"},
      {.part = "cohesion", .key = "work_of_adhesion", .type = T::non_negative, .unit = "J/m² (w = 2γ)", .fallback = 0.0, .metal_fallback = 2e-4, .mode = "cohesion", .valid_with = {"jkr", "dmt"}, .number = &P::work_of_adhesion, .docs_default = "`0`", .docs = "w in J/m² (w = 2γ for a surface energy γ), particle–particle"},
      {.part = "cohesion", .key = "wall_work_of_adhesion", .type = T::non_negative, .unit = "J/m²", .computed = [](const P& p) { return p.work_of_adhesion; }, .mode = "cohesion", .valid_with = {"jkr", "dmt"}, .number = &P::wall_work_of_adhesion, .docs_default = "`work_of_adhesion`", .docs = "w in J/m², particle–wall"},
      {.part = "cohesion", .key = "clip_attractive", .type = T::boolean, .flag = &P::clip_attractive, .check = [](const P& p, double v) { return std::string(v != 0.0 && p.cohesion != law::Cohesion::none ? "clip_attractive = true cannot be combined with cohesion" : ""); }, .docs_default = "`false`", .docs = "clip a net attractive normal force to zero"},
  };
}

// clang-format on

}  // namespace contact_parts

/// Every key of [contact], in reading order: the parts' lists one after the other.
inline const std::vector<ContactKey>& contact_keys() {
  static const std::vector<ContactKey> keys = [] {
    std::vector<ContactKey> k;
    for (auto part : {contact_parts::preset_keys, contact_parts::damping_keys, contact_parts::tangential_keys,
                      contact_parts::rolling_keys, contact_parts::cohesion_keys})
      for (auto& key : part()) k.push_back(std::move(key));
    return k;
  }();
  return keys;
}

/// The key `key` of contact_keys(), or null.
inline const ContactKey* find_contact_key(const std::string& key) {
  for (const auto& k : contact_keys())
    if (k.key == key) return &k;
  return nullptr;
}

}  // namespace slmsim::dem
