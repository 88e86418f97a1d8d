#include "simulator/occluder.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/units.h"

namespace cylpose::simulator {
namespace {

TEST(InterpolatePath, PassesThroughWaypointsAndInterpolatesBetween) {
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), b = a, c = a;
  b.translation() = Eigen::Vector3d(1, 0, 0);
  b.linear() = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  c.translation() = Eigen::Vector3d(1, 2, 0);
  const std::vector<Eigen::Isometry3d> path = {a, b, c};
  EXPECT_TRUE(InterpolatePath(path, 0).isApprox(a));
  EXPECT_TRUE(InterpolatePath(path, 0.5).isApprox(b));
  EXPECT_TRUE(InterpolatePath(path, 1).isApprox(c));
  EXPECT_TRUE(InterpolatePath(path, 7).isApprox(c));  // clamped
  const Eigen::Isometry3d quarter = InterpolatePath(path, 0.25);
  EXPECT_TRUE(quarter.translation().isApprox(Eigen::Vector3d(0.5, 0, 0)));
  EXPECT_NEAR(Eigen::AngleAxisd(quarter.linear()).angle(), kPi / 4, 1e-12);  // slerp halfway
  EXPECT_TRUE(InterpolatePath({b}, 0.3).isApprox(b));
}

TEST(HumanOperator, StandsOnItsFeetFrameAndScalesWithHeight) {
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  X_BF.translation() = Eigen::Vector3d(1, 2, -0.7);
  for (double height : {1.6, 1.9}) {
    double top = -1e9, bottom = 1e9;
    for (const Occluder& o : HumanOperator(X_BF, height)) {
      o.Validate("operator");
      const Eigen::Vector3d axis = o.X_BO.linear().col(2);
      const double half = o.shape == OccluderShape::kCapsule ? o.length_m / 2 : 0;
      for (double s : {-1.0, 1.0}) {
        const double z = (o.X_BO.translation() + s * half * axis).z();
        top = std::max(top, z + o.radius_m);
        bottom = std::min(bottom, z - o.radius_m);
      }
    }
    // Head top at 1.75 m for a 1.75 m person (scaled); the feet within a centimetre of the floor.
    EXPECT_NEAR(top - (-0.7), height, 0.01 * height);
    EXPECT_NEAR(bottom, -0.7, 0.01);
  }
}

TEST(Occluder, ValidateNamesTheField) {
  Occluder o;
  o.shape = OccluderShape::kCylinder;
  o.radius_m = 0.1;
  o.length_m = -1;
  try {
    o.Validate("scene.occluders[2]");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "scene.occluders[2]: length_m: must be a finite number > 0");
  }
}

}  // namespace
}  // namespace cylpose::simulator
