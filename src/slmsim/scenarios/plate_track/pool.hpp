#pragma once
// Melt-pool probes of kind = "plate_track": the OTM temperature field T(x) = Σ_a N_a(x) Θ_a sampled
// on two fixed grids, the top surface (x, y) just below z = 0 and the symmetry plane (x, z) just
// beside y = 0, at spacing probe_spacing × h; the pool boundary is the isotherm T = T_m between two
// probes (linear), its largest width and depth refined by a parabola through the three widest columns.
#include <cstddef>
#include <vector>

#include "slmsim/analytic/melt_pool.hpp"
#include "slmsim/core/vec3.hpp"
#include "slmsim/otm/lme.hpp"

namespace slmsim::scenarios {

using PoolSize = analytic::PoolExtent;  // x along the plate

class PoolProbes {
 public:
  /// Plate x ∈ [0, length], y ∈ [0, half_width], z ∈ [−depth, 0]; probes within `inset` of the
  /// faces they sample (inside the nodes' hull).
  PoolProbes(double length, double half_width, double depth, double spacing, double inset,
             const std::vector<Vec3>& nodes, double h, const otm::LmeParameters& lme);
  PoolSize measure(const std::vector<double>& nodal_temperature, double melt_temperature);
  std::size_t size() const { return top_.size() + side_.size(); }
  /// The sampled fields of the last measure(): top (nx × ny, x fastest), side (nx × nz).
  const std::vector<double>& top() const { return t_top_; }
  const std::vector<double>& side() const { return t_side_; }
  const std::vector<Vec3>& top_points() const { return top_; }
  const std::vector<Vec3>& side_points() const { return side_; }
  std::size_t nx() const { return nx_; }
  std::size_t ny() const { return ny_; }
  std::size_t nz() const { return nz_; }

 private:
  std::size_t nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<Vec3> top_, side_;
  otm::ShapeFunctions sf_top_, sf_side_;
  std::vector<double> t_top_, t_side_;
  std::vector<double> xs_, ys_, zs_;
};

}  // namespace slmsim::scenarios
