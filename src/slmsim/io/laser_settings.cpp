#include "slmsim/io/laser_settings.hpp"

#include "slmsim/io/scenario.hpp"
#include "slmsim/io/toml_reader.hpp"

namespace slmsim::io {

void read_absorptivity(TomlReader& root, Scenario& sc) {
  auto bed = root.table("bed");
  sc.absorptivity.bed_file = bed.string("file", "");
  if (sc.absorptivity.bed_file.empty()) bed.fail("file", "an absorptivity scenario needs bed.file (a particles.csv)");
  bed.finish();
}

}  // namespace slmsim::io
