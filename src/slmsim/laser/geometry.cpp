#include "slmsim/laser/geometry.hpp"

#include <cmath>
#include <string>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"

namespace slmsim::laser {

void AbsorberView::validate() const {
  require(radii.size() == centres.size(), "absorber view: " + std::to_string(centres.size()) +
                                              " centres but " + std::to_string(radii.size()) + " radii");
  require(volumes.empty() || volumes.size() == centres.size(),
          "absorber view: volumes must be empty or one per absorber");
  require(normals.empty() || normals.size() == centres.size(),
          "absorber view: normals must be empty or one per absorber");
  for (std::size_t i = 0; i < centres.size(); ++i) {
    if (!(radii[i] > 0.0 && std::isfinite(radii[i])) || !is_finite(centres[i]))
      throw Error("absorber " + std::to_string(i) + ": radius must be > 0 and the centre finite");
    if (!volumes.empty() && !(volumes[i] >= 0.0 && std::isfinite(volumes[i])))
      throw Error("absorber " + std::to_string(i) + ": volume must be >= 0");
    if (!normals.empty() && !(is_finite(normals[i]) && norm2(normals[i]) > 0.0))
      throw Error("absorber " + std::to_string(i) + ": normal must be finite and non-zero");
  }
}

double AbsorberView::volume(std::size_t i) const {
  if (!volumes.empty()) return volumes[i];
  const double r = radii[i];
  return 4.0 / 3.0 * constants::pi * r * r * r;
}

Box AbsorberView::bounds() const {
  Box b;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const Vec3 r{radii[i], radii[i], radii[i]};
    b.expand(centres[i] - r);
    b.expand(centres[i] + r);
  }
  return b;
}

}  // namespace slmsim::laser
