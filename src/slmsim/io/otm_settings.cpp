#include "slmsim/io/otm_settings.hpp"

#include "slmsim/io/scenario.hpp"
#include "slmsim/io/toml_reader.hpp"

namespace slmsim::io {

void read_otm_thermal(TomlReader& root, Scenario& sc) {
  auto t = root.table("time");
  sc.otm_thermal.end_time = t.positive("end", 1e-3, "s");
  t.finish();
}

}  // namespace slmsim::io
