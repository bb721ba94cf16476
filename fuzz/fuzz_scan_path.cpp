// libFuzzer target: the scan-path reader (six-column segment format) and what `slmsim scanpath
// inspect` does with a path it accepted. slmsim::Error is expected; anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "slmsim/core/error.hpp"
#include "slmsim/laser/scan_path.hpp"

namespace {
void check(const std::string& text, double nominal_power) {
  try {
    const slmsim::laser::ScanPath path = slmsim::laser::parse_scan_path(text, "fuzz.path", nominal_power);
    (void)slmsim::laser::format_summary(slmsim::laser::summarize(path));
    const double T = path.duration();
    for (double f : {-0.5, 0.0, 0.25, 0.5, 1.0, 1.5}) {
      (void)path.position(f * T);
      (void)path.power(f * T);
    }
    (void)path.energy(0.0, T);
  } catch (const slmsim::Error&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  check(text, 0.0);    // no nominal power: 'units mm' files are refused
  check(text, 250.0);  // 'units mm' power fractions scale to 250 W
  return 0;
}
