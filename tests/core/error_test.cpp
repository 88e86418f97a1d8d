#include "core/error.h"

#include <gtest/gtest.h>

#include "core/units.h"

namespace cylpose {
namespace {

TEST(InputError, MessageNamesSourceFieldAndProblem) {
  const InputError error("scenarios/x.yaml:12", "cameras[1].fx_px", "must be > 0");
  EXPECT_STREQ(error.what(), "scenarios/x.yaml:12: cameras[1].fx_px: must be > 0");
  EXPECT_EQ(error.source(), "scenarios/x.yaml:12");
  EXPECT_EQ(error.field(), "cameras[1].fx_px");
}

TEST(InputError, EmptyFieldIsLeftOut) {
  EXPECT_STREQ(InputError("a.urdf", "", "file not found").what(), "a.urdf: file not found");
}

TEST(Units, DegreesAndRadiansRoundTrip) {
  EXPECT_DOUBLE_EQ(DegToRad(180.0), kPi);
  EXPECT_DOUBLE_EQ(RadToDeg(kPi / 2), 90.0);
  // Two multiplications by constants: at most a few ulp apart.
  EXPECT_NEAR(RadToDeg(DegToRad(-125.0)), -125.0, 1e-12);
}

}  // namespace
}  // namespace cylpose
