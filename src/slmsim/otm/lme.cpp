#include "slmsim/otm/lme.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

#include "slmsim/core/error.hpp"

namespace slmsim::otm {

double support_radius(const LmeParameters& parameters, double spacing) {
  const LmeParameters& prm = parameters;
  require(prm.gamma > 0.0, "LME: gamma must be positive");
  require(prm.tolerance > 0.0 && prm.tolerance < 1.0, "LME: the tolerance must be in (0, 1)");
  require(prm.enlarge >= 1.0, "LME: the enlarge factor must be ≥ 1");
  return spacing * std::sqrt(-std::log(prm.tolerance) / prm.gamma) * prm.enlarge;
}

namespace {

// log Z and the weights for a given λ (stable: shift by the largest exponent).
double evaluate(const Vec3& x, std::span<const Vec3> nodes, double beta, const Eigen::Vector3d& lambda,
                int dim, std::span<double> p, Eigen::Vector3d& r, Eigen::Matrix3d& J) {
  const std::size_t n = nodes.size();
  double fmax = -std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < n; ++a) {
    double d2 = 0.0, ld = 0.0;
    for (int k = 0; k < dim; ++k) {
      const double dx = x[k] - nodes[a][k];
      d2 += dx * dx;
      ld += lambda[k] * dx;
    }
    p[a] = -beta * d2 + ld;
    fmax = std::max(fmax, p[a]);
  }
  double z = 0.0;
  for (std::size_t a = 0; a < n; ++a) {
    p[a] = std::exp(p[a] - fmax);
    z += p[a];
  }
  r.setZero();
  J.setZero();
  for (std::size_t a = 0; a < n; ++a) {
    p[a] /= z;
    Eigen::Vector3d dx = Eigen::Vector3d::Zero();
    for (int k = 0; k < dim; ++k) dx[k] = x[k] - nodes[a][k];
    r += p[a] * dx;
    J += p[a] * dx * dx.transpose();
  }
  J -= r * r.transpose();
  for (int k = dim; k < 3; ++k) J(k, k) = 1.0;
  return std::log(z) + fmax;
}

}  // namespace

LmeResult lme_shape_functions(const Vec3& x, std::span<const Vec3> nodes, double beta,
                              const LmeParameters& parameters, std::span<double> p, std::span<Vec3> gradients,
                              int dim) {
  const LmeParameters& prm = parameters;
  LmeResult res;
  const std::size_t n = nodes.size();
  if (n == 0 || p.size() != n) return res;
  const double h = std::sqrt(1.0 / beta);  // length scale for the stopping test (γ-free up to √γ)
  Eigen::Vector3d lambda = Eigen::Vector3d::Zero(), r;
  Eigen::Matrix3d J;
  double logz = evaluate(x, nodes, beta, lambda, dim, p, r, J);
  int extra = 0;  // one more step after the tolerance is met (round-off level residual)
  for (int it = 0; it < prm.max_iterations; ++it) {
    res.iterations = it;
    if (r.norm() <= prm.newton_tolerance * h) {
      if (extra++ >= 1) {
        res.converged = true;
        break;
      }
    }
    const Eigen::Vector3d step = -J.ldlt().solve(r);
    if (!step.allFinite()) break;
    // Backtracking on log Z (convex in λ); trust length |Δλ| ≤ 10/h.
    double t = std::min(1.0, 10.0 / (h * step.norm() + 1e-300));
    Eigen::Vector3d trial = lambda + t * step;
    Eigen::Vector3d r_new;
    Eigen::Matrix3d J_new;
    double logz_new = evaluate(x, nodes, beta, trial, dim, p, r_new, J_new);
    int cuts = 0;
    // An increase of log Z within its round-off (≈ 1e-16 × the O(1) exponents) is not an ascent:
    // near the minimum the decrease ½ rᵀJ⁻¹r falls below it, and a tolerance relative to |log Z| alone
    // (which may be ≈ 0) rejected every Newton step there, stalling |r| at ~1e-13 h.
    while (logz_new > logz + 1e-13 * (1.0 + std::fabs(logz)) && cuts < 30 &&
           r.norm() > prm.newton_tolerance * h) {
      t *= 0.5;
      trial = lambda + t * step;
      logz_new = evaluate(x, nodes, beta, trial, dim, p, r_new, J_new);
      ++cuts;
    }
    lambda = trial;
    logz = logz_new;
    r = r_new;
    J = J_new;
  }
  if (!res.converged && r.norm() <= prm.newton_tolerance * h) res.converged = true;
  res.lambda = {lambda[0], lambda[1], lambda[2]};
  res.residual = r.norm();
  if (!gradients.empty()) {
    const Eigen::Matrix3d Jinv = J.inverse();
    for (std::size_t a = 0; a < n; ++a) {
      Eigen::Vector3d dx = Eigen::Vector3d::Zero();
      for (int k = 0; k < dim; ++k) dx[k] = x[k] - nodes[a][k];
      const Eigen::Vector3d g = -p[a] * (Jinv * dx);
      gradients[a] = {dim > 0 ? g[0] : 0.0, dim > 1 ? g[1] : 0.0, dim > 2 ? g[2] : 0.0};
    }
  }
  return res;
}

double ShapeFunctions::interpolate(std::size_t q, std::span<const double> nodal) const {
  double s = 0.0;
  for (std::size_t e = offsets[q]; e < offsets[q + 1]; ++e) s += values[e] * nodal[nodes[e]];
  return s;
}

namespace {

struct NodeCloud {
  std::span<const Vec3> pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][static_cast<int>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, NodeCloud>, NodeCloud, 3>;

}  // namespace

ShapeFunctions build_shape_functions(std::span<const Vec3> points, std::span<const Vec3> node_positions,
                                     double spacing, const LmeParameters& parameters,
                                     std::span<const std::uint8_t> skip,
                                     std::vector<std::size_t>* failed_out) {
  const LmeParameters& prm = parameters;
  require(skip.empty() || skip.size() == points.size(), "LME: one skip flag per point expected");
  require(spacing > 0.0, "LME: the nodal spacing must be positive");
  require(node_positions.size() < std::numeric_limits<std::uint32_t>::max(), "LME: too many nodes");
  ShapeFunctions sf;
  sf.spacing = spacing;
  sf.beta = prm.gamma / (spacing * spacing);
  sf.support_radius = support_radius(prm, spacing);
  const std::size_t np = points.size();
  NodeCloud cloud{node_positions};
  KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  std::vector<std::vector<std::uint32_t>> lists(np);
  const double r2 = sf.support_radius * sf.support_radius;
#pragma omp parallel
  {
    std::vector<std::pair<unsigned int, double>> matches;
#pragma omp for schedule(static)
    for (std::size_t q = 0; q < np; ++q) {
      if (!skip.empty() && skip[q]) continue;
      const double query[3] = {points[q].x, points[q].y, points[q].z};
      matches.clear();
      tree.radiusSearch(query, r2, matches, nanoflann::SearchParams(32, 0.0, false));
      auto& l = lists[q];
      l.resize(matches.size());
      for (std::size_t m = 0; m < matches.size(); ++m) l[m] = static_cast<std::uint32_t>(matches[m].first);
      std::sort(l.begin(), l.end());
    }
  }
  sf.offsets.assign(np + 1, 0);
  for (std::size_t q = 0; q < np; ++q) sf.offsets[q + 1] = sf.offsets[q] + lists[q].size();
  sf.nodes.resize(sf.offsets[np]);
  sf.values.resize(sf.offsets[np]);
  sf.gradients.resize(sf.offsets[np]);
  std::vector<int> failed(np, 0), iterations(np, 0);
#pragma omp parallel
  {
    std::vector<Vec3> local;
#pragma omp for schedule(dynamic, 64)
    for (std::size_t q = 0; q < np; ++q) {
      const auto& l = lists[q];
      const std::size_t o = sf.offsets[q];
      std::copy(l.begin(), l.end(), sf.nodes.begin() + static_cast<std::ptrdiff_t>(o));
      if (!skip.empty() && skip[q]) continue;
      if (l.size() < 4) {
        failed[q] = 1;
        continue;
      }
      local.resize(l.size());
      for (std::size_t m = 0; m < l.size(); ++m) local[m] = node_positions[l[m]];
      const LmeResult res = lme_shape_functions(points[q], local, sf.beta, prm,
                                                std::span<double>(sf.values.data() + o, l.size()),
                                                std::span<Vec3>(sf.gradients.data() + o, l.size()));
      iterations[q] = res.iterations;
      if (!res.converged) failed[q] = 2;
    }
  }
  if (failed_out) failed_out->clear();
  for (std::size_t q = 0; q < np; ++q) {
    if (failed[q] != 0 && failed_out) {
      failed_out->push_back(q);
      continue;
    }
    if (failed[q] == 1)
      throw Error(
          fmt::format("LME: point {} at ({:g}, {:g}, {:g}) m has {} nodes within the support radius {:g} m "
                      "(at least 4 needed)",
                      q, points[q].x, points[q].y, points[q].z, lists[q].size(), sf.support_radius),
          ErrorKind::physics);
    if (failed[q] == 2)
      throw Error(
          fmt::format(
              "LME: Newton did not converge at point {} ({:g}, {:g}, {:g}) m: is it outside the convex "
              "hull of its {} neighbour nodes?",
              q, points[q].x, points[q].y, points[q].z, lists[q].size()),
          ErrorKind::physics);
    sf.max_newton_iterations = std::max(sf.max_newton_iterations, iterations[q]);
  }
  return sf;
}

std::vector<double> nearest_point_distances(std::span<const Vec3> points,
                                            std::span<const std::uint8_t> skip) {
  require(skip.empty() || skip.size() == points.size(),
          "nearest_point_distances: one skip flag per point expected");
  std::vector<Vec3> alive;
  std::vector<std::size_t> id;
  for (std::size_t q = 0; q < points.size(); ++q)
    if (skip.empty() || !skip[q]) {
      alive.push_back(points[q]);
      id.push_back(q);
    }
  std::vector<double> out(points.size(), std::numeric_limits<double>::infinity());
  if (alive.size() < 2) return out;
  NodeCloud cloud{alive};
  KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  for (std::size_t k = 0; k < alive.size(); ++k) {
    const double query[3] = {alive[k].x, alive[k].y, alive[k].z};
    unsigned int idx[2];
    double d2[2];
    const std::size_t found = tree.knnSearch(query, 2, idx, d2);
    // The query point itself is one of the two (distance 0); a coincident partner also gives 0.
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t m = 0; m < found; ++m)
      if (idx[m] != k) best = std::min(best, std::sqrt(d2[m]));
    out[id[k]] = best;
  }
  return out;
}

}  // namespace slmsim::otm
