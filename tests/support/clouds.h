#pragma once
// Synthetic clouds with known answers for the estimator's stage tests.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Geometry>

#include "core/units.h"
#include "estimator/internal/pcl_stages.h"

namespace cylpose::testing {

using estimator::Cloud;

inline pcl::PointXYZRGB Point(const Eigen::Vector3d& p, std::uint8_t r = 200, std::uint8_t g = 20,
                              std::uint8_t b = 20) {
  pcl::PointXYZRGB q;
  q.getVector3fMap() = p.cast<float>();
  q.r = r;
  q.g = g;
  q.b = b;
  return q;
}

// The side of a cylinder facing one way (half its circumference), with radial Gaussian noise.
inline Cloud HalfCylinder(const Eigen::Vector3d& axis, double radius, double length, int n,
                          double noise_m, std::mt19937_64* rng) {
  const Eigen::Vector3d a = axis.normalized(), u = a.unitOrthogonal(), v = a.cross(u);
  std::uniform_real_distribution<double> along(-length / 2, length / 2), angle(0, kPi);
  std::normal_distribution<double> radial(0, noise_m);
  Cloud cloud;
  for (int i = 0; i < n; ++i) {
    const double t = angle(*rng);
    cloud.push_back(Point(Eigen::Vector3d(0.1, -0.2, 0.4) + along(*rng) * a +
                          (radius + radial(*rng)) * (std::cos(t) * u + std::sin(t) * v)));
  }
  return cloud;
}

// The angle between two axes as lines (direction ignored), in degrees.
inline double AxisErrorDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return RadToDeg(std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))));
}

}  // namespace cylpose::testing
