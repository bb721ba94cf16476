// Volumetric Beer–Lambert source (thesis eq. 5–10).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/laser/sphere_bed.hpp"
#include "slmsim/laser/volumetric_source.hpp"

using namespace slmsim;
using namespace slmsim::laser;

TEST(LaserVolumetric, ExtinctionCoefficientEq8) {
  EXPECT_NEAR(extinction_coefficient(0.43, 27e-6), 7.364e4, 5.0);  // docs/reference.md §2.1 (4 digits)
  EXPECT_NEAR(extinction_coefficient(0.40, 30e-6), 7.5e4, 1e-6);
  EXPECT_NEAR(extinction_coefficient(0.50, 50e-6), 3.0e4, 1e-6);
  EXPECT_THROW(extinction_coefficient(1.0, 1e-5), Error);
  EXPECT_THROW(extinction_coefficient(0.4, 0.0), Error);
}

TEST(LaserVolumetric, DepthDensityEq7IntegratesToOne) {
  for (double beta : {1e3, 7.5e4, 1e6}) {
    const double D = 1e-4;
    const int n = 20000;
    const double h = D / n;
    double s = 0.0;
    for (int i = 0; i <= n; ++i)
      s += ((i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0)) * depth_density(i * h, beta, D);
    EXPECT_NEAR(s * h / 3.0, 1.0, 1e-9) << "beta = " << beta;
  }
  EXPECT_EQ(depth_density(-1e-9, 1e4, 1e-4), 0.0);
  EXPECT_EQ(depth_density(1.1e-4, 1e4, 1e-4), 0.0);
}

namespace {
struct Lattice {
  std::vector<Vec3> centres;
  std::vector<double> radii, volumes;
  AbsorberView view() const { return {centres, radii, volumes}; }
};
// Cubic cells of size h filling [-w, w]² × [-depth, 0].
Lattice block(double w, double depth, double h) {
  Lattice l;
  const int n = static_cast<int>(std::round(2 * w / h)), m = static_cast<int>(std::round(depth / h));
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        l.centres.push_back({-w + (i + 0.5) * h, -w + (j + 0.5) * h, -(k + 0.5) * h});
        l.radii.push_back(0.5 * h);
        l.volumes.push_back(h * h * h);
      }
  return l;
}
}  // namespace

TEST(LaserVolumetric, CorrectedSourceDepositsAlphaPOnBlock) {
  const double R = 50e-6, D = 50e-6, h = 2e-6;
  const Lattice l = block(1.5 * R, 1.2 * D, h);
  BeamState beam;
  beam.focal_point = {0.3 * h, -0.2 * h, 0.0};
  beam.radius = R;
  beam.power = 150.0;
  BeerLambertParameters p;
  p.absorptivity = 0.35;
  p.porosity = 0.4;
  p.penetration_depth = D;
  std::vector<double> q(l.centres.size());
  for (auto profile : {BeamProfile::gaussian, BeamProfile::top_hat}) {
    beam.profile = profile;
    p.volume_correction = false;
    const auto raw = VolumetricSource(p).evaluate(beam, l.view(), SurfaceHeight::plane(0.0), q);
    // The midpoint quadrature of eq. 7 × eq. 9 on a fine lattice is already close to αP.
    EXPECT_NEAR(raw.deposited_power / (0.35 * 150.0), 1.0, 0.02);
    EXPECT_EQ(raw.correction_factor, 1.0);
    p.volume_correction = true;
    const auto corr = VolumetricSource(p).evaluate(beam, l.view(), SurfaceHeight::plane(0.0), q);
    EXPECT_EQ(corr.coverage, 1.0);
    EXPECT_NEAR(corr.deposited_power, 0.35 * 150.0, 1e-12 * 0.35 * 150.0);
    double sum = 0.0;
    for (double x : q) sum += x;
    EXPECT_NEAR(sum, 0.35 * 150.0, 1e-12 * 0.35 * 150.0);
    EXPECT_NEAR(corr.correction_factor, 1.0, 0.02);
  }
  // Gaussian: the power density at the axis equals αP I_z(z) I_r(0).
  beam.profile = BeamProfile::gaussian;
  const VolumetricSource s(p);
  const double q0 = 0.35 * 150.0 * s.beta() / (1 - std::exp(-s.beta() * D)) * gaussian_radial_density(0.0, R);
  EXPECT_NEAR(s.power_density(beam, 0.0, 0.0), q0, 1e-13 * q0);
  EXPECT_EQ(s.power_density(beam, 1.01 * R, 0.0), 0.0);
  EXPECT_EQ(s.power_density(beam, 0.0, 1.01 * D), 0.0);
}

TEST(LaserVolumetric, CorrectedSourceDepositsAlphaPOnRandomBed) {
  const Box box = bed_box(2000, 65e-6, 0.3, 0.5);
  const SphereBed bed = random_sphere_bed(2000, 60e-6, 70e-6, box, 7);
  const AbsorberView view = bed.view();
  const SurfaceHeight surface = SurfaceHeight::from_absorbers(view);
  BeamState beam;
  beam.radius = 0.25 * box.size().x;
  beam.power = 200.0;
  beam.focal_point = {0.0, 0.0, box.hi.z};
  BeerLambertParameters p;
  p.absorptivity = 0.44;
  p.porosity = 0.43;
  p.penetration_depth = 4.0 * 65e-6;
  std::vector<double> q(view.size());
  const auto out = VolumetricSource(p).evaluate(beam, view, surface, q);
  EXPECT_EQ(out.coverage, 1.0);
  EXPECT_GT(out.heated_count, 20u);
  EXPECT_NEAR(out.deposited_power, 0.44 * 200.0, 1e-12 * 0.44 * 200.0);
  EXPECT_GT(std::fabs(out.correction_factor - 1.0), 0.01);  // the bed does not fill the zone

  // Half off the edge of the bed: about half the power, never concentrated on the edge.
  beam.focal_point.x = view.bounds().lo.x;
  const auto edge = VolumetricSource(p).evaluate(beam, view, surface, q);
  EXPECT_NEAR(edge.coverage, 0.5, 0.04);
  EXPECT_NEAR(edge.deposited_power, edge.target_power, 1e-12 * 88.0);
  // Uncorrected variant deposits Σ r V.
  p.volume_correction = false;
  beam.focal_point.x = 0.0;
  const auto raw = VolumetricSource(p).evaluate(beam, view, surface, q);
  EXPECT_DOUBLE_EQ(raw.deposited_power, raw.uncorrected_power);
  EXPECT_NEAR(raw.uncorrected_power, out.uncorrected_power, 1e-12 * raw.uncorrected_power);
}

TEST(LaserVolumetric, SurfaceHeightFromSpheres) {
  const std::vector<Vec3> c{{0, 0, 0}, {2e-4, 0, 1e-4}};
  const std::vector<double> r{1e-4, 1e-4};
  const AbsorberView v{c, r, {}};
  const SurfaceHeight s = SurfaceHeight::from_absorbers(v, 1e-5);
  // Cell centres at odd multiples of 5 µm; the cell holding a centre reports z + r.
  EXPECT_NEAR(s.at(0.5e-5, 0.5e-5), 1e-4, 1e-15);
  EXPECT_NEAR(s.at(2.5e-5, 0.5e-5), std::sqrt(1e-8 - 6.25e-10 - 0.25e-10), 1e-12);
  EXPECT_NEAR(s.at(1.75e-4, 0.5e-5), 1e-4 + std::sqrt(1e-8 - 6.25e-10 - 0.25e-10), 1e-12);
  EXPECT_FALSE(s.covered(5e-4, 0.0));
  EXPECT_FALSE(s.covered(-0.99e-4, 0.99e-4));  // corner of the grid, outside both discs
  EXPECT_TRUE(SurfaceHeight::plane(1.0).covered(1e9, 1e9));
}

TEST(LaserVolumetric, RejectsBadInput) {
  BeerLambertParameters p;
  p.absorptivity = 1.5;
  p.penetration_depth = 1e-5;
  EXPECT_THROW(VolumetricSource{p}, Error);
  p.absorptivity = 0.5;
  p.penetration_depth = 0.0;
  EXPECT_THROW(VolumetricSource{p}, Error);
  p.penetration_depth = 1e-5;
  const VolumetricSource s(p);
  BeamState beam;
  beam.radius = 1e-5;
  beam.power = 1.0;
  beam.direction = {1, 0, 0};
  const std::vector<Vec3> c{{0, 0, 0}};
  const std::vector<double> r{1e-5};
  std::vector<double> q(1);
  EXPECT_THROW(s.evaluate(beam, {c, r, {}}, SurfaceHeight::plane(0.0), q), Error);
}
