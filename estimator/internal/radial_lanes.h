#pragma once
// The estimator's four-lane vector type (Lanes: the wall fit's, RANSAC's, the normals' roots and
// covariances', model_fit's blocks'), and four points' radial offsets from an axis at once, for
// the wall fit and RANSAC's inlier test (wall_fit.cpp, cylinder_ransac.cpp): the operations of
// Cone::Residual and IsInlier in Eigen's order (the dot product (x a_x + y a_y) + z a_z, the
// squared norm (x^2 + y^2) + z^2, a correctly rounded root), so each lane has the bits one point
// alone gets. The including file is built without errno (estimator/CMakeLists.txt), so the four
// roots are one vector instruction. Internal to estimator/.

#include <cmath>

#include <Eigen/Core>

namespace cylpose::estimator::lanes {

using Lanes = double __attribute__((vector_size(32)));  // four points' values, one per lane

// The offsets q of four points from a point on the axis, split along the unit `axis`: t = q .
// axis, the radial part r = q - t axis and its length. By reference, not by value: a 32-byte
// vector in a register is an AVX calling convention.
struct Radial {
  Lanes t, x, y, z, distance;
};
[[gnu::always_inline]] inline void RadialOf(const Lanes& qx, const Lanes& qy, const Lanes& qz,
                                            const Eigen::Vector3d& axis, Radial& r) {
  const double ax = axis.x(), ay = axis.y(), az = axis.z();
  r.t = qx * ax + qy * ay + qz * az;
  r.x = qx - r.t * ax;
  r.y = qy - r.t * ay;
  r.z = qz - r.t * az;
  const Lanes squared = r.x * r.x + r.y * r.y + r.z * r.z;
  r.distance = Lanes{std::sqrt(squared[0]), std::sqrt(squared[1]), std::sqrt(squared[2]),
                     std::sqrt(squared[3])};
}

}  // namespace cylpose::estimator::lanes
