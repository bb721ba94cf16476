#pragma once
// summary.json: key results, timings, energy figures and the version, written last and
// atomically. Keys are dotted paths ("energy.kinetic_final"). Uses toml++'s JSON formatter.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace slmsim::io {

class Summary {
 public:
  Summary();
  ~Summary();
  Summary(Summary&&) noexcept;
  Summary& operator=(Summary&&) noexcept;
  void set(const std::string& path, double value);
  void set(const std::string& path, std::int64_t value);
  void set(const std::string& path, int value) { set(path, static_cast<std::int64_t>(value)); }
  void set(const std::string& path, std::size_t value) { set(path, static_cast<std::int64_t>(value)); }
  void set(const std::string& path, bool value);
  void set(const std::string& path, const std::string& value);
  void set(const std::string& path, const char* value) { set(path, std::string(value)); }
  /// Appends `value` to the array at `path` (created empty by the first call; see list()).
  void append(const std::string& path, const std::string& value);
  /// Creates an empty array at `path` unless it exists.
  void list(const std::string& path);
  std::string json() const;
  void write(const std::filesystem::path& file) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slmsim::io
