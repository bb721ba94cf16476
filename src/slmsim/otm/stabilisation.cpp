#include "slmsim/otm/stabilisation.hpp"

#include <vector>

namespace slmsim::otm {

Eigen::MatrixXd hourglass_stiffness(std::span<const double> N, std::span<const Vec3> g,
                                    std::span<const Vec3> node_positions, const Vec3& point) {
  const std::span<const Vec3> xn = node_positions;
  const Vec3& xp = point;
  const auto n = static_cast<Eigen::Index>(N.size());
  Eigen::MatrixXd C(n, n);
  for (Eigen::Index m = 0; m < n; ++m) {
    const Vec3 dx = xn[static_cast<std::size_t>(m)] - xp;
    for (Eigen::Index l = 0; l < n; ++l)
      C(m, l) =
          (m == l ? 1.0 : 0.0) - N[static_cast<std::size_t>(l)] - dot(g[static_cast<std::size_t>(l)], dx);
  }
  Eigen::VectorXd w(n);
  for (Eigen::Index m = 0; m < n; ++m) w(m) = N[static_cast<std::size_t>(m)];
  const Eigen::MatrixXd WC = w.asDiagonal() * C;
  return C.transpose().lazyProduct(WC);  // coefficient-based: no threaded GEMM for small blocks
}

Eigen::SparseMatrix<double> hourglass_matrix(const ShapeFunctions& sf, std::span<const Vec3> node_positions,
                                             std::span<const Vec3> points, std::span<const double> c) {
  const std::span<const Vec3> xn = node_positions;
  std::vector<Eigen::Triplet<double>> t;
  std::vector<Vec3> local;
  for (std::size_t p = 0; p < sf.size(); ++p) {
    const std::size_t o = sf.offsets[p], n = sf.neighbours(p);
    local.resize(n);
    for (std::size_t m = 0; m < n; ++m) local[m] = xn[sf.nodes[o + m]];
    const Eigen::MatrixXd S =
        hourglass_stiffness(std::span<const double>(sf.values.data() + o, n),
                            std::span<const Vec3>(sf.gradients.data() + o, n), local, points[p]);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        t.emplace_back(static_cast<int>(sf.nodes[o + i]), static_cast<int>(sf.nodes[o + j]),
                       c[p] * S(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)));
  }
  Eigen::SparseMatrix<double> K(static_cast<Eigen::Index>(xn.size()), static_cast<Eigen::Index>(xn.size()));
  K.setFromTriplets(t.begin(), t.end());
  return K;
}

}  // namespace slmsim::otm
