#include "core/camera.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"

namespace cylpose {
namespace {

TEST(CameraIntrinsics, ProjectInvertsUndistortWithDistortion) {
  CameraIntrinsics k = KinectV2Intrinsics();
  k.distortion = {0.09, -0.27, 0.001, -0.002, 0.09};  // a Kinect v2's factory values, roughly
  double worst = 0;
  for (int v = 0; v < k.height_px; v += 17) {
    for (int u = 0; u < k.width_px; u += 13) {
      const Eigen::Vector2d xy = k.Undistort(u, v);
      const Eigen::Vector2d uv = k.Project(Eigen::Vector3d(xy.x(), xy.y(), 1.0) * 2.0);
      worst = std::max(worst, (uv - Eigen::Vector2d(u, v)).norm());
    }
  }
  // Fixed-point undistortion converges to far below a pixel; 1e-6 px shows it converged.
  EXPECT_LT(worst, 1e-6);
  // And the distortion does something: the corner ray moves by pixels.
  CameraIntrinsics pinhole = k;
  pinhole.distortion = {};
  EXPECT_GT((k.Undistort(0, 0) - pinhole.Undistort(0, 0)).norm() * k.fx_px, 1.0);
}

TEST(CameraIntrinsics, ValidateNamesTheField) {
  CameraIntrinsics k;
  k.fy_px = -1;
  EXPECT_THROW(k.Validate("c.json"), InputError);
  k = CameraIntrinsics{};
  k.height_px = 0;
  try {
    k.Validate("c.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "c.json: height_px: must be 1 to 16384, got 0");
  }
  k = CameraIntrinsics{};
  k.distortion[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(k.Validate("c.json"), InputError);
}

TEST(RigidTransform, RejectsNonRigidAndNonFinite) {
  Eigen::Matrix4d X = Eigen::Matrix4d::Identity();
  EXPECT_NO_THROW(CheckRigidTransform(X, "c", "X_BC"));
  X(0, 0) = -1;  // a reflection: orthonormal but det = -1
  EXPECT_THROW(CheckRigidTransform(X, "c", "X_BC"), InputError);
  X = Eigen::Matrix4d::Identity();
  X(3, 0) = 0.5;
  try {
    CheckRigidTransform(X, "c.json", "cameras[0].X_BC");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "c.json: cameras[0].X_BC: last row must be 0 0 0 1");
  }
  X = Eigen::Matrix4d::Identity();
  X(1, 3) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(CheckRigidTransform(X, "c", "X_BC"), InputError);
}

}  // namespace
}  // namespace cylpose
