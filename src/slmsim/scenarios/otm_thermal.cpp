#include "slmsim/scenarios/runner.hpp"

namespace slmsim::scenarios {

io::Summary run_otm_thermal(const io::Scenario& sc, const RunOptions& opt) {
  io::Summary s;
  describe_run(s, sc, opt);
  s.write(opt.out_dir / "summary.json");
  return s;
}

}  // namespace slmsim::scenarios
