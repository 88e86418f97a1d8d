#include "robots/distance_field.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"

#include "robots/mesh.h"
#include "robots/signed_distance.h"
#include "robots/urdf.h"

namespace cylpose::robots {
namespace {

SurfaceShape BoxShape(const Eigen::Vector3d& size) {
  Visual v;
  v.type = ShapeType::kBox;
  v.box_size_m = size;
  return SurfaceShape::Of(v);
}

// The field of a box mesh against the box's closed form over the grid's whole extent. The
// interpolant is a convex combination of the cell's node values, each exact and within the
// node's distance of d(p) (a distance is 1-Lipschitz), so it cannot be off by more than the
// cell's diagonal h sqrt(3); a wrong sign anywhere would be off by twice |d|. A point farther
// than that diagonal from the surface therefore has the closed form's sign.
TEST(DistanceField, AgreesWithTheClosedFormOfABox) {
  const Eigen::Vector3d size(0.2, 0.1, 0.3);
  const TriangleMesh mesh = BoxTriangles(size.cast<float>() / 2);
  const DistanceField field(mesh);
  const SurfaceShape box = BoxShape(size);
  const double h = field.resolution_m(), bound = h * std::sqrt(3.0);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  int checked = 0;
  std::vector<double> errors;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    Eigen::Vector3d n, n_exact;
    const double d = field.Sample(p, &n), exact = SignedDistance(box, p, &n_exact);
    if (std::abs(exact) > 0.04) continue;  // within the padding (5 cm) and the fit's gates
    ++checked;
    errors.push_back(std::abs(d - exact));
    EXPECT_LE(std::abs(d - exact), bound) << p.transpose();
    if (std::abs(exact) > bound) {
      EXPECT_EQ(d < 0, exact < 0) << p.transpose();
    }
  }
  ASSERT_GT(checked, 5000);
  std::sort(errors.begin(), errors.end());
  // Flat faces: the distance is linear along them and the interpolant exact except in cells
  // cut by an edge's or the medial axis's kink (a few % of the cells here).
  EXPECT_LT(errors[errors.size() / 2], 1e-5);
}

// A hole (a missing triangle) flips the parity of the grid lines through it along one axis only:
// the other two outvote it, so the inside stays inside.
TEST(DistanceField, AHoleInTheMeshDoesNotTurnItInsideOut) {
  const Eigen::Vector3d size(0.2, 0.1, 0.3);
  TriangleMesh mesh = BoxTriangles(size.cast<float>() / 2);
  mesh.triangles.erase(mesh.triangles.begin() + 2);  // half of one face
  const DistanceField field(mesh);
  const SurfaceShape box = BoxShape(size);
  const double bound = field.resolution_m() * std::sqrt(3.0);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  int inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    Eigen::Vector3d n;
    const double exact = SignedDistance(box, p, &n);
    if (std::abs(exact) < bound || std::abs(exact) > 0.04) continue;
    inside += exact < 0;
    EXPECT_EQ(field.Sample(p, &n) < 0, exact < 0) << p.transpose();
  }
  EXPECT_GT(inside, 500);
}

// A shipped detailed mesh (the UR5's upper-arm tube: collars, caps, 2,304 triangles) against the
// exact distance to its triangles, at points within 3 mm of its surface, where a fit's points
// lie. Measured (2.5 mm grid): median 0.01 mm, largest 0.8 mm, at the caps' rims. Bounds: the
// median at 0.05 mm (30 times below the sensor's noise), every point within the cell-diagonal
// bound of the box test.
TEST(DistanceField, IsCloseToTheExactDistanceNearAMeshSurface) {
  const TriangleMesh mesh =
      LoadMesh(ShippedUrdfPath("ur5_detailed").parent_path() / "meshes" / "upper_arm_tube.obj");
  const DistanceField field(mesh);
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<size_t> pick(0, mesh.triangles.size() - 1);
  std::uniform_real_distribution<double> u(0, 1), off(-0.003, 0.003);
  std::vector<double> errors;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3i& t = mesh.triangles[pick(rng)];
    double a = u(rng), b = u(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const Eigen::Vector3d on = (1 - a - b) * mesh.vertices_G_m[t[0]].cast<double>() +
                               a * mesh.vertices_G_m[t[1]].cast<double>() +
                               b * mesh.vertices_G_m[t[2]].cast<double>();
    const Eigen::Vector3d p = on + Eigen::Vector3d(off(rng), off(rng), off(rng));
    Eigen::Vector3d n;
    errors.push_back(std::abs(std::abs(field.Sample(p, &n)) - ExactMeshDistance(mesh, p)));
    EXPECT_NEAR(n.norm(), 1, 1e-9);
  }
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 5e-5);
  EXPECT_LT(errors.back(), field.resolution_m() * std::sqrt(3.0));
}

// The gradient is the outward normal: on a sphere (the box mesh's SurfaceShape would not do:
// its normal jumps at the edges), radial, off by the interpolant's cell-sized smoothing.
TEST(DistanceField, GradientIsTheOutwardNormal) {
  TriangleMesh sphere;
  const int around = 96, up = 48;
  const double r = 0.06;
  for (int j = 0; j <= up; ++j) {
    for (int i = 0; i < around; ++i) {
      const double polar = M_PI * j / up, az = 2 * M_PI * i / around;
      sphere.vertices_G_m.emplace_back(r * std::sin(polar) * std::cos(az),
                                       r * std::sin(polar) * std::sin(az), r * std::cos(polar));
    }
  }
  for (int j = 0; j < up; ++j) {
    for (int i = 0; i < around; ++i) {
      const int a = j * around + i, b = j * around + (i + 1) % around;
      const int c = a + around, d = b + around;
      sphere.triangles.emplace_back(a, b, d);
      sphere.triangles.emplace_back(a, d, c);
    }
  }
  const DistanceField field(sphere);
  std::mt19937_64 rng(6);
  std::normal_distribution<double> g(0, 1);
  double worst_deg = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3d p = (r + 0.004 * (2 * (i % 2) - 1) * 0.5) * dir;  // 2 mm in or out
    Eigen::Vector3d n;
    field.Sample(p, &n);
    worst_deg = std::max(worst_deg, std::acos(std::min(1.0, n.dot(dir))) * 180 / M_PI);
  }
  // The interpolant's gradient is piecewise bilinear: across a 2.5 mm cell at 60 mm radius the
  // normal turns 2.4 deg; 3 deg bounds it (a sign error would be 180).
  EXPECT_LT(worst_deg, 3.0);
}

TEST(DistanceField, RefusesAMeshWithoutTriangles) {
  EXPECT_THROW(DistanceField(TriangleMesh{}), InputError);
}

}  // namespace
}  // namespace cylpose::robots
