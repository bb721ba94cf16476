// Reflectance models against the check tables of docs/reference.md §1.1.
#include <gtest/gtest.h>

#include <cmath>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/laser/reflectance.hpp"

using namespace slmsim;
using namespace slmsim::laser;

namespace {
double cosd(double deg) { return std::cos(deg * constants::pi / 180.0); }
}  // namespace

TEST(LaserReflectance, ZohdiRealIndexTable) {
  const double angles[] = {0, 30, 45, 60, 75, 85, 89.9};
  const double n_values[] = {1.5, 2.0, 3.0, 4.0};
  const double table[4][7] = {
      {0.040000, 0.041523, 0.050240, 0.089187, 0.253061, 0.612800, 0.989912},
      {0.111111, 0.112954, 0.122651, 0.161377, 0.308651, 0.630154, 0.989992},
      {0.250000, 0.250793, 0.254866, 0.271805, 0.351802, 0.602165, 0.987783},
      {0.360000, 0.359770, 0.358829, 0.357912, 0.383318, 0.567707, 0.984885},
  };
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 7; ++j)
      EXPECT_NEAR(zohdi_reflectance(cosd(angles[j]), n_values[i]), table[i][j], 6e-7)
          << "n = " << n_values[i] << ", angle " << angles[j];
}

TEST(LaserReflectance, ZohdiBrewsterAngle) {
  for (double n : {1.5, 2.0, 3.0, 4.0}) {
    const double theta = std::atan(n);
    const double rs = (n * n - 1) / (n * n + 1);
    EXPECT_NEAR(zohdi_reflectance(std::cos(theta), n), 0.5 * rs * rs, 1e-12);
  }
}

TEST(LaserReflectance, ZohdiMagneticCases) {
  EXPECT_NEAR(zohdi_reflectance(cosd(0), 2.0, 1.5), 0.020408, 6e-7);
  EXPECT_NEAR(zohdi_reflectance(cosd(45), 2.0, 1.5), 0.038197, 6e-7);
  EXPECT_NEAR(zohdi_reflectance(cosd(60), 2.0, 1.5), 0.096242, 6e-7);
  EXPECT_NEAR(zohdi_reflectance(cosd(0), 3.0, 0.5), 0.510204, 6e-7);
  EXPECT_NEAR(zohdi_reflectance(cosd(45), 3.0, 0.5), 0.503815, 6e-7);
  EXPECT_NEAR(zohdi_reflectance(cosd(60), 3.0, 0.5), 0.485881, 6e-7);
  EXPECT_NEAR(zohdi_reflectance(1.0, 2.0, 2.0), 0.0, 1e-15);  // impedance match
}

TEST(LaserReflectance, ZohdiTotalInternalReflection) {
  EXPECT_EQ(zohdi_reflectance(cosd(60), 0.8), 1.0);
  EXPECT_EQ(zohdi_reflectance(cosd(53.2), 0.8), 1.0);  // critical angle 53.13°
  EXPECT_LT(zohdi_reflectance(cosd(53.0), 0.8), 1.0);
  EXPECT_NEAR(zohdi_reflectance(cosd(89.999999), 2.0), 1.0, 1e-6);  // grazing
}

TEST(LaserReflectance, FresnelComplexIndex) {
  for (auto [n, k] : {std::pair{2.5, 3.5}, std::pair{3.0, 4.0}, std::pair{1.5, 0.0}, std::pair{0.2, 6.0}}) {
    const double expected = ((n - 1) * (n - 1) + k * k) / ((n + 1) * (n + 1) + k * k);
    EXPECT_NEAR(fresnel_reflectance(1.0, n, k), expected, 1e-14) << n << "+i" << k;
  }
  // κ = 0 reduces to the real-index law.
  for (double a : {0.0, 30.0, 60.0, 85.0})
    EXPECT_NEAR(fresnel_reflectance(cosd(a), 2.0, 0.0), zohdi_reflectance(cosd(a), 2.0), 1e-13);
  // Metal: R rises to 1 at grazing, stays in [0, 1], dips below its normal value near the pseudo-Brewster
  // angle.
  EXPECT_NEAR(fresnel_reflectance(0.0, 2.9, 3.9), 1.0, 1e-12);
  EXPECT_LT(fresnel_reflectance(cosd(78), 2.9, 3.9), fresnel_reflectance(1.0, 2.9, 3.9));
}

TEST(LaserReflectance, ModelsAndValidation) {
  EXPECT_EQ(reflectance(StaticReflectance{0.25}, 0.3), 0.25);
  EXPECT_NEAR(from_absorptivity(0.7).reflectance, 0.3, 1e-16);
  EXPECT_NEAR(reflectance(ZohdiReflectance{1.5, 1.0}, 1.0), 0.04, 1e-15);
  EXPECT_THROW(validate(StaticReflectance{1.5}), Error);
  EXPECT_THROW(validate(ZohdiReflectance{0.0, 1.0}), Error);
  EXPECT_THROW(validate(FresnelReflectance{1.0, -1.0}), Error);
  EXPECT_NO_THROW(validate(FresnelReflectance{2.9, 3.9}));
}
