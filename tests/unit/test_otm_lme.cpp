// OTM discretisation and LME shape functions (docs/reference.md §5.2 check values; thesis §4.1).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <tuple>
#include <vector>

#include "slmsim/core/error.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/lme.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

struct OneD {
  std::vector<Vec3> nodes{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}};
  std::vector<double> p = std::vector<double>(5);
  std::vector<Vec3> g = std::vector<Vec3>(5);
  LmeResult run(double gamma) {
    LmeParameters prm;
    prm.gamma = gamma;
    return lme_shape_functions({1.3, 0, 0}, nodes, gamma, prm, p, g, 1);
  }
};

}  // namespace

TEST(OtmLme, OneDimensionalCheckValuesGamma08) {
  OneD c;
  const auto r = c.run(0.8);
  ASSERT_TRUE(r.converged);
  const double p[] = {0.136662, 0.477368, 0.336658, 0.047935, 0.001378};
  const double dp[] = {-0.302420, -0.243778, 0.401151, 0.138715, 0.006333};
  for (int a = 0; a < 5; ++a) {
    EXPECT_NEAR(c.p[a], p[a], 1e-6) << a;
    EXPECT_NEAR(c.g[a].x, dp[a], 1e-6) << a;
  }
  EXPECT_NEAR(r.lambda.x, 0.029221, 1e-6);
}

TEST(OtmLme, OneDimensionalCheckValuesGamma18) {
  OneD c;
  const auto r = c.run(1.8);
  ASSERT_TRUE(r.converged);
  const double p[] = {0.034055, 0.636428, 0.324981, 0.004534, 0.000002};
  const double dp[] = {-0.154154, -0.664818, 0.792116, 0.026840, 0.000016};
  for (int a = 0; a < 5; ++a) {
    EXPECT_NEAR(c.p[a], p[a], 1e-6) << a;
    EXPECT_NEAR(c.g[a].x, dp[a], 1e-6) << a;
  }
  EXPECT_NEAR(r.lambda.x, -0.047896, 1e-6);
}

TEST(OtmLme, OneDimensionalCheckValuesGamma4TendsToLinear) {
  OneD c;
  const auto r = c.run(4.0);
  ASSERT_TRUE(r.converged);
  const double p[] = {0.000545, 0.698952, 0.300459, 0.000043, 0.0};
  for (int a = 0; a < 5; ++a) EXPECT_NEAR(c.p[a], p[a], 1e-6) << a;
  EXPECT_NEAR(r.lambda.x, -0.755728, 1e-6);
  OneD d;
  d.run(30.0);
  EXPECT_NEAR(d.p[1], 0.7, 1e-3);
  EXPECT_NEAR(d.p[2], 0.3, 1e-3);
}

TEST(OtmLme, TwoDimensionalCheckValues) {
  std::vector<Vec3> nodes;
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 5; ++i) nodes.push_back({double(i), double(j), 0});
  std::vector<double> p(25);
  std::vector<Vec3> g(25);
  LmeParameters prm;
  const auto r = lme_shape_functions({1.3, 2.6, 0}, nodes, 1.8, prm, p, g, 2);
  ASSERT_TRUE(r.converged);
  auto at = [&](int i, int j) { return p[j * 5 + i]; };
  EXPECT_NEAR(at(1, 3), 0.359555, 1e-6);
  EXPECT_NEAR(at(1, 2), 0.258122, 1e-6);
  EXPECT_NEAR(at(2, 3), 0.183601, 1e-6);
  EXPECT_NEAR(at(2, 2), 0.131806, 1e-6);
  EXPECT_NEAR(r.lambda.x, -0.047896, 1e-6);
  EXPECT_NEAR(r.lambda.y, 0.028563, 1e-6);
}

namespace {

// Partition of unity, linear reproduction and gradient consistency at every evaluation point.
void expect_consistency(const ShapeFunctions& sf, const std::vector<Vec3>& points,
                        const std::vector<Vec3>& nodes, double h) {
  double worst_pu = 0, worst_lin = 0, worst_gsum = 0, worst_gid = 0;
  for (std::size_t q = 0; q < sf.size(); ++q) {
    double s = 0;
    Vec3 x{0, 0, 0}, gs{0, 0, 0};
    double m[3][3] = {};
    for (std::size_t e = sf.offsets[q]; e < sf.offsets[q + 1]; ++e) {
      const Vec3& xa = nodes[sf.nodes[e]];
      s += sf.values[e];
      x += sf.values[e] * (xa - points[q]);  // relative coordinates: round-off relative to h
      gs += sf.gradients[e];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m[i][j] += (xa[i] - points[q][i]) * sf.gradients[e][j];
    }
    worst_pu = std::max(worst_pu, std::fabs(s - 1));
    worst_lin = std::max(worst_lin, norm(x) / h);
    worst_gsum = std::max(worst_gsum, norm(gs) * h);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) worst_gid = std::max(worst_gid, std::fabs(m[i][j] - (i == j ? 1.0 : 0.0)));
  }
  EXPECT_LT(worst_pu, 1e-12);
  EXPECT_LT(worst_lin, 1e-12);
  EXPECT_LT(worst_gsum, 1e-12);
  EXPECT_LT(worst_gid, 1e-12);
}

}  // namespace

TEST(OtmLme, ConsistencyToRoundOffOnASphere) {
  GeneratorSettings gs;
  gs.spacing = 2e-6;
  const Body body = sphere_body({1e-6, -3e-7, 2e-7}, 9.3e-6);
  const auto d = generate(body, gs);
  LmeParameters prm;
  const auto sf = build_shape_functions(d.points.positions, d.nodes.positions, d.spacing, prm);
  EXPECT_NEAR(sf.support_radius, 2e-6 * std::sqrt(-std::log(1e-6) / 1.8) * 1.01, 1e-18);
  EXPECT_LE(sf.max_newton_iterations, 20);
  expect_consistency(sf, d.points.positions, d.nodes.positions, d.spacing);
  // Also at arbitrary points inside the hull (surface quadrature points).
  std::vector<Vec3> surface;
  for (int i = 0; i < 50; ++i) {
    const double z = -1 + (i + 0.5) / 25.0, phi = i * 2.399963;
    const double s = std::sqrt(1 - z * z);
    surface.push_back(Vec3{1e-6, -3e-7, 2e-7} + 9.3e-6 * Vec3{s * std::cos(phi), s * std::sin(phi), z});
  }
  const auto sfs = build_shape_functions(surface, d.nodes.positions, d.spacing, prm);
  expect_consistency(sfs, surface, d.nodes.positions, d.spacing);
}

TEST(OtmLme, SupportRadiusTable) {
  LmeParameters prm;
  prm.enlarge = 1.0;
  prm.gamma = 0.8;
  prm.tolerance = 1e-4;
  EXPECT_NEAR(support_radius(prm, 1.0), 3.39, 0.005);
  prm.gamma = 4.0;
  prm.tolerance = 1e-8;
  EXPECT_NEAR(support_radius(prm, 1.0), 2.15, 0.005);
}

TEST(OtmDiscretisation, VolumesSumExactly) {
  GeneratorSettings gs;
  gs.spacing = 3e-6;
  gs.density = 7000;
  const double pi = std::numbers::pi;
  {
    const Body b = sphere_body({0, 0, 0}, 20e-6);
    const auto d = generate(b, gs);
    const double exact = 4.0 / 3.0 * pi * 8e-15;
    EXPECT_NEAR(d.points.total_volume(), exact, 1e-15 * exact);
    EXPECT_NEAR(d.points.total_mass(), 7000 * exact, 1e-13 * 7000 * exact);
    // Raw lattice volume fraction error small: the scale is close to 1.
    EXPECT_GT(d.points.size(), 1000u);
  }
  {
    const Body b = box_body({0, 0, 0}, {30e-6, 12e-6, 9e-6});
    const auto d = generate(b, gs);
    EXPECT_EQ(d.points.size(), 10u * 4u * 3u);
    EXPECT_EQ(d.nodes.size(), 11u * 5u * 4u);
    EXPECT_NEAR(d.points.total_volume(), 30e-6 * 12e-6 * 9e-6, 1e-30);
  }
  {
    // Two particles on a bed (thesis §4.3): sphere caps sunk into the box by 1 µm.
    Body b = box_body({-60e-6, -30e-6, -40e-6}, {60e-6, 30e-6, 0});
    b.spheres.push_back({{-20e-6, 0, 19e-6}, 20e-6});
    b.spheres.push_back({{20e-6, 0, 19e-6}, 20e-6});
    const double cap = pi * 1e-6 * 1e-6 * (3 * 20e-6 - 1e-6) / 3;
    const double lens = 0.0;  // spheres touch
    const double exact = 120e-6 * 60e-6 * 40e-6 + 2 * (4.0 / 3.0 * pi * 8e-15 - cap) - lens;
    EXPECT_NEAR(b.volume(), exact, 1e-12 * exact);
    const auto d = generate(b, gs);
    EXPECT_NEAR(d.points.total_volume(), exact, 1e-15 * exact);
  }
  {
    Body b;
    b.spheres.push_back({{0, 0, 0}, 1.0});
    b.spheres.push_back({{1.0, 0, 0}, 1.0});
    // Lens of two unit spheres at distance 1: 5π/12.
    EXPECT_NEAR(b.volume(), 2 * 4.0 / 3.0 * pi - 5 * pi / 12, 1e-14);
  }
}

TEST(OtmDiscretisation, UnsupportedOverlapIsRefused) {
  Body b = box_body({0, 0, 0}, {1, 1, 1});
  b.spheres.push_back({{1, 1, 1}, 0.5});  // a corner: not a single-face cap
  EXPECT_THROW(b.volume(), slmsim::Error);
}

TEST(OtmLme, NewtonConvergesWhereLogZIsNearlyZero) {
  // Regression: a point of the two-drop run (h = 5 µm, 22 nodes of the lattice around it) where
  // log Z ≈ −7.5e-4 at the solution. The backtracking tolerance used to be relative to |log Z|
  // alone, below the round-off of log Z, so every Newton step near the minimum was rejected and
  // |r| stalled at 4e-13 (γ = 4, tolerance 1e-14 in units of h/√γ): "outside the convex hull".
  const double h = 5e-6;
  const Vec3 x{-5.20503e-06, -4.9253e-06, -9.39184e-06};
  LmeParameters prm;
  prm.gamma = 4.0;
  const int idx[22][3] = {{-1, -1, -3}, {0, -1, -3},  {-1, 0, -3},  {0, 0, -3},  {-2, -2, -2}, {-1, -2, -2},
                          {0, -2, -2},  {-2, -1, -2}, {-1, -1, -2}, {0, -1, -2}, {-2, 0, -2},  {-1, 0, -2},
                          {0, 0, -2},   {-2, -2, -1}, {-1, -2, -1}, {0, -2, -1}, {-2, -1, -1}, {-1, -1, -1},
                          {0, -1, -1},  {-2, 0, -1},  {-1, 0, -1},  {0, 0, -1}};
  std::vector<Vec3> nodes;
  for (const auto& i : idx) nodes.push_back(Vec3{i[0] * h, i[1] * h, i[2] * h});
  for (const Vec3& y : nodes) ASSERT_LE(norm(y - x), support_radius(prm, h));
  ASSERT_EQ(nodes.size(), 22u);
  std::vector<double> p(nodes.size());
  std::vector<Vec3> g(nodes.size());
  const LmeResult res = lme_shape_functions(x, nodes, prm.gamma / (h * h), prm, p, g);
  EXPECT_TRUE(res.converged);
  EXPECT_LE(res.iterations, 12);
  double s = 0.0;
  Vec3 first{0, 0, 0};
  for (std::size_t a = 0; a < nodes.size(); ++a) {
    s += p[a];
    first += p[a] * nodes[a];
  }
  EXPECT_NEAR(s, 1.0, 1e-14);
  EXPECT_LT(norm(first - x), 1e-14 * h);
}

TEST(OtmDiscretisation, LatticeNodesAroundReproduceTheGeneratorAndKeepTheMargin) {
  // margin 0: the corners of the points' cells, i.e. exactly the generator's nodes.
  GeneratorSettings gs;
  gs.spacing = 2e-6;
  gs.points_per_edge = 2;
  gs.origin = {0.5e-6, -0.25e-6, 0.0};
  Body body = sphere_body({1e-6, 0, 0}, 7e-6);
  body.spheres.push_back({{12e-6, 0, 0}, 6e-6});
  const Discretisation d = generate(body, gs);
  EXPECT_EQ(d.origin.x, gs.origin.x);
  const std::vector<Vec3> same = lattice_nodes_around(d.points.positions, {}, d.origin, d.spacing, 0.0);
  ASSERT_EQ(same.size(), d.nodes.size());
  for (std::size_t a = 0; a < same.size(); ++a) EXPECT_EQ(norm(same[a] - d.nodes.positions[a]), 0.0) << a;
  // margin m: the cube of half-width m h around each point lies inside complete cells of nodes, and a
  // skipped point contributes nothing.
  const double h = 1.0, m = 0.1;
  std::vector<Vec3> pts;
  std::uint64_t state = 12345;
  const auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (int q = 0; q < 200; ++q) pts.push_back({4 * uniform() - 2, 4 * uniform() - 2, 4 * uniform() - 2});
  pts.push_back({40, 40, 40});
  std::vector<std::uint8_t> skip(pts.size(), 0);
  skip.back() = 1;
  const std::vector<Vec3> nodes = lattice_nodes_around(pts, skip, {0, 0, 0}, h, m);
  const auto has = [&](double i, double j, double k) {
    return std::any_of(nodes.begin(), nodes.end(),
                       [&](const Vec3& y) { return y.x == i && y.y == j && y.z == k; });
  };
  for (std::size_t a = 1; a < nodes.size(); ++a) {
    const Vec3 &u = nodes[a - 1], &v = nodes[a];
    EXPECT_TRUE(std::tie(u.z, u.y, u.x) < std::tie(v.z, v.y, v.x));  // sorted (z, y, x), unique
  }
  EXPECT_FALSE(has(40, 40, 40));
  for (std::size_t q = 0; q + 1 < pts.size(); ++q)
    for (int c = 0; c < 8; ++c) {
      const Vec3 y = pts[q] + m * Vec3{c & 1 ? 1.0 : -1.0, c & 2 ? 1.0 : -1.0, c & 4 ? 1.0 : -1.0};
      const double i = std::floor(y.x), j = std::floor(y.y), k = std::floor(y.z);
      for (int e = 0; e < 8; ++e)
        ASSERT_TRUE(has(i + (e & 1), j + ((e >> 1) & 1), k + ((e >> 2) & 1))) << q << " " << c;
    }
}

TEST(OtmLme, NearestPointDistancesMatchBruteForce) {
  std::vector<Vec3> pts;
  std::uint64_t state = 99;
  const auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (int q = 0; q < 300; ++q) pts.push_back({uniform(), uniform(), 0.3 * uniform()});
  std::vector<std::uint8_t> skip(pts.size(), 0);
  for (std::size_t q = 0; q < pts.size(); q += 7) skip[q] = 1;
  const std::vector<double> d = nearest_point_distances(pts, skip);
  for (std::size_t q = 0; q < pts.size(); ++q) {
    if (skip[q]) {
      EXPECT_TRUE(std::isinf(d[q]));
      continue;
    }
    double best = 1e300;
    for (std::size_t k = 0; k < pts.size(); ++k)
      if (k != q && !skip[k]) best = std::min(best, norm(pts[k] - pts[q]));
    EXPECT_DOUBLE_EQ(d[q], best) << q;
  }
  EXPECT_TRUE(std::isinf(nearest_point_distances(std::vector<Vec3>{{0, 0, 0}})[0]));
}
