#include "slmsim/otm/surface_indicator.hpp"

#include <cmath>

#include "slmsim/core/error.hpp"

namespace slmsim::otm {

IndicatorSurface indicator_surface(const ShapeFunctions& shape_functions, std::span<const double> volumes,
                                   std::size_t node_count, const IndicatorSettings& settings) {
  const ShapeFunctions& sf = shape_functions;
  require(volumes.size() == sf.size(), "indicator surface: one volume per material point needed");
  require(settings.threshold > 0.0 && std::isfinite(settings.threshold),
          "indicator surface: the threshold must be > 0");
  require(sf.spacing > 0.0, "indicator surface: shape functions without a spacing");
  const std::size_t np = sf.size();
  const double h = sf.spacing, inv_h3 = 1.0 / (h * h * h);
  IndicatorSurface out;
  // c_a = Σ_p N_a(x_p) V_p / h³ (scatter in point order: the same sums for any thread count).
  out.nodal.assign(node_count, 0.0);
  for (std::size_t p = 0; p < np; ++p)
    for (std::size_t e = sf.offsets[p]; e < sf.offsets[p + 1]; ++e) {
      const std::uint32_t a = sf.nodes[e];
      require(a < node_count, "indicator surface: a shape-function node index exceeds the node count");
      out.nodal[a] += sf.values[e] * volumes[p];
    }
  for (double& c : out.nodal) c *= inv_h3;
  // ∇c(x_p) = Σ_a c_a ∇N_a(x_p); surface where |∇c| h > threshold, n_p = −∇c/|∇c|.
  out.gradient.assign(np, Vec3{0, 0, 0});
  out.strength.assign(np, 0.0);
  out.surface.assign(np, 0);
  out.normal.assign(np, Vec3{0, 0, 0});
  for (std::size_t p = 0; p < np; ++p) {
    Vec3 g{0, 0, 0};
    for (std::size_t e = sf.offsets[p]; e < sf.offsets[p + 1]; ++e)
      g += sf.gradients[e] * out.nodal[sf.nodes[e]];
    const double len = norm(g);
    out.gradient[p] = g;
    out.strength[p] = len * h;
    if (len * h > settings.threshold) {
      out.surface[p] = 1;
      out.normal[p] = g * (-1.0 / len);
      ++out.count;
    }
  }
  return out;
}

}  // namespace slmsim::otm
