// Material-point thermo-mechanics (otm/mechanics.hpp; docs/reference.md §5.3): the automatic-differentiation
// tangent against central finite differences in the solid, melting and liquid regimes, objectivity
// under a rigid rotation, the stress-free thermal expansion and the surface-energy force.
#include <gtest/gtest.h>

#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/material/material.hpp"
#include "slmsim/otm/mechanics.hpp"
#include "slmsim/otm/stabilisation.hpp"
#include "slmsim/otm/surface.hpp"

using namespace slmsim;
using namespace slmsim::otm;

namespace {

Eigen::Matrix3d rotation(double angle, Eigen::Vector3d axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

LocalContext context(const material::Material& m, bool surface) {
  LocalContext c;
  c.F_n << 1.02, 0.01, -0.02, 0.00, 0.99, 0.015, 0.01, -0.01, 1.01;
  c.volume_n = 1.3e-16;  // m^3 (a 5 µm cell)
  c.dt = 1e-7;
  c.surface = surface;
  c.area_n = 2.6e-11;
  c.normal_n = Eigen::Vector3d(0.3, -0.2, 0.93).normalized();
  c.conductivity = &m.conductivity;
  return c;
}

// max |D − D_fd| / max |D| over one block of rows/columns.
double tangent_error(const MechanicsParameters& p, const LocalContext& c, const LocalVector& z) {
  LocalVector w, wp, wm;
  LocalMatrix D;
  local_response(p, c, z, w, &D);
  LocalMatrix Dfd;
  for (int j = 0; j < 13; ++j) {
    const double step = (j < 9 ? 1e-7 : (j == 9 ? 1e-4 : 1e-2));  // ΔF (1), Θ (K), G (K/m · 1e-5 m)
    LocalVector zp = z, zm = z;
    zp(j) += step;
    zm(j) -= step;
    local_response(p, c, zp, wp);
    local_response(p, c, zm, wm);
    Dfd.col(j) = (wp - wm) / (2 * step);
  }
  // Compare row blocks with their own scale (forces N, heat W).
  double err = 0.0;
  const int starts[3] = {0, 9, 10}, sizes[3] = {9, 1, 3};
  for (int b = 0; b < 3; ++b) {
    const auto blk = D.middleRows(starts[b], sizes[b]);
    const auto blkfd = Dfd.middleRows(starts[b], sizes[b]);
    for (int cb = 0; cb < 3; ++cb) {
      const double scale = blk.middleCols(starts[cb], sizes[cb]).cwiseAbs().maxCoeff();
      if (scale == 0.0) continue;
      const double e = (blk.middleCols(starts[cb], sizes[cb]) - blkfd.middleCols(starts[cb], sizes[cb]))
                           .cwiseAbs()
                           .maxCoeff();
      err = std::max(err, e / scale);
    }
  }
  return err;
}

}  // namespace

TEST(OtmMechanics, TangentMatchesFiniteDifferencesInAllPhases) {
  const auto m = material::preset("iron");
  const MechanicsParameters p = mechanics_parameters(m);
  Eigen::Matrix3d dF;
  dF << 1.003, 0.002, -0.001, 0.001, 0.998, 0.002, -0.002, 0.001, 1.001;
  const Eigen::Vector3d G(2e6, -1e6, 5e5);  // K/m
  // Solid (1000 K), inside the melting interval (1809 K, φ = 0.3), liquid (2000 K); with surface tension.
  for (const double theta : {1000.0, 1809.0, 2000.0})
    for (const bool surface : {false, true}) {
      const double err = tangent_error(p, context(m, surface), local_variables(dF, theta, G));
      EXPECT_LT(err, 2e-6) << "Θ = " << theta << " surface " << surface;
    }
}

TEST(OtmMechanics, RigidRotationIsObjective) {
  MechanicsParameters p;  // iron defaults
  Eigen::Matrix3d U;
  U << 1.01, 0.003, 0.0, 0.003, 0.995, 0.001, 0.0, 0.001, 1.004;
  const Eigen::Matrix3d R = rotation(0.7, {1, 2, 3});
  for (const double theta : {300.0, 900.0, 2000.0}) {
    // Pre-stretched state F_n = U; a rigid increment ΔF = R rotates τ: τ' = R τ(U) Rᵀ.
    const Eigen::Matrix3d tau = kirchhoff_stress(p, Eigen::Matrix3d::Identity(), U, theta, 1e-7);
    const Eigen::Matrix3d tau_rot = kirchhoff_stress(p, U, R, theta, 1e-7);
    if (theta < p.solidus) {
      EXPECT_LT((tau_rot - R * tau * R.transpose()).norm(), 1e-12 * tau.norm()) << theta;
    } else {
      // Liquid: only the pressure depends on the history; a rigid increment has no viscous stress.
      const Eigen::Matrix3d tau_static = kirchhoff_stress(p, U, Eigen::Matrix3d::Identity(), theta, 1e-7);
      EXPECT_LT((tau_rot - tau_static).norm(), 1e-12 * tau_static.norm()) << theta;
    }
    // From the stress-free state at Θ₀ a rotation produces no stress (Pa, against μ = 82 GPa).
    if (theta == 300.0) {
      EXPECT_LT(kirchhoff_stress(p, Eigen::Matrix3d::Identity(), R, theta, 1e-7).norm(), 1e-3);
    }
  }
}

TEST(OtmMechanics, FreeThermalExpansionIsStressFree) {
  MechanicsParameters p;
  for (const double dtheta : {100.0, 500.0, 1400.0}) {
    const double J = free_expansion_volume_ratio(p.expansion, dtheta);
    const double lambda = std::cbrt(J);
    const Eigen::Matrix3d tau = kirchhoff_stress(p, Eigen::Matrix3d::Identity(),
                                                 lambda * Eigen::Matrix3d::Identity(), 300.0 + dtheta, 1e-7);
    EXPECT_LT(tau.norm(), 1e-6 * p.bulk_modulus * 3 * p.expansion * dtheta);
    // Linear strain against α ΔΘ: expanding J(J² − 1) = 3e(J² + 1), e = αΔΘ, gives
    // λ − 1 = e − 5e²/2 + O(e³).
    const double e = p.expansion * dtheta;
    EXPECT_NEAR(lambda - 1.0, e - 2.5 * e * e, 20.0 * e * e * e);
    // A block held at the reference size is compressed: p = 3ακΔΘ U''(1)/... to first order.
    const Eigen::Matrix3d tau0 =
        kirchhoff_stress(p, Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity(), 300.0 + dtheta, 1e-7);
    EXPECT_NEAR(tau0(0, 0), -3 * p.expansion * dtheta * p.bulk_modulus, 1e-12 * p.bulk_modulus);
  }
}

TEST(OtmMechanics, SurfaceForceIsTheAreaDerivative) {
  const auto m = material::preset("iron");
  const MechanicsParameters p = mechanics_parameters(m);
  LocalContext with = context(m, true), without = context(m, false);
  Eigen::Matrix3d dF;
  dF << 1.05, 0.02, -0.01, 0.01, 0.97, 0.03, -0.02, 0.01, 1.02;
  const double theta = 1900.0;
  LocalVector ws, w0;
  local_response(p, with, local_variables(dF, theta, Eigen::Vector3d::Zero()), ws);
  local_response(p, without, local_variables(dF, theta, Eigen::Vector3d::Zero()), w0);
  auto area = [&](const Eigen::Matrix3d& f) {
    return f.determinant() * (f.inverse().transpose() * with.normal_n).norm() * with.area_n;
  };
  const double g = surface_tension(p, theta);
  EXPECT_NEAR(g, 1.92 - 3.97e-4 * (1900.0 - 1811.0), 1e-12);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Eigen::Matrix3d fp = dF, fm = dF;
      fp(i, j) += 1e-6;
      fm(i, j) -= 1e-6;
      const double fd = g * (area(fp) - area(fm)) / 2e-6;
      EXPECT_NEAR(ws(3 * i + j) - w0(3 * i + j), fd, 1e-7 * g * with.area_n) << i << j;
    }
  // A uniform dilation λ scales the area by λ² (homogeneous of degree 2).
  EXPECT_NEAR(area(1.1 * Eigen::Matrix3d::Identity()), 1.21 * with.area_n, 1e-15 * with.area_n);
}

TEST(OtmMechanics, LiquidFractionAndViscousStress) {
  MechanicsParameters p;
  EXPECT_DOUBLE_EQ(liquid_fraction(p, p.solidus - 1), 0.0);
  EXPECT_DOUBLE_EQ(liquid_fraction(p, p.liquidus + 1), 1.0);
  EXPECT_NEAR(liquid_fraction(p, 0.5 * (p.solidus + p.liquidus)), 0.5, 1e-12);
  // Simple shear increment γ̇Δt in a liquid at the stress-free volume: τ_xy = η γ̇ to first order.
  const double rate = 1e4, dt = 1e-8, theta = 2000.0;
  const double lam = std::cbrt(free_expansion_volume_ratio(p.expansion, theta - p.reference_temperature));
  Eigen::Matrix3d dF = Eigen::Matrix3d::Identity();
  dF(0, 1) = rate * dt;
  const Eigen::Matrix3d tau = kirchhoff_stress(p, lam * Eigen::Matrix3d::Identity(), dF, theta, dt);
  const double J = lam * lam * lam;
  EXPECT_NEAR(tau(0, 1) / J, p.viscosity * rate, 1e-3 * p.viscosity * rate);
}

TEST(OtmMechanics, SurfaceAreaOfSphereUnions) {
  Body two;
  two.spheres = {{{0, 0, 0}, 1.0}, {{1.5, 0, 0}, 1.0}};
  // Each cap has height 1 − 0.75 = 0.25: area 2·4π − 2·2π·0.25.
  EXPECT_NEAR(body_surface_area(two), 8 * M_PI - M_PI, 1e-12);
  EXPECT_NEAR(body_surface_area(box_body({0, 0, 0}, {1, 2, 3})), 22.0, 1e-12);
}

TEST(OtmMechanics, SurfaceDetectionOnALatticeBlock) {
  // 4×4×4 cells, one point per cell: 8 interior points, 56 surface points; a point on a face (not an
  // edge) has 13 neighbours within 1.5h, 5 of them one layer in: offset 5h/13 along the outward normal.
  GeneratorSettings gs;
  gs.spacing = 1.0;
  const auto d = generate(box_body({0, 0, 0}, {4, 4, 4}), gs);
  const SurfacePoints sp = detect_surface(d.points.positions, d.points.volume, 1.0, {}, 96.0);
  EXPECT_EQ(sp.count, 56u);
  double area = 0.0;
  for (std::size_t p = 0; p < d.points.size(); ++p) {
    const Vec3& x = d.points.positions[p];
    const bool inner = x.x > 1 && x.x < 3 && x.y > 1 && x.y < 3 && x.z > 1 && x.z < 3;
    EXPECT_EQ(sp.surface[p], inner ? 0 : 1) << p;
    area += sp.area[p];
    // Face point of the bottom face away from the edges: normal −z.
    if (x.z < 1 && x.x > 1 && x.x < 3 && x.y > 1 && x.y < 3) {
      EXPECT_NEAR(sp.normal[p].z(), -1.0, 1e-12);
    }
  }
  EXPECT_NEAR(area, 96.0, 1e-9);         // calibrated to the exact area 6·4²
  EXPECT_NEAR(sp.raw_area, 56.0, 1e-9);  // V_p/h = 1 per surface point
}

TEST(OtmMechanics, SolidModuliAndLiquidViscosityFollowTheMaterialTables) {
  // Simple shear γ = 1e-6 from F_n = I: τ₁₂ = μ(Θ) γ in the solid with μ(Θ) = E(Θ)/(2(1 + ν)) from the
  // iron table (E(1200 K) = 120 GPa, not the 211 GPa at 300 K), and τ₁₂ = η(Θ) γ/Δt in the liquid with
  // Assael's log₁₀(η/mPa s) = −0.7209 + 2694.85/Θ.
  const auto mat = material::preset("iron");
  const MechanicsParameters p = mechanics_parameters(mat);
  const double g = 1e-6, dt = 1e-6;
  Eigen::Matrix3d dF = Eigen::Matrix3d::Identity();
  dF(0, 1) = g;
  for (const double theta : {300.0, 1000.0, 1200.0, 1700.0}) {
    const double mu = mat.youngs_modulus(theta) / (2.0 * (1.0 + mat.poisson_ratio));
    const Eigen::Matrix3d tau = kirchhoff_stress(p, Eigen::Matrix3d::Identity(), dF, theta, dt);
    EXPECT_NEAR(tau(0, 1) / g, mu, 1e-4 * mu) << theta;
    EXPECT_NEAR(shear_modulus(p, theta), mu, 1e-12 * mu) << theta;
  }
  for (const double theta : {1900.0, 2000.0, 2400.0}) {
    const double eta = 1e-3 * std::pow(10.0, -0.7209 + 2694.85 / theta);
    const Eigen::Matrix3d tau = kirchhoff_stress(p, Eigen::Matrix3d::Identity(), dF, theta, dt);
    EXPECT_NEAR(tau(0, 1) * dt / g, eta, 2e-4 * eta) << theta;
    EXPECT_NEAR(viscosity(p, theta), eta, 2e-4 * eta) << theta;
  }
}

// A material that leaves a field the mechanics needs at 0 is refused, naming the field (no iron
// default is kept); the presets give every field.
TEST(OtmMechanics, MechanicsParametersNeedEveryFieldOfTheMaterial) {
  for (const char* name : {"iron", "316L", "IN625"}) {
    const auto m = material::preset(name);
    const MechanicsParameters p = mechanics_parameters(m);
    EXPECT_EQ(p.viscosity, m.liquid_viscosity) << name;
    EXPECT_EQ(p.expansion, m.thermal_expansion) << name;
    EXPECT_EQ(p.surface_tension, m.surface_tension) << name;
  }
  for (const std::string field : {"liquid_viscosity", "thermal_expansion", "surface_tension"}) {
    auto m = material::preset("316L");
    (field == "liquid_viscosity"    ? m.liquid_viscosity
     : field == "thermal_expansion" ? m.thermal_expansion
                                    : m.surface_tension) = 0.0;
    try {
      mechanics_parameters(m);
      ADD_FAILURE() << field << " = 0 was accepted";
    } catch (const slmsim::Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}
