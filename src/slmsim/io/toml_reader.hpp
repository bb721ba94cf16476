#pragma once
// Internal to io/: a strict reader over a TOML table. Every key read is recorded with its
// effective value (given or default) into the resolved table; keys never read are errors
// ("unknown key"), reported with file, key path and line. Physics code never sees TOML.
#include <toml++/toml.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "slmsim/core/error.hpp"
#include "slmsim/core/vec3.hpp"

namespace slmsim::io {

/// Filled by `slmsim list-keys` (scenarios/registry.cpp): what a read looked at. Each reader reads
/// exactly the keys it accepts, so these are the accepted keys of the branch the read took.
struct KeyCatalogue {
  std::set<std::string> keys;    // dotted paths of every key read or probed with has()
  std::set<std::string> tables;  // dotted paths of the tables opened
  std::map<std::string, std::vector<std::string>> choices;  // key read with choice() -> accepted values
};

/// What a whole scenario read shares between its tables: the keys set on the command line (--set,
/// a sweep's key) and the notes for the user (Scenario::warnings).
struct ReadContext {
  std::vector<std::string> overridden;  // dotted keys
  std::vector<std::string> notes;
  std::string kind;                   // the scenario kind, once read (selects the rows of io/model_table.cpp)
  KeyCatalogue* catalogue = nullptr;  // set by `slmsim list-keys` only
};

class TomlReader {
 public:
  TomlReader(const toml::table* table, std::string file, std::string prefix, toml::table* resolved);
  /// Shared by the tables opened from this one (table()); may be null.
  void set_context(ReadContext* context) { context_ = context; }
  ReadContext* context() const { return context_; }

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
  /// A model or option keyword: the accepted values are the rows of io/model_table.cpp for this
  /// key and the scenario's kind (the table `slmsim list-models` prints).
  std::string choice(const std::string& key, const std::string& fallback);
  Vec3 vec3(const std::string& key, const Vec3& fallback);
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback);
  /// Fails unless `value` (read from `key`) lies in [lo, hi]: a value off by an SI factor (a radius
  /// of 30 meant as 30 µm, a container in mm) is named with its key and "units are SI".
  void plausible(const std::string& key, double value, double lo, double hi, const std::string& unit,
                 const std::string& what) const;
  /// Whether the table holds `key`; the key counts as one this reader accepts (list-keys).
  bool has(const std::string& key) const;
  /// Whether the table holds `key`, for a key this reader refuses (it is not recorded as accepted).
  bool present(const std::string& key) const { return table_->contains(key); }
  /// A nested table (an empty one if absent).
  TomlReader table(const std::string& key);
  /// Throws for every key of this table that was not read.
  void finish() const;
  /// For an error raised before finish(): a note on a key of this table not read so far that is
  /// near one that was (a mistyped table such as [powdr] leaves [powder] at its defaults, which may
  /// be what failed). Empty if there is none.
  std::string typo_note() const;

  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  std::string path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

 private:
  const toml::node* node(const std::string& key);
  /// Reads `key` into v when the table has it (failing with `expected` when it is not a T); false
  /// when absent (v keeps its value).
  template <class T>
  bool read_exact(const std::string& key, T& v, const char* expected);
  std::string where(const toml::node* n) const;
  const toml::table* table_;
  std::string file_, prefix_;
  toml::table* resolved_;
  std::vector<std::string> used_;
  std::vector<std::string> choices_;  // keys read with choice()
  ReadContext* context_ = nullptr;
  toml::table empty_;
};

/// Parses a TOML file; throws slmsim::Error "FILE:LINE:COL: ..." on malformed input.
toml::table parse_toml_file(const std::string& path);
/// Parses TOML text already in memory; `name` stands for the file in messages.
toml::table parse_toml_text(const std::string& text, const std::string& name);
/// Largest scenario file accepted (bytes).
inline constexpr std::size_t kMaxScenarioBytes = std::size_t{64} << 20;
/// Applies "a.b.c=value" overrides (value parsed as TOML, else taken as a string); returns the key.
std::string apply_override(toml::table& root, const std::string& assignment);
/// Removes the dotted key (--unset); throws slmsim::Error if the scenario has no such key.
void apply_unset(toml::table& root, const std::string& key, const std::string& file);

}  // namespace slmsim::io
