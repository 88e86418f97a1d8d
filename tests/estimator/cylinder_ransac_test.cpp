// The fast cylinder RANSAC against PCL's SACSegmentationFromNormals.
#include "estimator/internal/cylinder_ransac.h"
#include "estimator/internal/fast_stages.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "core/units.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"
#include "tests/support/clouds.h"

namespace cylpose::estimator {
namespace {

using testing::HalfCylinder;
using testing::Point;

TEST(FastFitCylinder, RecoversTheAxisAsPclDoesAndIsDeterministic) {
  std::mt19937_64 rng(42);
  const Eigen::Vector3d axis(-0.6, 0.3, 0.74);
  const Cloud cloud = HalfCylinder(axis, 0.055, 0.3, 3000, 1.4e-3, &rng);
  const EstimatorOptions o = EstimatorOptions::ForMethod(Method::kProposed);
  const Normals::Ptr normals = EstimateNormals(cloud, 30);
  std::vector<Eigen::Vector3f> p, n;
  for (size_t i = 0; i < cloud.size(); ++i) {
    p.push_back(cloud[i].getVector3fMap());
    n.push_back((*normals)[i].getNormalVector3fMap());
  }
  const CylinderFit fit = fast::FitCylinder(p, n, o, 7);
  ASSERT_TRUE(fit.valid);
  const double error_deg =
      RadToDeg(std::acos(std::min(1.0, std::abs(fit.axis_B.dot(axis.normalized())))));
  std::printf("fast: axis error %.4f deg, radius %.4f m, %d inliers\n", error_deg, fit.radius_m,
              fit.inliers);
  EXPECT_LT(error_deg, 0.2);
  EXPECT_NEAR(fit.radius_m, 0.055, 0.003);
  EXPECT_GT(fit.inliers, 2900);  // a 5 cm threshold on 1.4 mm noise takes nearly every point
  // The fitted segment spans the points: 0.3 m long, within the noise.
  EXPECT_NEAR(fit.length_m, 0.3, 0.01);
  const CylinderFit again = fast::FitCylinder(p, n, o, 7);
  EXPECT_EQ(again.axis_B, fit.axis_B);
  EXPECT_EQ(again.radius_m, fit.radius_m);
  // Two points, or normals all NaN: nothing to fit.
  EXPECT_FALSE(fast::FitCylinder({p[0], p[1]}, {n[0], n[1]}, o, 7).valid);
  const std::vector<Eigen::Vector3f> nan(p.size(), Eigen::Vector3f::Constant(std::nanf("")));
  EXPECT_FALSE(fast::FitCylinder(p, nan, o, 7).valid);
}

}  // namespace
}  // namespace cylpose::estimator
