// Thermo-mechanical OTM (otm/tm_solver.hpp; thesis §4.1; docs/reference.md §5.1, §5.3, §5.4): patch tests
// (homogeneous deformation reproduced exactly, rigid rotation leaves stresses and volumes unchanged),
// linear momentum conserved, free thermal expansion against the analytical strain, the coupled
// Jacobian against finite differences of the residual, quadratic Newton convergence, the thermal
// energy ledger, and the hourglass mode that the stabilisation removes.
// Iron data (docs/materials.md §1–2) on 5 µm cells; bodies of a few cells keep each test well under a second.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "slmsim/core/error.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/lme.hpp"
#include "slmsim/otm/mechanics.hpp"
#include "slmsim/otm/stabilisation.hpp"
#include "slmsim/otm/tm_solver.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

constexpr double kH = 5e-6;  // m

Discretisation block(int cells, double theta = 300.0) {
  GeneratorSettings gs;
  gs.spacing = kH;
  gs.density = 7874.0;
  gs.initial_temperature = theta;
  return generate(box_body({0, 0, 0}, {cells * kH, cells * kH, cells * kH}), gs);
}

TmSettings settings(bool thermal) {
  TmSettings s;
  s.thermal = thermal;
  s.lme.gamma = 4.0;  // compact support (32 nodes per point) keeps the tests fast
  return s;
}

Eigen::Matrix3d rotation(double angle, Eigen::Vector3d axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

// Full unknown vector of the affine increment u = (A − I)(x − c) + t for all nodes.
Eigen::VectorXd affine_increment(const Discretisation& d, int nd, const Eigen::Matrix3d& A,
                                 const Eigen::Vector3d& c, const Eigen::Vector3d& t) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(nd * d.nodes.size()));
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3& p = d.nodes.positions[a];
    const Eigen::Vector3d u = (A - Eigen::Matrix3d::Identity()) * (Eigen::Vector3d(p.x, p.y, p.z) - c) + t;
    x.segment<3>(static_cast<Eigen::Index>(nd * a)) = u;
    if (nd == 4) x(static_cast<Eigen::Index>(nd * a + 3)) = d.nodes.temperature[a];
  }
  return x;
}

}  // namespace

TEST(OtmMechanicsPatch, HomogeneousDeformationIsReproducedExactly) {
  const auto mat = material::preset("iron");
  auto d = block(4);
  const auto x0 = d.points.positions;
  const auto v0 = d.points.volume;
  ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), settings(false));
  Eigen::Matrix3d A;
  A << 1.05, 0.02, -0.01, 0.03, 0.97, 0.02, 0.00, -0.02, 1.03;
  const Eigen::Vector3d c(1e-5, 1e-5, 1e-5), t(2e-7, -1e-7, 3e-7);
  // Two increments (the second on the rebuilt LME functions of the moved nodes): F = A².
  solver.commit(1e-7, affine_increment(d, 3, A, c, t));
  const Eigen::Vector3d c2 = c + t;
  solver.commit(1e-7, affine_increment(d, 3, A, c2, Eigen::Vector3d::Zero()));
  const Eigen::Matrix3d A2 = A * A;
  double ef = 0.0, ex = 0.0, ev = 0.0;
  for (std::size_t p = 0; p < d.points.size(); ++p) {
    ef = std::max(ef, (solver.point_mechanics().F[p] - A2).cwiseAbs().maxCoeff());
    const Eigen::Vector3d X(x0[p].x, x0[p].y, x0[p].z);
    const Eigen::Vector3d expect = A * (A * (X - c) + c + t - c2) + c2;
    const Vec3& xp = d.points.positions[p];
    ex = std::max(ex, (Eigen::Vector3d(xp.x, xp.y, xp.z) - expect).cwiseAbs().maxCoeff());
    ev = std::max(ev, std::abs(d.points.volume[p] / (v0[p] * A2.determinant()) - 1.0));
    EXPECT_NEAR(d.points.density[p], d.points.mass[p] / d.points.volume[p], 1e-12 * d.points.density[p]);
  }
  std::printf("[patch] max |F - A^2| %.2e, max |x_p - A^2 X| %.2e m, max volume error %.2e\n", ef, ex, ev);
  EXPECT_LT(ef, 1e-12);
  EXPECT_LT(ex, 1e-12 * kH);
  EXPECT_LT(ev, 1e-12);
}

TEST(OtmMechanicsPatch, RigidRotationLeavesStressesAndVolumesUnchanged) {
  const auto mat = material::preset("iron");
  auto d = block(3);
  ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), settings(false));
  Eigen::Matrix3d U;
  U << 1.004, 0.001, 0.0, 0.001, 0.998, 0.0005, 0.0, 0.0005, 1.002;
  const Eigen::Vector3d c(7.5e-6, 7.5e-6, 7.5e-6);
  solver.commit(1e-7, affine_increment(d, 3, U, c, Eigen::Vector3d::Zero()));
  const auto sigma0 = solver.point_mechanics().cauchy;
  const auto vol0 = d.points.volume;
  // Ten finite rotation increments of 9° about a skew axis (LME rebuilt after each).
  const Eigen::Matrix3d R = rotation(M_PI / 20, {1, -2, 0.5});
  Eigen::Matrix3d Rtot = Eigen::Matrix3d::Identity();
  for (int k = 0; k < 10; ++k) {
    solver.commit(1e-7, affine_increment(d, 3, R, c, Eigen::Vector3d::Zero()));
    Rtot = R * Rtot;
  }
  double es = 0.0, ev = 0.0, smax = 0.0;
  for (std::size_t p = 0; p < d.points.size(); ++p) {
    const Eigen::Matrix3d expect = Rtot * sigma0[p] * Rtot.transpose();
    es = std::max(es, (solver.point_mechanics().cauchy[p] - expect).cwiseAbs().maxCoeff());
    smax = std::max(smax, sigma0[p].cwiseAbs().maxCoeff());
    ev = std::max(ev, std::abs(d.points.volume[p] / vol0[p] - 1.0));
  }
  std::printf("[rotation] 90 deg: max |sigma - R sigma0 R^T| / max|sigma0| %.2e, max volume change %.2e\n",
              es / smax, ev);
  EXPECT_GT(smax, 1e8);  // the pre-stress is real (Pa)
  EXPECT_LT(es, 1e-9 * smax);
  EXPECT_LT(ev, 1e-12);
}

TEST(OtmMechanicsSolver, LinearMomentumIsConservedWithoutExternalForces) {
  const auto mat = material::preset("iron");
  for (const double theta : {300.0, 2000.0}) {  // solid and liquid (with surface tension)
    auto d = block(3, theta);
    ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), settings(false));
    solver.detect_surface({}, 6 * 9 * kH * kH);
    for (std::size_t a = 0; a < d.nodes.size(); ++a) {
      const Vec3& x = d.nodes.positions[a];
      // translation + spin + shear (m/s)
      solver.velocities()[a] = Vec3{1.0, -0.5, 0.2} +
                               1e5 * cross(Vec3{0.3, 0.1, 1.0}, x - Vec3{7e-6, 7e-6, 7e-6}) +
                               Vec3{2e5 * x.z, 0.0, 0.0};
    }
    const Vec3 p0 = solver.momentum();
    for (int k = 0; k < 4; ++k) solver.step(2e-8);
    const Vec3 p1 = solver.momentum();
    const double err = norm(p1 - p0) / norm(p0);
    std::printf("[momentum] Θ = %.0f K: relative change %.2e after 4 steps\n", theta, err);
    EXPECT_LT(err, 1e-10);
  }
}

TEST(OtmMechanicsSolver, FreeThermalExpansionMatchesTheAnalyticalStrain) {
  const auto mat = material::preset("iron");
  const auto p = mechanics_parameters(mat);
  const double dtheta = 800.0;
  auto d = block(4, 300.0 + dtheta);  // heated block, stress-free at 300 K
  const auto x0 = d.points.positions;
  ThermoMechanicalSolver solver(d, mat, p, settings(false));
  // Quasi-static: Δt = 1 µs ≫ the acoustic time h/c ≈ 1 ns, backward Euler damps the transient.
  for (int k = 0; k < 4; ++k) solver.step(1e-6);
  const double lambda = std::cbrt(free_expansion_volume_ratio(p.expansion, dtheta));
  // Centroid of the points does not move (no net force), so x_p = c + λ (X_p − c).
  const Vec3 c{1e-5, 1e-5, 1e-5};
  double ef = 0.0, ex = 0.0;
  for (std::size_t q = 0; q < d.points.size(); ++q) {
    ef = std::max(
        ef, (solver.point_mechanics().F[q] - lambda * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff());
    ex = std::max(ex, norm(d.points.positions[q] - (c + lambda * (x0[q] - c))));
  }
  std::printf(
      "[expansion] dTheta %.0f K: strain %.6e (alpha dTheta %.6e), max |F - lambda I| %.2e, max position "
      "error %.2e m\n",
      dtheta, lambda - 1.0, p.expansion * dtheta, ef, ex);
  EXPECT_LT(ef, 1e-6 * (lambda - 1.0));
  EXPECT_LT(ex, 1e-6 * (lambda - 1.0) * kH);
}

namespace {

struct BlockErrors {
  double uu = 0, ut = 0, tu = 0, tt = 0;
};

// Relative error of the assembled Jacobian against central differences of the residual, per block.
BlockErrors jacobian_error(double theta_lo, double theta_hi, bool print) {
  const auto mat = material::preset("iron");
  auto d = block(3, theta_lo);
  for (std::size_t a = 0; a < d.nodes.size(); ++a)  // a temperature gradient across the block
    d.nodes.temperature[a] = theta_lo + (theta_hi - theta_lo) * d.nodes.positions[a].z / (3 * kH);
  TmSettings s = settings(true);
  s.thermal_stabilisation = 0.05;
  ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), s);
  solver.detect_surface({}, 54 * kH * kH);
  // A prescribed non-affine increment (1 % of h) gives a deformed state with non-trivial F_n,
  // surface normals and nodal velocities u/Δt.
  const double dt = 1e-8;
  {
    Eigen::VectorXd x0 = solver.predictor(dt);
    for (std::size_t a = 0; a < d.nodes.size(); ++a) {
      const Vec3& x = d.nodes.positions[a];
      const auto b = static_cast<Eigen::Index>(solver.dofs_per_node() * a);
      x0(b) += 1e-2 * kH * std::sin(x.y / kH);
      x0(b + 1) += 1e-2 * kH * std::cos(x.z / kH);
      x0(b + 2) += 1e-2 * kH * std::sin(x.x / kH);
    }
    solver.commit(dt, x0);
  }
  Eigen::VectorXd x = solver.predictor(dt);
  const int nd = solver.dofs_per_node();
  for (Eigen::Index i = 0; i < x.size(); ++i)
    x(i) += (i % nd < 3 ? 1e-3 * kH : 0.5) * std::sin(1.7 * static_cast<double>(i));
  std::vector<double> power(d.points.size(), 0.0);
  for (std::size_t p = 0; p < power.size(); ++p) power[p] = 1e-3 * (1.0 + std::cos(static_cast<double>(p)));
  Eigen::VectorXd r, rp, rm;
  Eigen::SparseMatrix<double> K;
  solver.evaluate(dt, x, r, &K, power, false);
  const Eigen::MatrixXd Kd(K);
  Eigen::MatrixXd Kfd(Kd.rows(), Kd.cols());
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double step = (j % nd < 3) ? 1e-7 * kH : 1e-4;
    Eigen::VectorXd xp = x, xm = x;
    xp(j) += step;
    xm(j) -= step;
    solver.evaluate(dt, xp, rp, nullptr, power, false);
    solver.evaluate(dt, xm, rm, nullptr, power, false);
    Kfd.col(j) = (rp - rm) / (2 * step);
  }
  BlockErrors e;
  for (int bi = 0; bi < 2; ++bi)
    for (int bj = 0; bj < 2; ++bj) {
      double err = 0.0, scale = 0.0;
      for (Eigen::Index i = 0; i < Kd.rows(); ++i)
        for (Eigen::Index j = 0; j < Kd.cols(); ++j) {
          if ((i % nd < 3) != (bi == 0) || (j % nd < 3) != (bj == 0)) continue;
          err = std::max(err, std::abs(Kd(i, j) - Kfd(i, j)));
          scale = std::max(scale, std::abs(Kd(i, j)));
        }
      const double rel = err / scale;
      (bi == 0 ? (bj == 0 ? e.uu : e.ut) : (bj == 0 ? e.tu : e.tt)) = rel;
    }
  if (print)
    std::printf(
        "[jacobian] %.0f-%.0f K: relative FD error uu %.2e, u-theta %.2e, theta-u %.2e, theta-theta %.2e\n",
        theta_lo, theta_hi, e.uu, e.ut, e.tu, e.tt);
  return e;
}

}  // namespace

TEST(OtmMechanicsSolver, CoupledJacobianMatchesFiniteDifferences) {
  // Solid (with k(Θ), surface tension, both stabilisations), melting interval (φ between 0 and 1),
  // liquid (viscous).
  for (const auto& [lo, hi] :
       {std::pair{900.0, 1150.0}, std::pair{1807.5, 1810.5}, std::pair{1900.0, 2100.0}}) {
    const BlockErrors e = jacobian_error(lo, hi, true);
    EXPECT_LT(e.uu, 1e-5) << lo;
    EXPECT_LT(e.ut, 1e-5) << lo;
    EXPECT_LT(e.tu, 1e-5) << lo;
    EXPECT_LT(e.tt, 1e-5) << lo;
  }
}

TEST(OtmMechanicsSolver, NewtonConvergesQuadratically) {
  const auto mat = material::preset("iron");
  auto d = block(3, 500.0);
  for (std::size_t a = 0; a < d.nodes.size(); ++a)
    d.nodes.temperature[a] = 500.0 + 200.0 * d.nodes.positions[a].z / (3 * kH);
  TmSettings s = settings(true);
  s.residual_tolerance = 1e-15;
  s.displacement_tolerance = 1e-14;
  s.temperature_tolerance = 1e-12;
  ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), s);
  // A large, non-affine velocity field: the step is geometrically non-linear (|ΔF − I| ~ 0.04).
  for (std::size_t a = 0; a < d.nodes.size(); ++a) {
    const Vec3& x = d.nodes.positions[a];
    solver.velocities()[a] = Vec3{20 * std::sin(x.y / kH), 20 * std::cos(x.z / kH), 20 * std::sin(x.x / kH)};
  }
  const auto rep = solver.step(1e-8);
  const auto& h = rep.residual_history;
  std::printf("[newton] scaled residuals:");
  for (const double v : h) std::printf(" %.3e", v / h[0]);
  std::printf("\n");
  // Ratios log(e_{k+1}) / log(e_k), e_k = r_k / r_0, where e_k < 1e-2 and e_{k+1} > 1e-10 (above round-off).
  // (The merit weighs each row by its tolerance since the physical-unit fix, tm_solver.cpp; the first two
  // iterates are before the quadratic range: 1, 4.8e-2, 3.1e-2 (a damped step), 2.7e-5, 1.0e-8, 8.8e-14.)
  int measured = 0;
  for (std::size_t k = 1; k + 1 < h.size(); ++k) {
    const double ek = h[k] / h[0], ek1 = h[k + 1] / h[0];
    if (ek < 1e-2 && ek1 > 1e-10) {
      const double ratio = std::log(ek1) / std::log(ek);
      std::printf("[newton] k = %zu: log(e_k+1)/log(e_k) = %.2f\n", k, ratio);
      EXPECT_GT(ratio, 1.7);
      ++measured;
    }
  }
  EXPECT_GE(measured, 1);
  EXPECT_TRUE(rep.converged);
}

TEST(OtmMechanicsSolver, ThermalEnergyLedgerCloses) {
  const auto mat = material::preset("iron");
  for (const bool rebuild : {true, false}) {
    auto d = block(4, 300.0);
    TmSettings s = settings(true);
    s.rebuild_shape_functions = rebuild;  // the remap across the LME rebuild conserves the nodal enthalpies
    ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), s);
    for (std::size_t a = 0; a < d.nodes.size(); ++a)
      if (d.nodes.positions[a].z < 1e-12) {
        solver.fix_temperature(a, 300.0);
        solver.fix_displacement(a);
      }
    std::vector<double> power(d.points.size(), 0.0);
    double total = 0.0;
    for (std::size_t p = 0; p < d.points.size(); ++p)
      if (d.points.positions[p].z > 3 * kH) total += power[p] = 5e-3;  // W on the top layer
    for (int k = 0; k < 5; ++k) solver.step(2e-7, power);
    const auto& L = solver.ledger();
    std::printf(
        "[ledger] rebuild %d: stored %.6e J, absorbed %.6e J, dirichlet %.6e J, structural %.3e J, imbalance "
        "%.2e\n",
        int(rebuild), L.stored, L.absorbed, L.dirichlet, L.structural, L.imbalance());
    EXPECT_NEAR(L.absorbed, total * 1e-6, 1e-12 * total);
    EXPECT_LT(L.dirichlet, 0.0);  // heat leaves through the cold bottom
    EXPECT_LT(std::abs(L.imbalance()), 1e-10 * L.absorbed);
  }
}

TEST(OtmMechanicsStabilisation, HourglassModeHasZeroEnergyWithoutAndPositiveWith) {
  // 2×2×2 cells: 8 points, 27 nodes, 81 displacement dofs but only 72 point strains: the gradient
  // operator has a null space beyond the 3 translations (zero-energy modes of one-point quadrature).
  const auto mat = material::preset("iron");
  auto d = block(2);
  const double dt = 1e20;  // inertia M/Δt² negligible
  auto stiffness = [&](double beta) {
    auto dd = d;
    TmSettings s = settings(false);
    s.stabilisation = beta;
    ThermoMechanicalSolver solver(dd, mat, mechanics_parameters(mat), s);
    Eigen::VectorXd r;
    Eigen::SparseMatrix<double> K;
    solver.evaluate(dt, Eigen::VectorXd::Zero(static_cast<Eigen::Index>(solver.dof_count())), r, &K);
    return std::pair{Eigen::MatrixXd(K), solver.shape()};
  };
  const auto [K0, sf] = stiffness(0.0);
  const auto [K1, sf1] = stiffness(0.1);
  // Gradient operator B (72 × 81) and its null space.
  const Eigen::Index nn = static_cast<Eigen::Index>(d.nodes.size());
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(9 * static_cast<Eigen::Index>(sf.size()), 3 * nn);
  for (std::size_t p = 0; p < sf.size(); ++p)
    for (std::size_t k = sf.offsets[p]; k < sf.offsets[p + 1]; ++k)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          B(static_cast<Eigen::Index>(9 * p) + 3 * i + j, 3 * static_cast<Eigen::Index>(sf.nodes[k]) + i) =
              sf.gradients[k][j];
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(B, Eigen::ComputeFullV);
  const Eigen::MatrixXd V = svd.matrixV();
  const Eigen::VectorXd sv = svd.singularValues();
  // Null vectors: the last 81 − rank columns of V; remove translations.
  Eigen::Index rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i)
    if (sv(i) > 1e-10 * sv(0)) ++rank;
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(3 * nn, 3);
  for (Eigen::Index a = 0; a < nn; ++a)
    for (int i = 0; i < 3; ++i) T(3 * a + i, i) = 1.0 / std::sqrt(static_cast<double>(nn));
  const double mu = mechanics_parameters(mat).shear_modulus;
  const double scale = mu * kH;  // N/m: stiffness of one cell
  int modes = 0;
  double e_without = 0.0, e_with = 1e300;
  for (Eigen::Index c = rank; c < 3 * nn; ++c) {
    Eigen::VectorXd u = V.col(c);
    u -= T * (T.transpose() * u);
    if (u.norm() < 1e-6) continue;
    u.normalize();
    ++modes;
    e_without = std::max(e_without, std::abs(u.dot(K0 * u)));
    e_with = std::min(e_with, u.dot(K1 * u));
  }
  // Affine fields keep zero stabilisation energy (patch test unaffected).
  Eigen::VectorXd affine(3 * nn);
  for (Eigen::Index a = 0; a < nn; ++a) {
    const Vec3& x = d.nodes.positions[static_cast<std::size_t>(a)];
    affine.segment<3>(3 * a) = Eigen::Vector3d(0.01 * x.y, 0.02 * x.z, -0.01 * x.x);
  }
  affine.normalize();
  const double e_affine = affine.dot((K1 - K0) * affine);
  std::printf(
      "[hourglass] %d zero-energy modes besides translations; energy/|u|^2 without %.2e, with (min) %.2e, "
      "stabilisation energy of an affine field %.2e (units of mu h)\n",
      modes, e_without / scale, e_with / scale, e_affine / scale);
  EXPECT_GE(modes, 3);
  EXPECT_LT(e_without, 1e-9 * scale);
  EXPECT_GT(e_with, 1e-3 * scale);
  EXPECT_LT(std::abs(e_affine), 1e-12 * scale);
}

TEST(OtmReseeding, AffineFieldsAreProjectedExactlyAndMomentumIsKept) {
  // TmSettings::reseed: the free nodes are replaced by the lattice nodes around the points (here more
  // of them: the margin adds the neighbouring cells of the points near a cell face) and the velocities
  // and temperatures projected. An affine field (v = c + B x, Θ = Θ0 + b·x) comes out exactly at the
  // new nodes; a non-affine one keeps the total momentum exactly (the remap's uniform shift).
  const auto mat = material::preset("iron");
  const Eigen::Matrix3d B = (Eigen::Matrix3d() << 0.3, -1.2, 0.5, 0.7, 0.1, -0.4, -0.2, 0.9, -0.6).finished();
  const Eigen::Vector3d c(0.02, -0.01, 0.03), b(2e6, -1e6, 3e6);
  for (const bool affine : {true, false}) {
    GeneratorSettings gs;
    gs.spacing = kH;
    gs.points_per_edge = 2;
    gs.initial_temperature = 300.0;
    auto d = generate(sphere_body({1e-6, 0.5e-6, 0}, 2.2 * kH), gs);
    const std::size_t nodes_before = d.nodes.size();
    TmSettings s = settings(false);
    s.reseed = NodeReseeding::every_step;
    s.reseed_margin = 0.3;  // the points sit h/4 inside their cells: 0.3 h adds the neighbouring cells
    ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), s);
    const auto field = [&](const Vec3& x, std::size_t a) {
      Eigen::Vector3d v = c + B * Eigen::Vector3d(x.x, x.y, x.z) / kH;
      if (!affine) v += 0.05 * Eigen::Vector3d(std::sin(3.0 * a), std::cos(5.0 * a), std::sin(7.0 * a));
      return Vec3{v(0), v(1), v(2)};
    };
    for (std::size_t a = 0; a < d.nodes.size(); ++a) {
      solver.velocities()[a] = field(d.nodes.positions[a], a);
      const Vec3& x = d.nodes.positions[a];
      d.nodes.temperature[a] = 1500.0 + b(0) * x.x + b(1) * x.y + b(2) * x.z;
    }
    const Vec3 p0 = solver.momentum();
    solver.set_enlarge(1.01);  // a rebuild: re-seeds
    EXPECT_EQ(solver.reseed_count(), 1u);
    EXPECT_GT(d.nodes.size(), nodes_before);
    EXPECT_EQ(solver.velocities().size(), d.nodes.size());
    const Vec3 p1 = solver.momentum();
    EXPECT_LT(norm(p1 - p0), 1e-13 * norm(p0));
    if (!affine) continue;
    double dv = 0.0, dt = 0.0;
    for (std::size_t a = 0; a < d.nodes.size(); ++a) {
      const Vec3& x = d.nodes.positions[a];
      dv = std::max(dv, norm(solver.velocities()[a] - field(x, a)));
      dt = std::max(dt, std::abs(d.nodes.temperature[a] - (1500.0 + b(0) * x.x + b(1) * x.y + b(2) * x.z)));
    }
    std::printf("[reseed] %zu -> %zu nodes, affine field error: velocity %.2e m/s, temperature %.2e K\n",
                nodes_before, d.nodes.size(), dv, dt);
    EXPECT_LT(dv, 1e-12);
    EXPECT_LT(dt, 1e-9);
  }
}

TEST(OtmReseeding, ThermalLedgerClosesAndDirichletNodesStay) {
  // Re-seeding at every step of the heated block of ThermalEnergyLedgerCloses: the Dirichlet nodes
  // (bottom, Θ = 300 K, u = 0) are kept as they are, the enthalpy is conserved by the remap.
  const auto mat = material::preset("iron");
  auto d = block(4, 300.0);
  TmSettings s = settings(true);
  s.reseed = NodeReseeding::every_step;
  ThermoMechanicalSolver solver(d, mat, mechanics_parameters(mat), s);
  std::size_t bottom = 0;
  for (std::size_t a = 0; a < d.nodes.size(); ++a)
    if (d.nodes.positions[a].z < 1e-12) {
      solver.fix_temperature(a, 300.0);
      solver.fix_displacement(a);
      ++bottom;
    }
  std::vector<double> power(d.points.size(), 0.0);
  double total = 0.0;
  for (std::size_t p = 0; p < d.points.size(); ++p)
    if (d.points.positions[p].z > 3 * kH) total += power[p] = 5e-3;
  for (int k = 0; k < 5; ++k) solver.step(2e-7, power);
  EXPECT_EQ(solver.reseed_count(), 5u);
  std::size_t fixed = 0;
  for (std::size_t a = 0; a < d.nodes.size(); ++a)
    if (d.nodes.fixed[a]) {
      ++fixed;
      EXPECT_EQ(d.nodes.positions[a].z, 0.0);
      EXPECT_EQ(d.nodes.temperature[a], 300.0);
    }
  EXPECT_EQ(fixed, bottom);
  for (std::size_t a = 0; a < d.nodes.size(); ++a)  // no duplicate of a kept node
    for (std::size_t b2 = a + 1; b2 < d.nodes.size(); ++b2)
      ASSERT_GT(norm(d.nodes.positions[a] - d.nodes.positions[b2]), 1e-3 * kH);
  const auto& L = solver.ledger();
  std::printf("[reseed] ledger: stored %.6e J, absorbed %.6e J, dirichlet %.6e J, imbalance %.2e\n", L.stored,
              L.absorbed, L.dirichlet, L.imbalance());
  EXPECT_NEAR(L.absorbed, total * 1e-6, 1e-12 * total);
  EXPECT_LT(L.dirichlet, 0.0);
  EXPECT_LT(std::abs(L.imbalance()), 1e-10 * L.absorbed);
}
