#include "robots/signed_distance.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace cylpose::robots {
namespace {

Visual Shape(ShapeType type) {
  Visual v;
  v.type = type;
  v.radius_m = 0.05;
  v.length_m = 0.4;
  v.box_size_m = Eigen::Vector3d(0.2, 0.1, 0.3);
  return v;
}

// Closed forms: a point's distance to the surface, by hand.
TEST(SignedDistance, IsTheClosedFormOfEachPrimitive) {
  Eigen::Vector3d n;
  const SurfaceShape cylinder = SurfaceShape::Of(Shape(ShapeType::kCylinder));
  EXPECT_NEAR(SignedDistance(cylinder, {0.3, 0.4, 0.1}, &n), 0.5 - 0.05, 1e-15);  // radial
  EXPECT_NEAR(n.dot(Eigen::Vector3d(0.6, 0.8, 0)), 1, 1e-15);
  EXPECT_NEAR(SignedDistance(cylinder, {0.01, 0, 0.25}, &n), 0.05, 1e-15);  // beyond the cap
  EXPECT_NEAR(SignedDistance(cylinder, {0.08, 0, 0.24}, &n), 0.05, 1e-15);  // beyond the rim
  EXPECT_NEAR(SignedDistance(cylinder, {0.02, 0, 0}, &n), -0.03, 1e-15);    // inside
  const SurfaceShape box = SurfaceShape::Of(Shape(ShapeType::kBox));
  EXPECT_NEAR(SignedDistance(box, {0.2, 0, 0}, &n), 0.1, 1e-15);
  EXPECT_NEAR(SignedDistance(box, {0.13, 0.09, 0}, &n), 0.05, 1e-15);  // off an edge: 3-4-5
  EXPECT_NEAR(SignedDistance(box, {0, 0, 0.12}, &n), -0.03, 1e-15);    // 0.03 inside the top face
  const SurfaceShape sphere = SurfaceShape::Of(Shape(ShapeType::kSphere));
  EXPECT_NEAR(SignedDistance(sphere, {0, 0.3, 0.4}, &n), 0.45, 1e-15);
  const SurfaceShape mesh = SurfaceShape::Of(Shape(ShapeType::kMesh));
  EXPECT_FALSE(mesh.has_distance());
  EXPECT_TRUE(std::isinf(SignedDistance(mesh, {0, 0, 0}, &n)));
}

// The gradient is the distance's derivative: central differences (error ~ h^2 d''' ~ 1e-10 at
// h = 1e-5, away from edges where the distance is not smooth) agree far inside 1e-6.
TEST(SignedDistance, GradientIsTheDerivativeOfTheDistance) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (ShapeType type : {ShapeType::kCylinder, ShapeType::kBox, ShapeType::kSphere}) {
    const SurfaceShape s = SurfaceShape::Of(Shape(type));
    int checked = 0;
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d p(u(rng), u(rng), u(rng));
      Eigen::Vector3d n, ignored;
      const double d = SignedDistance(s, p, &n);
      EXPECT_NEAR(n.norm(), 1, 1e-12);
      const double h = 1e-5;
      Eigen::Vector3d numeric;
      bool smooth = true;
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d a = p, b = p;
        a[k] += h;
        b[k] -= h;
        Eigen::Vector3d na, nb;
        const double da = SignedDistance(s, a, &na), db = SignedDistance(s, b, &nb);
        smooth = smooth && (na - n).norm() < 1e-3 && (nb - n).norm() < 1e-3;
        numeric[k] = (da - db) / (2 * h);
      }
      if (!smooth || std::abs(d) < 1e-4) continue;  // across an edge or a medial surface
      EXPECT_LT((numeric - n).norm(), 1e-6) << static_cast<int>(type) << " at " << p.transpose();
      ++checked;
    }
    EXPECT_GT(checked, 150) << static_cast<int>(type);
  }
}

// The distance alone is the distance with the gradient, bit for bit (the fit's pairing tests it
// against its gates either way): every branch of each primitive (a cylinder's side, cap and rim,
// a box's inside and outside, a sphere's), on points spread inside and around each.
TEST(SignedDistance, WithoutTheGradientIsTheSameDistance) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  for (ShapeType type : {ShapeType::kCylinder, ShapeType::kBox, ShapeType::kSphere}) {
    const SurfaceShape s = SurfaceShape::Of(Shape(type));
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d p(u(rng), u(rng), u(rng));
      Eigen::Vector3d n;
      const double d = SignedDistance(s, p, &n);
      ASSERT_EQ(SignedDistance(s, p), d) << static_cast<int>(type) << " at " << p.transpose();
    }
  }
  const SurfaceShape mesh = SurfaceShape::Of(Shape(ShapeType::kMesh));  // no field: infinite
  EXPECT_TRUE(std::isinf(SignedDistance(mesh, {0, 0, 0})));
}

}  // namespace
}  // namespace cylpose::robots
