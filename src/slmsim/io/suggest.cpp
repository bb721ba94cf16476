#include "slmsim/io/suggest.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>

#include "slmsim/dem/contact_keys.hpp"

namespace slmsim::io {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1, 0));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  const auto low = [](char c) { return std::tolower(static_cast<unsigned char>(c)); };
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = low(a[i - 1]) == low(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && low(a[i - 1]) == low(b[j - 2]) && low(a[i - 2]) == low(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

std::string nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = static_cast<std::size_t>(-1);
  for (const auto& c : candidates) {
    if (c == word) continue;
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  if (best.empty()) return {};
  const std::size_t longer = std::max(word.size(), best.size());
  const std::size_t limit = std::min<std::size_t>(2, std::max<std::size_t>(1, longer / 3));
  return best_d <= limit ? best : std::string{};
}

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string n = nearest(word, candidates);
  return n.empty() ? std::string{} : fmt::format("; did you mean '{}'?", n);
}

const std::vector<ModeKey>& mode_keys() {
  // The readers (io/read_*.cpp, io/*_settings.cpp) read these keys only in the mode named here; the
  // [contact] keys as their parts declare them (dem/contact_keys.hpp).
  static const std::vector<ModeKey> keys = [] {
    std::vector<ModeKey> rows = {
        {"powder", "mean", "distribution", {"normal", "lognormal"}},
        {"powder", "sigma", "distribution", {"normal", "lognormal"}},
        {"powder", "d10", "distribution", {"lognormal"}},
        {"powder", "d50", "distribution", {"lognormal"}},
        {"powder", "d90", "distribution", {"lognormal"}},
        {"powder", "file", "source", {"file"}},
        {"container", "wall_particle_radius", "walls", {"particles"}},
        {"rays", "n_ratio", "reflectance", {"zohdi"}},
        {"rays", "mu_ratio", "reflectance", {"zohdi"}},
        {"rays", "reflectance_value", "reflectance", {"static"}},
        {"rays", "n", "reflectance", {"fresnel"}},
        {"rays", "kappa", "reflectance", {"fresnel"}},
        {"rays", "absorptivity", "reflectance", {"static"}},
        {"rays", "surface_threshold", "surface", {"indicator"}},
        {"", "contact", "mode", {"thermo_mechanical"}},
        {"", "neighbour", "mode", {"thermo_mechanical"}},
    };
    for (const auto& k : dem::contact_keys())
      if (!k.mode.empty()) rows.push_back({"contact", k.key, k.mode, k.valid_with});
    return rows;
  }();
  return keys;
}

const std::vector<MovedKey>& moved_keys() {
  // Keys of earlier versions, refused with the key that replaces them (not kept as aliases: two
  // spellings of one thing were what issue 16 removed, and the message costs a user one edit).
  static const std::vector<MovedKey> keys = {
      {"", "reflectance",
       "the reflectance law of kind = \"absorptivity\" is now read from [rays], spelled as in every kind "
       "with rays: rays.reflectance (was reflectance.model), rays.reflectance_value (was "
       "reflectance.reflectance), and rays.n_ratio, mu_ratio, absorptivity, n, kappa, stated_absorptivity "
       "(docs/scenarios.md)"},
  };
  return keys;
}

const MovedKey* find_moved_key(const std::string& table, const std::string& key) {
  for (const auto& m : moved_keys())
    if (m.table == table && m.key == key) return &m;
  return nullptr;
}

const ModeKey* find_mode_key(const std::string& table, const std::string& key) {
  for (const auto& m : mode_keys())
    if (m.table == table && m.key == key) return &m;
  return nullptr;
}

}  // namespace slmsim::io
