#pragma once
// Counter-based random streams: a value depends only on (seed, purpose, index, counter),
// never on the order in which threads ask, so results are identical for any thread count.
// The mixing function is SplitMix64's finaliser applied to a combined key (Steele et al.,
// "Fast splittable pseudorandom number generators", OOPSLA 2014).
#include <cstdint>

namespace slmsim {

enum class RngPurpose : std::uint64_t {
  radius = 1,
  placement = 2,
  ray_position = 3,
  ray_energy = 4,
  misc = 5,
};

constexpr std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// A stream of uniform numbers keyed by (seed, purpose, index).
class RandomStream {
 public:
  constexpr RandomStream(std::uint64_t seed, RngPurpose purpose, std::uint64_t index)
      : key_(splitmix64(splitmix64(seed ^ (static_cast<std::uint64_t>(purpose) << 56)) ^ splitmix64(index))) {
  }

  constexpr std::uint64_t next_u64() { return splitmix64(key_ + 0x632BE59BD9B4E019ull * (++counter_)); }
  /// Uniform in [0, 1) with 53 random bits.
  constexpr double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  constexpr double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  constexpr std::uint64_t counter() const { return counter_; }
  constexpr void set_counter(std::uint64_t c) { counter_ = c; }

 private:
  std::uint64_t key_;
  std::uint64_t counter_ = 0;
};

/// Key of a counter-based hash family for (seed, purpose, index): the key RandomStream uses.
constexpr std::uint64_t stream_key(std::uint64_t seed, RngPurpose purpose, std::uint64_t index) {
  return splitmix64(splitmix64(seed ^ (static_cast<std::uint64_t>(purpose) << 56)) ^ splitmix64(index));
}

/// Value number `counter` of the family `key`: one SplitMix64 step on the Weyl sequence
/// key + γ·counter (as RandomStream::next_u64; a bijection of counter, so distinct counters give
/// distinct values). Hot loops key a whole set once and draw each element's values by counter.
constexpr std::uint64_t counter_hash(std::uint64_t key, std::uint64_t counter) {
  return splitmix64(key + 0x632BE59BD9B4E019ull * counter);
}

/// The signed 32-bit halves of a 64-bit value as symmetric uniforms in (−1, 1): (k + ½)·2⁻³¹ for
/// k ∈ [−2³¹, 2³¹), exact in double, mean exactly 0.
inline double symmetric_uniform_hi(std::uint64_t h) {
  return (static_cast<double>(static_cast<std::int32_t>(static_cast<std::uint32_t>(h >> 32))) + 0.5) *
         0x1.0p-31;
}
inline double symmetric_uniform_lo(std::uint64_t h) {
  return (static_cast<double>(static_cast<std::int32_t>(static_cast<std::uint32_t>(h))) + 0.5) * 0x1.0p-31;
}
/// Uniforms in (0, 1) from the 32-bit halves: (k + ½)·2⁻³² for k ∈ [0, 2³²).
inline double open_uniform_hi(std::uint64_t h) {
  return (static_cast<double>(static_cast<std::int64_t>(h >> 32)) + 0.5) * 0x1.0p-32;
}
inline double open_uniform_lo(std::uint64_t h) {
  return (static_cast<double>(static_cast<std::uint32_t>(h)) + 0.5) * 0x1.0p-32;
}

}  // namespace slmsim
