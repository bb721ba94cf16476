#pragma once
// The extent of a melt pool, measured or computed: its ends on the beam's axis and its largest width
// and depth with where along the axis they are. Filled in one place from the axis ends and the two
// maxima, by the Eagar–Tsai pool (eagar_tsai.hpp) and the probes of kind = "plate_track"
// (scenarios/plate_track/pool.hpp), so the two are compared field by field.
#include <utility>

namespace slmsim::analytic {

struct PoolExtent {
  double length = 0.0, width = 0.0, depth = 0.0;  // m (width: both halves)
  double front = 0.0, rear = 0.0;                 // x (or ξ) of the pool's ends on the axis (m)
  double width_at = 0.0, depth_at = 0.0;          // x of the largest width and depth (m)
};

/// From the axis ends and the (x, value) of the largest half width and of the largest depth:
/// length = front − rear, width = 2 × the half width.
inline PoolExtent pool_extent(double front, double rear, std::pair<double, double> widest_half,
                              std::pair<double, double> deepest) {
  PoolExtent e;
  e.front = front;
  e.rear = rear;
  e.length = front - rear;
  e.width = 2.0 * widest_half.second;
  e.width_at = widest_half.first;
  e.depth = deepest.second;
  e.depth_at = deepest.first;
  return e;
}

}  // namespace slmsim::analytic
