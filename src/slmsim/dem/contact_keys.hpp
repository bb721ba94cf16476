#pragma once
// The keys of a scenario's [contact] table: `contact.preset` (the defaults of both presets, below)
// and then every part's keys, as the parts declare them (ContactPart::keys in contact_part_*.hpp,
// in the order of law::ContactParts in contact_parts.hpp). Everything else is fed from this list:
// the one reader (io::read_contact reads the keys in this order, skipping those whose model is not
// chosen), `slmsim list-models` (io/model_table.cpp: the keywords of the choices), the "valid only
// with" messages and --set's dropping of another model's keys (io/suggest.cpp: `mode` and
// `valid_with`), and the docs test (ContactKeys in tests/unit/test_dem_contact.cpp: the [contact]
// rows of docs/scenarios.md are these keys with these defaults and lines).
#include <string>
#include <vector>

#include "slmsim/dem/contact.hpp"
#include "slmsim/dem/contact_parts.hpp"

namespace slmsim::dem {

/// Every key of [contact], in reading order.
inline const std::vector<ContactKey>& contact_keys() {
  static const std::vector<ContactKey> keys = [] {
    // clang-format off
    // contact.preset: the defaults of the keys below (docs/dem_contact.md, "Metal-powder defaults").
    std::vector<ContactKey> k = {
        {.part = "contact", .key = "preset", .type = ContactKey::Type::choice, .keyword_fallback = "thesis", .metal_keyword_fallback = "metal_powder", .keywords = {{"thesis", "defaults of the thesis (plain Hertz law, zeta = 0.7)"}, {"metal_powder", "metal-powder defaults: e = 0.7, mu = 0.4, Mindlin, EPSD rolling, JKR (docs/dem_contact.md)"}}, .docs_default = "`\"thesis\"`", .docs = "`thesis` (the defaults in this table) or `metal_powder` (other defaults for the keys below: e = 0.7 Tsuji damping, μ = 0.4, Mindlin, EPSD rolling μ_r = 0.05, JKR w = 2e-4 J/m²; docs/dem_contact.md)"},
    };
    // clang-format on
    for (auto& key : law::ContactParts::keys<ContactParameters>()) k.push_back(std::move(key));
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
