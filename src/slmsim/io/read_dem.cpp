#include "slmsim/io/read_dem.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "slmsim/core/error.hpp"
#include "slmsim/dem/contact_keys.hpp"
#include "slmsim/io/toml_reader.hpp"

namespace slmsim::io {

void read_contact(TomlReader& c, dem::ContactParameters& cp) {
  // The keys as the parts declare them (dem/contact_keys.hpp), in their order; `preset` (the first)
  // only changes the defaults of the others (docs/dem_contact.md, "Metal-powder defaults").
  using T = dem::ContactKey::Type;
  bool metal = false;
  std::map<std::string, std::string> chosen;  // the choices read so far
  std::set<std::string> given;                // the optional keys given
  for (const dem::ContactKey& k : dem::contact_keys()) {
    if (!k.mode.empty()) {
      const auto m = chosen.find(k.mode);
      if (m == chosen.end() ||
          std::find(k.valid_with.begin(), k.valid_with.end(), m->second) == k.valid_with.end())
        continue;
    }
    if (!k.unless.empty() && given.count(k.unless)) continue;
    if (!k.needed_message.empty() && !c.has(k.key)) c.fail(k.mode, k.needed_message);
    if (k.type == T::choice) {
      const std::string v = c.choice(k.key, metal ? k.metal_keyword_fallback : k.keyword_fallback);
      chosen[k.key] = v;
      if (k.key == "preset") metal = v == "metal_powder";
      if (k.set) k.set(cp, v);
      continue;
    }
    const double fallback = k.computed ? k.computed(cp) : metal ? k.metal_fallback : k.fallback;
    double v = 0.0;
    switch (k.type) {
      case T::number:
        v = c.number(k.key, fallback, k.unit);
        break;
      case T::non_negative:
        v = c.non_negative(k.key, fallback, k.unit);
        break;
      case T::positive:
        v = c.positive(k.key, fallback, k.unit);
        break;
      case T::optional_number: {
        const auto g = c.optional_number(k.key, k.unit);
        if (!g) continue;
        given.insert(k.key);
        v = *g;
        break;
      }
      case T::boolean:
        v = c.boolean(k.key, fallback != 0.0) ? 1.0 : 0.0;
        break;
      case T::choice:
        break;
    }
    if (k.number) cp.*k.number = v;
    if (k.flag) cp.*k.flag = v != 0.0;
    if (k.check) {
      const std::string message = k.check(cp, v);
      if (!message.empty()) c.fail(k.key, message);
    }
  }
}

std::vector<ParticleRecord> read_particles_at(TomlReader& table, const std::string& key, std::string& path,
                                              const std::string& missing, const std::string& empty) {
  path = table.file_path(key);
  if (path.empty()) table.fail(key, missing);
  std::vector<ParticleRecord> records;
  try {
    records = read_particle_file(path);
  } catch (const Error& e) {
    table.fail(key, e.what());
  }
  if (records.empty()) table.fail(key, empty);
  return records;
}

}  // namespace slmsim::io
