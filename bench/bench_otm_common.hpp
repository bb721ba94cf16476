#pragma once
// The set-up the OTM benchmarks share (bench_otm.cpp, bench_otm_mpi.cpp, bench_otm_tm.cpp): an iron
// block of n³ cells (one material point per cell, spacing h, Θ_0 = 300 K), the top layer of points
// heated with a given power in total, and the peak resident memory of the process.
#include <cstddef>
#include <fstream>
#include <string>
#include <vector>

#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"

namespace slmsim::bench {

/// Peak resident set size of this process (VmHWM, bytes).
inline double peak_rss_bytes() {
  std::ifstream f("/proc/self/status");
  std::string key;
  while (f >> key) {
    if (key == "VmHWM:") {
      double kib = 0.0;
      f >> kib;
      return kib * 1024.0;
    }
    f.ignore(1 << 12, '\n');
  }
  return 0.0;
}

/// Iron block of n³ cells of spacing h at the preset's density at 300 K.
inline otm::Discretisation iron_block(int n, double h) {
  otm::GeneratorSettings gs;
  gs.spacing = h;
  gs.density = material::preset("iron").density(300.0);
  return otm::generate(otm::box_body({0, 0, 0}, {n * h, n * h, n * h}), gs);
}

/// P_p (W) per material point: `total` shared equally by the points of the top layer (z > (n − 1) h).
inline std::vector<double> top_layer_power(const otm::Discretisation& d, int n, double h, double total) {
  std::vector<double> power(d.points.size(), 0.0);
  std::size_t top = 0;
  for (std::size_t p = 0; p < d.points.size(); ++p) top += d.points.positions[p].z > (n - 1) * h;
  for (std::size_t p = 0; p < d.points.size(); ++p)
    if (d.points.positions[p].z > (n - 1) * h) power[p] = total / static_cast<double>(top);
  return power;
}

}  // namespace slmsim::bench
