#pragma once
// The printed name of a value of an enumeration whose enumerators run 0, 1, 2, … in declaration
// order: one array of names instead of a switch per enumeration.
#include <array>
#include <cstddef>

namespace slmsim {

/// names[e], or `fallback` for a value outside the array.
template <class Enum, std::size_t N>
constexpr const char* enum_name(Enum e, const std::array<const char*, N>& names,
                                const char* fallback = "unknown") {
  const auto i = static_cast<std::size_t>(e);
  return i < N ? names[i] : fallback;
}

}  // namespace slmsim
