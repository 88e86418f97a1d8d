// The sensor models: their parameters checked, and their noise formulas against the published
// figures they come from.
#include "simulator/sensor.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/units.h"

namespace cylpose::simulator {
namespace {
using ::testing::HasSubstr;

TEST(Sensor, BadParametersAreNamed) {
  SensorModel s = KinectV2Sensor();
  s.intrinsics.fx_px = 0;
  try {
    s.Validate("cam.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "cam.json: fx_px: must be > 0, got 0");
  }
  s = KinectV2Sensor();
  s.intrinsics.width_px = 0;
  EXPECT_THROW(s.Validate("c"), InputError);
  try {
    ParseAxialNoise("kinect_v3", "s.yaml", "noise.axial");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("s.yaml: noise.axial: unknown noise model 'kinect_v3'"));
  }
  EXPECT_THROW(SensorByName("realsense", "s", "sensor"), InputError);
  s = KinectV2Sensor();
  s.noise.flying_probability = 2;
  EXPECT_THROW(s.Validate("c"), InputError);
}

// Fankhauser et al. 2015, fig. 8 and eq. 6 (Kinect v2, frontal): sigma_z = 1.5 - 0.5 z + 0.3 z^2
// mm gives 1.3 mm at 1 m, 1.7 mm at 2 m and 2.7 mm at 3 m; Nguyen, Izadi, Lovell 2012 (Kinect v1,
// frontal): 0.0012 + 0.0019 (z - 0.4)^2 m, 1.884 mm at 1 m and 6.064 mm at 2 m. Exact to rounding.
TEST(Sensor, AxialSigmaIsThePublishedModelsAtNormalIncidence) {
  EXPECT_NEAR(AxialSigmaM(AxialNoise::kKinectV2, 1.0, 0), 1.3e-3, 1e-12);
  EXPECT_NEAR(AxialSigmaM(AxialNoise::kKinectV2, 2.0, 0), 1.7e-3, 1e-12);
  EXPECT_NEAR(AxialSigmaM(AxialNoise::kKinectV2, 3.0, 0), 2.7e-3, 1e-12);
  EXPECT_NEAR(AxialSigmaM(AxialNoise::kKinectV1, 1.0, 0), 1.884e-3, 1e-12);
  EXPECT_NEAR(AxialSigmaM(AxialNoise::kKinectV1, 2.0, 0), 6.064e-3, 1e-12);
  EXPECT_EQ(AxialSigmaM(AxialNoise::kNone, 2.0, 0.5), 0);
}

// The incidence term: 0.1 z^1.5 theta^2 / (pi/2 - theta)^2 mm (Kinect v2) grows without bound
// toward grazing incidence (capped just short of pi/2 to stay finite); at theta = pi/4 it is
// 0.1 z^1.5 mm.
TEST(Sensor, AxialSigmaGrowsTowardGrazingIncidence) {
  const double z = 2.0;
  EXPECT_NEAR(
      AxialSigmaM(AxialNoise::kKinectV2, z, kPi / 4) - AxialSigmaM(AxialNoise::kKinectV2, z, 0),
      1e-4 * std::pow(z, 1.5), 1e-12);
  EXPECT_LT(AxialSigmaM(AxialNoise::kKinectV2, z, 1.2), AxialSigmaM(AxialNoise::kKinectV2, z, 1.5));
  EXPECT_TRUE(std::isfinite(AxialSigmaM(AxialNoise::kKinectV2, z, kPi / 2)));
}

// Nguyen 2012: sigma_L = 0.8 + 0.035 theta / (pi/2 - theta) px; 0.835 px at pi/4.
TEST(Sensor, LateralSigmaIsNguyensModel) {
  EXPECT_DOUBLE_EQ(LateralSigmaPx(0), 0.8);
  EXPECT_NEAR(LateralSigmaPx(kPi / 4), 0.835, 1e-12);
  EXPECT_NEAR(LateralSigmaPx(-kPi / 4), 0.835, 1e-12);  // symmetric in theta
}

}  // namespace
}  // namespace cylpose::simulator
