// libFuzzer target: the particle-file reader (particles.csv, loadable by powder.source = "file"
// and bed.file). slmsim::Error is expected; anything else is a finding. Accepted files must
// round-trip through format_particle_file.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "slmsim/core/error.hpp"
#include "slmsim/io/particle_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto records = slmsim::io::parse_particle_file(text, "fuzz.csv");
    const auto again = slmsim::io::parse_particle_file(slmsim::io::format_particle_file(records), "fuzz.csv");
    if (again.size() != records.size()) std::abort();  // the written file must hold the same rows
  } catch (const slmsim::Error&) {
  }
  return 0;
}
