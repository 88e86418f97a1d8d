// The fast cylinder RANSAC against PCL's SACSegmentationFromNormals.
#include "estimator/internal/cylinder_ransac.h"
#include "estimator/internal/fast_stages.h"

#include <algorithm>
#include <cmath>
#include <limits>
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

// What the fast fit takes: the cloud's points and their normals (30 neighbours) as vectors.
struct FitInput {
  Normals::Ptr normals;
  std::vector<Eigen::Vector3f> points, point_normals;
};

FitInput FitInputOf(const Cloud& cloud) {
  FitInput in{EstimateNormals(cloud, 30), {}, {}};
  for (size_t i = 0; i < cloud.size(); ++i) {
    in.points.push_back(cloud[i].getVector3fMap());
    in.point_normals.push_back((*in.normals)[i].getNormalVector3fMap());
  }
  return in;
}

TEST(FastFitCylinder, RecoversTheAxisAsPclDoesAndIsDeterministic) {
  std::mt19937_64 rng(42);
  const Eigen::Vector3d axis(-0.6, 0.3, 0.74);
  const Cloud cloud = HalfCylinder(axis, 0.055, 0.3, 3000, 1.4e-3, &rng);
  const EstimatorOptions o = EstimatorOptions::ForMethod(Method::kProposed);
  const FitInput in = FitInputOf(cloud);
  const std::vector<Eigen::Vector3f>&p = in.points, &n = in.point_normals;
  const CylinderFit fit = fast::FitCylinder(p, n, o, 7);
  ASSERT_TRUE(fit.valid);
  const double error_deg = testing::AxisErrorDeg(fit.axis_B, axis);
  std::printf("fast: axis error %.4f deg, radius %.4f m, %d inliers\n", error_deg, fit.radius_m,
              fit.inliers);
  // AgreesWithPclsFitOnTheSameClouds below measures the spread on 20 such clouds: axis error
  // RMS 0.033 deg, radius error sd 0.04 mm. About 4.5 and 5 of those.
  EXPECT_LT(error_deg, 0.15);
  EXPECT_NEAR(fit.radius_m, 0.055, 0.2e-3);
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

// The fast fit and PCL's SACSegmentationFromNormals (its oracle) on the same clouds: 20 half
// cylinders of 3,000 points with 1.4 mm noise, each at another axis.
TEST(FastFitCylinder, AgreesWithPclsFitOnTheSameClouds) {
  const EstimatorOptions o = EstimatorOptions::ForMethod(Method::kProposed);
  std::mt19937_64 rng(43);
  std::normal_distribution<double> normal;
  double sq_fast = 0, sq_pcl = 0, radius_sum = 0, radius_sq = 0, pcl_radius_sum = 0;
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector3d axis =
        Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const Cloud cloud = HalfCylinder(axis, 0.055, 0.3, 3000, 1.4e-3, &rng);
    const FitInput in = FitInputOf(cloud);
    const CylinderFit fast = fast::FitCylinder(in.points, in.point_normals, o, 7);
    const CylinderFit pcl = FitCylinder(cloud, *in.normals, o);
    ASSERT_TRUE(fast.valid && pcl.valid) << k;
    const double e_fast = testing::AxisErrorDeg(fast.axis_B, axis),
                 e_pcl = testing::AxisErrorDeg(pcl.axis_B, axis);
    // Per cloud the two agree to 0.03 deg at most (measured); 0.1 leaves room for another
    // sample of the RANSAC, not for another answer.
    EXPECT_LT(testing::AxisErrorDeg(fast.axis_B, pcl.axis_B), 0.1) << k;
    sq_fast += e_fast * e_fast;
    sq_pcl += e_pcl * e_pcl;
    radius_sum += fast.radius_m - 0.055;
    radius_sq += (fast.radius_m - 0.055) * (fast.radius_m - 0.055);
    pcl_radius_sum += pcl.radius_m - 0.055;
  }
  const double rms_fast = std::sqrt(sq_fast / 20), rms_pcl = std::sqrt(sq_pcl / 20);
  const double radius_mean = radius_sum / 20;
  const double radius_sd = std::sqrt(radius_sq / 20 - radius_mean * radius_mean);
  std::printf(
      "axis error RMS fast %.4f pcl %.4f deg; radius error fast %+.4f +- %.4f mm, pcl "
      "%+.4f mm\n",
      rms_fast, rms_pcl, 1e3 * radius_mean, 1e3 * radius_sd, 1e3 * pcl_radius_sum / 20);
  // Measured: RMS 0.033 (fast) and 0.033 (pcl) deg. The fast fit must be as good as its
  // oracle: within 30 % of it (the RMS of 20 errors has a relative standard error of ~16 %).
  EXPECT_LT(rms_fast, 1.3 * rms_pcl);
  // The Gauss-Newton refinement makes the radius unbiased: mean -0.007 mm, sd 0.04 mm
  // (standard error of the mean 0.009 mm; 0.03 mm is 3 of them). PCL's own fit reads it
  // 0.14 mm small (its model optimisation), which is why PCL is not the radius's oracle.
  EXPECT_LT(std::abs(radius_mean), 0.03e-3);
  EXPECT_LT(radius_sd, 0.08e-3);
}

// Four at a time, the inlier test answers as IsInlier does point by point, with the same
// indices in the same order (EXPECT_EQ): on points spread across the threshold in distance and
// angle, half of them within the approximation's margin of it (which take the library's acos;
// the test fails when the lanes decide those by the approximation), a point on the axis, one
// with a NaN normal, and a count that leaves a partial group of four.
TEST(FastInliers, AreIsInliersAnswersPointByPoint) {
  Cone m;
  m.point = Eigen::Vector3d(0.02, -0.01, 0.3);
  m.axis = Eigen::Vector3d(0.2, -0.1, 1).normalized();
  m.radius = 0.0545;
  // A wide threshold, so that angles up to a radian (where the approximation's error is of the
  // order of its bound) can sit at it.
  const double w = 0.3, threshold = 0.3;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> unit(-1, 1);
  const Eigen::Vector3d u = m.axis.unitOrthogonal(), v = m.axis.cross(u);
  std::vector<Eigen::Vector3f> points, normals;
  for (int i = 0; i < 20003; ++i) {
    const double a = 3.14159 * unit(rng), t = 0.2 * unit(rng);
    const Eigen::Vector3d radial = std::cos(a) * u + std::sin(a) * v;
    // The normal tilted from the radial by an angle up to 1 rad; the point's distance from the
    // axis the radius - 0.05 to + 0.45, or, every other point, where the score is the threshold
    // to within the approximation's margin (w 1e-4).
    const double angle = 0.5 * (unit(rng) + 1);
    double off = 0.25 * (unit(rng) + 1) - 0.05;
    if (i % 2 == 0) off = (threshold + 3e-5 * unit(rng) - w * angle) / (1 - w);
    points.push_back((m.point + t * m.axis + (m.radius + off) * radial).cast<float>());
    normals.push_back((std::cos(angle) * radial + std::sin(angle) * m.axis).cast<float>());
  }
  points.push_back(m.point.cast<float>());  // on the axis
  normals.push_back(Eigen::Vector3f::UnitX());
  points.push_back((m.point + m.radius * u).cast<float>());
  normals.push_back(Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  std::vector<int> indices;
  for (int i = 0; i < static_cast<int>(points.size()); i += 1 + i % 3) indices.push_back(i);
  indices.push_back(static_cast<int>(points.size()) - 2);
  indices.push_back(static_cast<int>(points.size()) - 1);
  std::vector<int> expected, ours;
  int undecided = 0;
  for (int i : indices) {
    if (fast::IsInlier(m, points[i], normals[i], w, threshold)) expected.push_back(i);
  }
  for (int i : indices) {  // how many the approximation leaves to acos: the test must have some
    const Eigen::Vector3d q = points[i].cast<double>() - m.point;
    const Eigen::Vector3d radial = q - q.dot(m.axis) * m.axis;
    const double c = std::min(1.0, std::abs(normals[i].cast<double>().dot(radial)) / radial.norm());
    const double score = w * std::acos(c) + (1 - w) * std::abs(radial.norm() - m.radius);
    undecided += std::abs(score - threshold) < w * 1e-4;
  }
  ASSERT_GT(undecided, 10);
  ASSERT_GT(expected.size(), indices.size() / 10);
  ASSERT_LT(expected.size(), indices.size() * 9 / 10);
  EXPECT_EQ(fast::Inliers(m, points, normals, indices, w, threshold, &ours),
            static_cast<int>(expected.size()));
  EXPECT_EQ(ours, expected);
}

}  // namespace
}  // namespace cylpose::estimator
