// Surface points from the gradient of the LME-interpolated indicator (otm/surface_indicator.hpp):
// on a discretised sphere and box the flagged points are the outer layer of the exact geometry,
// deeper points are not flagged, and the normals −∇c/|∇c| agree with the analytic normals.
// The measured figures (printed) are quoted in docs/otm.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "slmsim/core/error.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/lme.hpp"
#include "slmsim/otm/surface_indicator.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

struct Case {
  Discretisation d;
  ShapeFunctions sf;
  IndicatorSurface s;
};

Case build(const Body& body, double h, const Vec3& origin = {0, 0, 0}) {
  GeneratorSettings g;
  g.spacing = h;
  g.origin = origin;
  Case c{generate(body, g), {}, {}};
  c.sf = build_shape_functions(c.d.points.positions, c.d.nodes.positions, h, LmeParameters{});
  c.s = indicator_surface(c.sf, c.d.points.volume, c.d.nodes.size());
  return c;
}

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(dot(normalized(a), normalized(b)), -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

struct Layers {
  double outer_min = 1e300, inner_max = 0.0;  // strength s over the outer layer / the interior
  std::size_t outer = 0, outer_flagged = 0, inner = 0, inner_flagged = 0, flagged_between = 0;
  double mean_angle = 0.0, max_angle = 0.0;
};

}  // namespace

// Sphere of radius 5h (the Table 1 particle's resolution) centred on a lattice point and off the
// lattice. Outer layer: depth R − |x_p − c| < h/2 (each such point's cell is cut by the surface);
// interior: depth > 3h/2. Between (h/2 … 3h/2) either is accepted. Normals: (x_p − c)/|x_p − c|.
TEST(OtmSurfaceIndicator, SphereOuterLayerAndNormals) {
  const double h = 4e-6, R = 20e-6;
  for (const Vec3 centre : {Vec3{0, 0, 0}, Vec3{0.3 * h, 0.17 * h, 0.41 * h}}) {
    const Case c = build(sphere_body(centre, R), h);
    Layers L;
    std::size_t n_angle = 0;
    for (std::size_t p = 0; p < c.d.points.size(); ++p) {
      const Vec3 x = c.d.points.positions[p];
      const double depth = R - norm(x - centre);
      const bool flagged = c.s.surface[p] != 0;
      if (depth < 0.5 * h) {
        ++L.outer;
        L.outer_flagged += flagged;
        L.outer_min = std::min(L.outer_min, c.s.strength[p]);
      } else if (depth > 1.5 * h) {
        ++L.inner;
        L.inner_flagged += flagged;
        L.inner_max = std::max(L.inner_max, c.s.strength[p]);
      } else {
        L.flagged_between += flagged;
      }
      if (flagged) {
        const double a = angle_deg(c.s.normal[p], x - centre);
        L.mean_angle += a;
        L.max_angle = std::max(L.max_angle, a);
        ++n_angle;
      }
    }
    L.mean_angle /= static_cast<double>(n_angle);
    std::printf(
        "sphere R = 5h, centre offset (%.2f, %.2f, %.2f) h: %zu points, %zu surface; outer layer %zu/%zu "
        "flagged (s >= %.3f), between %zu flagged, interior %zu/%zu flagged (s <= %.3f); normal error mean "
        "%.2f deg, max %.2f deg\n",
        centre.x / h, centre.y / h, centre.z / h, c.d.points.size(), c.s.count, L.outer_flagged, L.outer,
        L.outer_min, L.flagged_between, L.inner_flagged, L.inner, L.inner_max, L.mean_angle, L.max_angle);
    EXPECT_EQ(L.outer_flagged, L.outer);
    EXPECT_EQ(L.inner_flagged, 0u);
    EXPECT_LT(L.mean_angle, 3.0);
    EXPECT_LT(L.max_angle, 8.0);
    // The default threshold 0.2 has a margin of > 2 on both sides.
    EXPECT_GT(L.outer_min, 0.4);
    EXPECT_LT(L.inner_max, 0.1);
  }
}

// Box 10h × 9h × 8h with faces on lattice planes: points at cell centres, depth (distance to the
// nearest face) h/2 for the outer layer, ≥ 3h/2 inside. Analytic normal: the face normal on a face,
// the normalised sum of the face normals within h/2 on an edge or at a corner. Face points within
// 2h of another face see the edge in their support: their normals tilt towards it (counted apart).
TEST(OtmSurfaceIndicator, BoxOuterLayerAndNormals) {
  const double h = 1e-6;
  const Vec3 lo{0, 0, 0}, hi{10 * h, 9 * h, 8 * h};
  const Case c = build(box_body(lo, hi), h);
  Layers L;
  double face_mean = 0.0, face_max = 0.0, edge_mean = 0.0, edge_max = 0.0, near_mean = 0.0, near_max = 0.0;
  std::size_t nface = 0, nedge = 0, nnear = 0;
  for (std::size_t p = 0; p < c.d.points.size(); ++p) {
    const Vec3 x = c.d.points.positions[p];
    const double dist[6] = {x.x - lo.x, hi.x - x.x, x.y - lo.y, hi.y - x.y, x.z - lo.z, hi.z - x.z};
    const Vec3 face_n[6] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
    const double depth = *std::min_element(dist, dist + 6);
    Vec3 n{0, 0, 0};
    int faces = 0, near = 0;
    for (int k = 0; k < 6; ++k) {
      if (dist[k] < 0.51 * h) {
        n += face_n[k];
        ++faces;
      }
      if (dist[k] < 2.01 * h) ++near;
    }
    const bool flagged = c.s.surface[p] != 0;
    if (depth < 0.51 * h) {
      ++L.outer;
      L.outer_flagged += flagged;
      L.outer_min = std::min(L.outer_min, c.s.strength[p]);
      if (flagged) {
        const double a = angle_deg(c.s.normal[p], n);
        const int kind = faces > 1 ? 2 : near > 1 ? 1 : 0;
        (kind == 0 ? face_mean : kind == 1 ? near_mean : edge_mean) += a;
        double& m = kind == 0 ? face_max : kind == 1 ? near_max : edge_max;
        m = std::max(m, a);
        ++(kind == 0 ? nface : kind == 1 ? nnear : nedge);
      }
    } else {
      ++L.inner;
      L.inner_flagged += flagged;
      L.inner_max = std::max(L.inner_max, c.s.strength[p]);
    }
  }
  face_mean /= static_cast<double>(nface);
  near_mean /= static_cast<double>(nnear);
  edge_mean /= static_cast<double>(nedge);
  std::printf(
      "box 10h x 9h x 8h: %zu points, %zu surface; outer layer %zu/%zu flagged (s >= %.3f), interior %zu/%zu "
      "flagged (s <= %.3f); normal error: faces (>= 2h from other faces) mean %.4f deg, max %.4f deg (%zu "
      "points), faces near an edge mean %.2f deg, max %.2f deg (%zu), edges and corners mean %.2f deg, max "
      "%.2f deg (%zu)\n",
      c.d.points.size(), c.s.count, L.outer_flagged, L.outer, L.outer_min, L.inner_flagged, L.inner,
      L.inner_max, face_mean, face_max, nface, near_mean, near_max, nnear, edge_mean, edge_max, nedge);
  EXPECT_EQ(L.outer_flagged, L.outer);
  EXPECT_EQ(L.inner_flagged, 0u);
  EXPECT_LT(face_max, 1.0);
  EXPECT_LT(near_max, 10.0);
  EXPECT_LT(edge_max, 6.0);
  EXPECT_GT(L.outer_min, 0.4);
  EXPECT_LT(L.inner_max, 0.1);
}

// In the bulk the indicator is the global volume scale (1 to the LME tolerance) and its gradient
// vanishes; the nodal indicator integrates the body: Σ_a c_a h³ = Σ_p V_p (partition of unity).
TEST(OtmSurfaceIndicator, BulkValueAndPartitionOfUnity) {
  const double h = 1.0;
  const Case c = build(box_body({0, 0, 0}, {9, 9, 9}), h);
  double sum = 0.0;
  for (double v : c.s.nodal) sum += v;
  EXPECT_NEAR(sum * h * h * h, c.d.points.total_volume(), 1e-12 * c.d.points.total_volume());
  const Vec3 mid{4.5, 4.5, 4.5};
  for (std::size_t p = 0; p < c.d.points.size(); ++p) {
    if (norm(c.d.points.positions[p] - mid) < 0.1) {
      EXPECT_LT(c.s.strength[p], 1e-5);
    }
  }
  double cmax = 0.0;
  for (double v : c.s.nodal) cmax = std::max(cmax, v);
  EXPECT_NEAR(cmax, 1.0, 1e-5);
}

TEST(OtmSurfaceIndicator, RejectsBadInput) {
  const Case c = build(sphere_body({0, 0, 0}, 3.0), 1.0);
  EXPECT_THROW((void)indicator_surface(c.sf, {}, c.d.nodes.size()), Error);
  EXPECT_THROW((void)indicator_surface(c.sf, c.d.points.volume, c.d.nodes.size(), {0.0}), Error);
  EXPECT_THROW((void)indicator_surface(c.sf, c.d.points.volume, 3), Error);
}
