#include "estimator/internal/wall_fit.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/units.h"
#include "tests/support/clouds.h"

namespace cylpose::estimator {
namespace {

using cylpose::testing::AxisErrorDeg;

// A tube of radius r(t) along z, t in [0, length], seen over half its circumference (the side
// facing +x, as one camera sees it), with radial noise.
std::vector<Eigen::Vector3f> HalfTube(double (*radius)(double t), double length, int n,
                                      double noise_m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> along(0, length), angle(-kPi / 2, kPi / 2);
  std::normal_distribution<double> radial(0, noise_m);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < n; ++i) {
    const double t = along(rng), a = angle(rng), r = radius(t) + radial(rng);
    points.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)),
                        static_cast<float>(t));
  }
  return points;
}

// Where RANSAC leaves the axis: right on it, as its best case (the refit must not move a right
// axis), and tilted 2 degrees (it must come back).
CylinderFit Start(double tilt_deg, double radius) {
  CylinderFit fit;
  fit.valid = true;
  fit.axis_B = Eigen::Vector3d(std::sin(DegToRad(tilt_deg)), 0, std::cos(DegToRad(tilt_deg)));
  fit.point_B = Eigen::Vector3d::Zero();
  fit.radius_m = radius;
  fit.length_m = 0.4;
  return fit;
}

// Flared collars (the UR's, 25 % wider over 4 cm at both ends of a 0.4 m tube of 55 mm): a
// least-squares fit over every point within 5 cm, seen from one side, is pulled towards them;
// trimmed to the wall, the axis is the tube's. The noise, 1.5 mm, is Kinect v2's at 1.3 m; the
// axis of 3,000 such points is determined to about 0.05 deg, so 0.1 deg is the bound.
TEST(FitToWall, IgnoresTheCollarsOfATube) {
  auto flared = [](double t) {
    const double collar = 0.04, flare = 0.25 * 0.055;
    const double near = std::max(0.0, 1 - t / collar), far = std::max(0.0, 1 - (0.4 - t) / collar);
    return 0.055 + flare * (near * near + far * far);
  };
  const std::vector<Eigen::Vector3f> points = HalfTube(flared, 0.4, 3000, 0.0015, 1);
  for (double tilt : {0.0, 2.0}) {
    const CylinderFit fit = FitToWall(points, Start(tilt, 0.06));
    ASSERT_TRUE(fit.valid);
    EXPECT_LT(AxisErrorDeg(fit.axis_B, Eigen::Vector3d::UnitZ()), 0.1) << "tilt " << tilt;
    EXPECT_NEAR(fit.radius_m, 0.055, 0.001);
    EXPECT_GT(fit.axis_B.z(), 0);  // the start's sense kept
  }
}

// A forearm-like taper, 47 to 38 mm over 0.3 m: a cylinder fitted to one side of it tilts by
// about the half-angle, atan(0.009 / 0.3) = 1.7 deg; the cone does not.
TEST(FitToWall, FitsATaperAsACone) {
  auto taper = [](double t) { return 0.047 - 0.009 * t / 0.3; };
  const std::vector<Eigen::Vector3f> points = HalfTube(taper, 0.3, 3000, 0.0015, 2);
  const CylinderFit fit = FitToWall(points, Start(0, 0.043));
  EXPECT_LT(AxisErrorDeg(fit.axis_B, Eigen::Vector3d::UnitZ()), 0.15);
  WallFitOptions cylinder;
  cylinder.cone = false;
  EXPECT_GT(
      AxisErrorDeg(FitToWall(points, Start(0, 0.043), cylinder).axis_B, Eigen::Vector3d::UnitZ()),
      1.0);  // the bias the cone removes: the test can tell them apart
}

// A straight tube stays a cylinder (Schwarz's criterion refuses the slope the noise alone
// suggests) and its axis is not moved.
TEST(FitToWall, KeepsAStraightTubeACylinder) {
  auto straight = [](double) { return 0.055; };
  const std::vector<Eigen::Vector3f> points = HalfTube(straight, 0.2, 800, 0.0015, 3);
  const CylinderFit fit = FitToWall(points, Start(0, 0.055));
  EXPECT_LT(AxisErrorDeg(fit.axis_B, Eigen::Vector3d::UnitZ()), 0.3);
  EXPECT_NEAR(fit.radius_m, 0.055, 0.001);
}

TEST(FitToWall, ReturnsTheStartWhenTooFewPointsRemain) {
  const std::vector<Eigen::Vector3f> points(5, Eigen::Vector3f(0.05f, 0, 0));
  const CylinderFit start = Start(1, 0.05);
  const CylinderFit fit = FitToWall(points, start);
  EXPECT_EQ(fit.axis_B, start.axis_B);
  CylinderFit invalid;
  EXPECT_FALSE(FitToWall(points, invalid).valid);
}

}  // namespace
}  // namespace cylpose::estimator
