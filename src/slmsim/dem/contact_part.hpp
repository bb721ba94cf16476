#pragma once
// What every part of the contact law shares (docs/extending.md, "Adding a contact model"): the
// declaration of a [contact] key (ContactKey), the contact geometry, the per-pair history slot and
// the result of a contact. A part is one header `contact_part_<name>.hpp` holding a struct with
//   Parameters           the user's fields (with their library defaults), composed into
//                        dem::ContactParameters;
//   Coefficients         what the plain (packed AVX2 and scalar) law reads, composed into
//                        law::Coefficients (empty for a part with history only);
//   HistoryCoefficients  what the history law reads, composed into law::HistoryCoefficients, with
//                        `bool any() const` (true where the part needs the history path);
//   configure(p, c, h)   the checks of the parameters (require(), a message naming the key) and the
//                        coefficients computed from them, once per ContactModel;
//   keys<P>()            its [contact] keys: name, type, unit, the defaults of both presets, the
//                        model they are valid with, where the value goes, a check, the keywords of a
//                        choice and the docs/scenarios.md row;
// and the part's law functions (inline, over doubles). The parts are listed once, in
// contact_parts.hpp (`ContactParts`); the compositions law::evaluate_law (contact_law.hpp) and
// law::evaluate_history_law (contact_law_history.hpp) call their functions.
#include <cmath>
#include <string>
#include <vector>

namespace slmsim::dem {

struct ContactParameters;  // every part's Parameters (contact_parts.hpp)

/// A value of a choice key and what it selects (a row of `slmsim list-models`).
struct ContactKeyword {
  std::string name{}, doc{};
};

/// One key of the [contact] table as its part declares it. Read by io::read_contact (in the order of
/// contact_keys()), listed by `slmsim list-models` (keywords) and `list-keys`, its mode rows feed
/// io/suggest.cpp, and its docs cells are checked against docs/scenarios.md (ContactKeys tests).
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

using KeyType = ContactKey::Type;

namespace law {

/// Per-pair state carried from step to step by the parts with history (contact_law_history.hpp):
/// the plain Hertz/viscous-Coulomb law of evaluate_law has none and ignores the slot. System keeps
/// one slot per Verlet pair and per (particle, wall) where the law has history (docs/dem_contact.md);
/// `size` is the number of doubles a slot holds.
struct PairHistory {
  static constexpr int size = 8;
  double contact = 0.0;  // contact radius a of the last step (m, > 0) while established, else 0
  double tangential[3] = {0.0, 0.0, 0.0};  // tangential spring displacement ξ, m
  double rolling[3] = {0.0, 0.0, 0.0};     // rolling spring angle θ_r (EPSD), rad
  double twist = 0.0;                      // twisting angle θ_tw, rad
};
static_assert(sizeof(PairHistory) == PairHistory::size * sizeof(double));

/// Geometry of a contact: unit normal n (from j to i), overlap δ, distances l_i, l_j of the
/// contact point from the centres.
struct Geometry {
  double nx, ny, nz, overlap, lever_i, lever_j;
};

struct Vector {
  double x, y, z;
};

/// What a contact gives: the force on i (on j: its negative) and the torques on i and j.
struct Result {
  double fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz;
};

inline constexpr double kPi = 3.14159265358979323846;

/// Sphere–sphere geometry from the separation d = x_i − x_j (|d| < r_i + r_j):
/// δ = r_i + r_j − |d|, l_i = ½(|d| − (r_j² − r_i²)/|d|) (the radical plane, eq. 40), l_j = |d| − l_i.
inline Geometry sphere_geometry(double dx, double dy, double dz, double radius_sum, double radius_sq_diff) {
  const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double inv_dist = 1.0 / dist;
  const double lever_i = 0.5 * (dist - radius_sq_diff * inv_dist);
  return {dx * inv_dist, dy * inv_dist, dz * inv_dist, radius_sum - dist, lever_i, dist - lever_i};
}

/// Sphere–plane geometry: the plane's unit normal (into the domain), the centre's distance `dist`
/// to it (< r): δ = r − dist, the contact point at l_i = dist, the plane as a body with l_j = 0.
inline Geometry plane_geometry(double nx, double ny, double nz, double dist, double radius) {
  return {nx, ny, nz, radius - dist, dist, 0.0};
}

/// Keeps a history vector in the tangent plane of the current normal n with its length
/// (the contact rotated since the last step).
inline void rotate_into_plane(double* s, double nx, double ny, double nz) {
  const double before = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  if (before == 0.0) return;
  const double sn = s[0] * nx + s[1] * ny + s[2] * nz;
  s[0] -= sn * nx, s[1] -= sn * ny, s[2] -= sn * nz;
  const double after = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  const double f = after > 0.0 ? std::sqrt(before / after) : 0.0;
  s[0] *= f, s[1] *= f, s[2] *= f;
}

}  // namespace law
}  // namespace slmsim::dem
