#pragma once
// The parts of the contact law, listed once. Each part is one header (contact_part.hpp says what it
// holds); this list composes their parameters into dem::ContactParameters, their coefficients into
// law::Coefficients (the plain law: scalar and packed AVX2 lanes) and law::HistoryCoefficients (the
// history law), runs their checks and coefficient set-up (ContactModel's constructor) and collects
// their [contact] keys in this order (contact_keys.hpp). A new part: its header, its include here and
// its name in ContactParts (docs/extending.md, "Adding a contact model").
#include <utility>
#include <vector>

#include "slmsim/dem/contact_part.hpp"
#include "slmsim/dem/contact_part_damping.hpp"
#include "slmsim/dem/contact_part_normal.hpp"
#include "slmsim/dem/contact_part_rolling.hpp"
#include "slmsim/dem/contact_part_tangential.hpp"
#include "slmsim/dem/contact_part_twisting.hpp"

namespace slmsim::dem {
namespace law {

/// Composes the parts' nested types and calls their static members in list order.
template <class... Parts>
struct PartList {
  struct Parameters : Parts::Parameters... {};
  struct Coefficients : Parts::Coefficients... {};
  struct HistoryCoefficients : Parts::HistoryCoefficients... {
    /// Whether some part needs the history path (then System evaluates the law contact by contact).
    bool any() const { return (static_cast<const typename Parts::HistoryCoefficients&>(*this).any() || ...); }
  };
  template <class P>
  static void configure(const P& p, Coefficients& c, HistoryCoefficients& h) {
    (Parts::configure(p, static_cast<typename Parts::Coefficients&>(c),
                      static_cast<typename Parts::HistoryCoefficients&>(h)),
     ...);
  }
  template <class P>
  static std::vector<ContactKey> keys() {
    std::vector<ContactKey> all;
    const auto append = [&all](std::vector<ContactKey>&& part) {
      for (auto& k : part) all.push_back(std::move(k));
    };
    (append(Parts::template keys<P>()), ...);
    return all;
  }
};

/// The parts, in the reading order of their keys.
using ContactParts = PartList<DampingPart, TangentialPart, RollingPart, TwistingPart, NormalPart>;

/// The model coefficients of the plain law (ContactModel's constructor fills them once).
using Coefficients = ContactParts::Coefficients;
/// The coefficients of the parts with history.
using HistoryCoefficients = ContactParts::HistoryCoefficients;

}  // namespace law

/// The user's parameters of the contact law: every part's Parameters (contact_part_*.hpp).
struct ContactParameters : law::ContactParts::Parameters {};

}  // namespace slmsim::dem
