#pragma once
// Internal to io/: a strict reader over a TOML table. Every key read is recorded with its
// effective value (given or default) into the resolved table; keys never read are errors
// ("unknown key"), reported with file, key path and line. Physics code never sees TOML.
#include <toml++/toml.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "slmsim/core/error.hpp"
#include "slmsim/core/vec3.hpp"
#include "slmsim/dem/contact.hpp"

namespace slmsim::io {

class TomlReader {
 public:
  TomlReader(const toml::table* table, std::string file, std::string prefix, toml::table* resolved);

  double number(const std::string& key, double fallback, const std::string& accepted = "a number");
  double positive(const std::string& key, double fallback, const std::string& unit);
  double non_negative(const std::string& key, double fallback, const std::string& unit);
  std::optional<double> optional_number(const std::string& key, const std::string& accepted);
  std::int64_t integer(const std::string& key, std::int64_t fallback, std::int64_t min, std::int64_t max);
  bool boolean(const std::string& key, bool fallback);
  std::string string(const std::string& key, const std::string& fallback);
  /// A file path: relative paths are taken relative to the scenario file's folder; the absolute
  /// path is recorded in the resolved scenario (so it runs from any folder). Empty if absent.
  std::string file_path(const std::string& key);
  std::string choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& accepted);
  Vec3 vec3(const std::string& key, const Vec3& fallback);
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback);
  bool has(const std::string& key) const;
  /// A nested table (an empty one if absent).
  TomlReader table(const std::string& key);
  /// Throws for every key of this table that was not read.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  std::string path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

 private:
  const toml::node* node(const std::string& key);
  std::string where(const toml::node* n) const;
  const toml::table* table_;
  std::string file_, prefix_;
  toml::table* resolved_;
  std::vector<std::string> used_;
  toml::table empty_;
};

/// Reads the keys of a [contact] table (shared by the DEM scenario kinds).
void read_contact(TomlReader& c, dem::ContactParameters& cp);

/// Parses a TOML file; throws slmsim::Error "FILE:LINE:COL: ..." on malformed input.
toml::table parse_toml_file(const std::string& path);
/// Parses TOML text already in memory; `name` stands for the file in messages.
toml::table parse_toml_text(const std::string& text, const std::string& name);
/// Largest scenario file accepted (bytes).
inline constexpr std::size_t kMaxScenarioBytes = std::size_t{64} << 20;
/// Applies "a.b.c=value" overrides (value parsed as TOML, else taken as a string).
void apply_override(toml::table& root, const std::string& assignment);

}  // namespace slmsim::io
