#pragma once
// One exception type for bad input and failed preconditions. It carries the context
// a user needs to fix the problem: the file, the key, the line, what was accepted.
// The command line catches it and exits with status 2 (bad input) or 3 (a physics
// guard stopped a run).
#include <stdexcept>
#include <string>

namespace slmsim {

enum class ErrorKind { input, physics };

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, ErrorKind kind = ErrorKind::input)
      : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const { return kind_; }
  int exit_status() const { return kind_ == ErrorKind::input ? 2 : 3; }

 private:
  ErrorKind kind_;
};

/// Throws an input Error when `condition` is false.
inline void require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace slmsim
