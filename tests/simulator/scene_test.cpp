// The Embree scene against geometry whose ray hits are known in closed form.
#include "simulator/scene.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "robots/kinematic_model.h"
#include "simulator/occluder.h"
#include "tests/support/one_cylinder.h"
#include "tests/support/ur5.h"

namespace cylpose::simulator {
namespace {

using testing::OneCylinder;

// A ray along -x from x = 2 meets the cylinder's side at x = r: t = 2 - r, to float rounding
// (the cylinder is exact; 5e-5 also held the 128-facet tessellation it was until session 33).
TEST(Scene, RaysHitTheCylinderAndTheFloorWhereGeometrySays) {
  const robots::KinematicModel model = OneCylinder();
  Scene scene(model);
  scene.SetPosture(Eigen::VectorXd::Zero(0));
  const Eigen::Vector3f origin(2, 0, 0);
  const Eigen::Vector3f dirs[3] = {{-1, 0, 0}, {-1, 0, -0.35f}, {1, 0, 0}};
  RayHit hits[3];
  scene.Intersect(origin, dirs, 3, hits);
  ASSERT_GE(hits[0].object, 0);
  EXPECT_EQ(scene.object(hits[0].object).label, 3);
  EXPECT_NEAR(hits[0].t, 1.9, 5e-5);
  EXPECT_NEAR(hits[0].normal_B.x(), 1, 1e-3);  // facing the ray
  // Down to the floor at z = -0.7: t = 0.7 / 0.35 = 2, beyond the cylinder.
  ASSERT_GE(hits[1].object, 0);
  EXPECT_EQ(scene.object(hits[1].object).label, kLabelFloor);
  EXPECT_NEAR(hits[1].t, 2.0, 1e-5);
  EXPECT_EQ(hits[2].object, -1);  // away from everything
  bool alone[3];
  scene.IntersectLabelAlone(3, origin, dirs, 3, alone);
  EXPECT_TRUE(alone[0]);
  EXPECT_FALSE(alone[1]);  // passes below the cylinder's bottom (z = -0.3) at x = 0: z = -0.7
  EXPECT_FALSE(alone[2]);
}

// A shadow ray is blocked exactly when an intersection along it meets a robot visual or an
// occluder (Blocked stops at any hit; Intersect finds the nearest, the floor included): over a
// grid of origins just above the floor, around a posed UR5 and an operator (instanced shapes),
// towards a light from above.
// The signed distance to each occluder shape in its own frame (negative inside): the oracle the
// exact intersections are held to, found here by sphere tracing, a method that shares nothing
// with the closed forms.
double Distance(const Occluder& o, const Eigen::Vector3d& p_B) {
  const Eigen::Vector3d p = o.X_BO.inverse() * p_B;
  const double h = o.length_m / 2, r = o.radius_m;
  switch (o.shape) {
    case OccluderShape::kBox: {
      const Eigen::Vector3d q = p.cwiseAbs() - o.box_size_m / 2;
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    case OccluderShape::kCylinder: {
      const Eigen::Vector2d q(p.head<2>().norm() - r, std::abs(p.z()) - h);
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    case OccluderShape::kCapsule:
      return Eigen::Vector3d(p.x(), p.y(), p.z() - std::clamp(p.z(), -h, h)).norm() - r;
    case OccluderShape::kSphere:
      return p.norm() - r;
  }
  return 0;
}

// Each shape, tilted and moved, seen from 1.5 m through a fan of rays over its silhouette: where
// sphere tracing of the distance above (to 1 nm) meets it, the intersection does at the same t
// (to float rounding: 10 um, more at grazing incidence), with the distance's gradient as its normal
// (to 0.1 degree); where the tracing misses, so does it. Rays within 0.5 mm of the silhouette
// (where tracing creeps and either may be right) are not compared.
TEST(Scene, ExactOccludersMeetRaysWhereTheirDistanceFunctionsSay) {
  std::vector<Occluder> shapes(4);
  shapes[0].shape = OccluderShape::kBox;
  shapes[0].box_size_m = Eigen::Vector3d(0.3, 0.2, 0.4);
  shapes[1].shape = OccluderShape::kCylinder;
  shapes[2].shape = OccluderShape::kCapsule;
  shapes[3].shape = OccluderShape::kSphere;
  for (int i = 1; i < 4; ++i) {
    shapes[i].radius_m = 0.06 + 0.03 * i;
    shapes[i].length_m = 0.35;
  }
  SceneOptions options;
  options.floor = false;
  const robots::KinematicModel model = OneCylinder();
  Scene scene(model, options);
  const Eigen::Vector3f origin(1.5f, 0.2f, 0.3f);
  int compared = 0, hits = 0;
  for (Occluder& o : shapes) {
    o.X_BO.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()))
                          .toRotationMatrix();
    o.X_BO.translation() = Eigen::Vector3d(0, -0.6, 0.1);  // beside the cylinder robot
    scene.SetOccluders({o});
    const Eigen::Vector3d centre = o.X_BO.translation();
    std::vector<Eigen::Vector3f> dirs;
    for (int a = -40; a <= 40; ++a) {
      for (int b = -40; b <= 40; ++b) {
        const Eigen::Vector3d d = centre - origin.cast<double>() + Eigen::Vector3d(0, a, b) * 0.008;
        dirs.push_back(d.cast<float>());
      }
    }
    std::vector<RayHit> hit(dirs.size());
    scene.Intersect(origin, dirs.data(), static_cast<int>(dirs.size()), hit.data());
    for (size_t k = 0; k < dirs.size(); ++k) {
      const Eigen::Vector3d d = dirs[k].cast<double>();
      double t = 0, nearest = 1e9;
      bool met = false;
      for (int step = 0; step < 2000 && t < 10; ++step) {
        const double dist = Distance(o, origin.cast<double>() + t * d);
        nearest = std::min(nearest, dist);
        if (dist < 1e-9) {
          met = true;
          break;
        }
        t += dist / d.norm();
      }
      // Near the silhouette on the way in or out: not compared.
      if (!met && nearest < 5e-4) continue;
      Eigen::Vector3d g = Eigen::Vector3d::UnitX();  // the distance's gradient where met
      double incidence = 1;                          // |cos| of the angle to it
      if (met) {
        const Eigen::Vector3d p = origin.cast<double>() + t * d;
        for (int i = 0; i < 3; ++i) {
          Eigen::Vector3d e = Eigen::Vector3d::Zero();
          e[i] = 1e-7;
          g[i] = (Distance(o, p + e) - Distance(o, p - e)) / 2e-7;
        }
        g.normalize();
        incidence = std::abs(g.dot(d.normalized()));
        if (incidence < 0.02 && hit[k].object < 0) continue;  // grazing the silhouette
      }
      ++compared;
      ASSERT_EQ(met, hit[k].object >= 0) << "shape " << static_cast<int>(o.shape) << " ray " << k;
      if (!met) continue;
      ++hits;
      EXPECT_EQ(scene.object(hit[k].object).label, kLabelOccluder);
      // Float rounding: a few um at 1.5 m, growing as 1 / incidence where the quadratic's
      // discriminant cancels (the tracing's own stop, 1 nm / incidence, is negligible).
      EXPECT_NEAR(hit[k].t, t, (10e-6 + 3e-6 / incidence) / d.norm())
          << "shape " << static_cast<int>(o.shape);
      EXPECT_GT(hit[k].normal_B.cast<double>().dot(g), std::cos(0.1 * M_PI / 180))
          << "shape " << static_cast<int>(o.shape) << " ray " << k;
    }
  }
  EXPECT_GT(compared, 4 * 6000);  // most of each fan of 6,561
  EXPECT_GT(hits, 4 * 1000);
}

// Two spheres on one ray from x = 2, given in either order: r = 0.1 at x = 1 and r = 0.3 at
// x = 0.5 behind it. Along the axis the nearer is the hit, at its closed-form t (float rounding at
// 2 m: 1 um); a ray 0.25 m off the axis at x = 0.5 (0.167 at x = 1, past the small one's radius)
// meets the far one alone.
TEST(Scene, OfTwoOccludersOnARayTheNearerIsHit) {
  Occluder near_sphere, far_sphere;
  near_sphere.shape = far_sphere.shape = OccluderShape::kSphere;
  near_sphere.radius_m = 0.1;
  far_sphere.radius_m = 0.3;
  near_sphere.X_BO.translation() = Eigen::Vector3d(1.0, -0.6, 0.1);
  far_sphere.X_BO.translation() = Eigen::Vector3d(0.5, -0.6, 0.1);
  SceneOptions options;
  options.floor = false;
  const robots::KinematicModel model = OneCylinder();
  Scene scene(model, options);
  const Eigen::Vector3f origin(2.0f, -0.6f, 0.1f);
  const Eigen::Vector3f dirs[2] = {{-1, 0, 0}, {-1, 0.25f / 1.5f, 0}};
  for (const bool near_first : {true, false}) {
    scene.SetOccluders(near_first ? std::vector<Occluder>{near_sphere, far_sphere}
                                  : std::vector<Occluder>{far_sphere, near_sphere});
    RayHit hits[2];
    scene.Intersect(origin, dirs, 2, hits);
    EXPECT_EQ(hits[0].object, scene.occluder_object(near_first ? 0 : 1));
    EXPECT_NEAR(hits[0].t, 0.9, 1e-6);  // the small sphere's face at x = 1.1
    EXPECT_NEAR(hits[0].normal_B.x(), 1, 1e-6);
    EXPECT_EQ(hits[1].object, scene.occluder_object(near_first ? 1 : 0));
  }
}

TEST(Scene, ShadowRaysAreBlockedWhereAnIntersectionMeetsAnObject) {
  Scene scene(testing::Ur5());
  scene.SetPosture(testing::Posture(30, -60, 45));
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  X_BF.translation() = Eigen::Vector3d(0.2, -0.8, -0.7);
  scene.SetOccluders(HumanOperator(X_BF));
  const Eigen::Vector3f dir = Eigen::Vector3f(0.3f, -0.2f, 1.0f).normalized();
  std::vector<Eigen::Vector3f> origins;
  for (float x = -1.0f; x <= 1.0f; x += 0.04f) {
    for (float y = -1.2f; y <= 0.6f; y += 0.04f) origins.emplace_back(x, y, -0.69f);
  }
  std::vector<std::uint8_t> blocked(origins.size());
  scene.Blocked(origins.data(), dir, static_cast<int>(origins.size()), blocked.data());
  int disagree = 0, num_blocked = 0;
  for (size_t i = 0; i < origins.size(); ++i) {
    RayHit hit;
    scene.Intersect(origins[i], &dir, 1, &hit);
    const bool meets = hit.object >= 0 && scene.object(hit.object).label != kLabelFloor;
    disagree += meets != (blocked[i] != 0);
    num_blocked += blocked[i];
  }
  EXPECT_EQ(disagree, 0);
  // Both answers occur: the arm's and the operator's shadows fall on the grid (358 of its 2,300
  // origins), and most of it is in the light.
  EXPECT_GT(num_blocked, 100);
  EXPECT_LT(num_blocked, static_cast<int>(origins.size()) / 2);
}

// The robot's primitives in closed form against Embree's triangles of them, the renderer's way
// until session 33 (cylinders with 4,096 facets around: a chord error of r (1 - cos(pi / 4096)),
// 0.02 um at the UR5's largest radius, and facet normals within pi / 4,096 = 0.044 deg of the
// true ones): a camera's rays over the posed UR5 and its pedestal meet the same object, at points
// within 20 um (float rounding of t near 2 m is about 0.2 um; 20 um leaves room for grazing
// incidence), with normals within 0.1 deg. Rays that pass within the chord error of an edge (a
// cap's rim, a box's edge) may meet another face or object there, or none, or miss the
// polygon's rim and enter centimetres later: at most 0.1 % of the robot's rays may disagree
// (measured: 7 of 13,415 and 8 of 14,019). A cylinder's top caps rendered 2 % too wide fail
// this (checked: 75 and 35 rays disagree).
TEST(Scene, TheRobotsExactShapesMeetRaysWhereAFineTessellationDoes) {
  SceneOptions fine;
  fine.exact_primitives = false;
  fine.cylinder_segments = 4096;
  Scene exact(testing::Ur5()), tessellated(testing::Ur5(), fine);
  for (const Eigen::VectorXd& q :
       {testing::Posture(30, -60, 45), testing::Posture(-70, -120, 80)}) {
    exact.SetPosture(q);
    tessellated.SetPosture(q);
    const Eigen::Vector3f origin(1.2f, -1.4f, 0.9f);
    std::vector<Eigen::Vector3f> dirs;
    for (int a = -150; a <= 150; ++a) {
      for (int b = -150; b <= 150; ++b) {
        dirs.push_back((Eigen::Vector3f(-1.2f, 1.4f, -0.7f) +
                        Eigen::Vector3f(0.004f * a, 0.004f * a, 0.004f * b))
                           .normalized());
      }
    }
    const int n = static_cast<int>(dirs.size());
    std::vector<RayHit> e(n), t(n);
    exact.Intersect(origin, dirs.data(), n, e.data());
    tessellated.Intersect(origin, dirs.data(), n, t.data());
    int robot = 0, disagree = 0;
    for (int k = 0; k < n; ++k) {
      const bool on_robot = e[k].object >= 0 && exact.object(e[k].object).label <= kLabelPedestal;
      if (!on_robot) continue;
      ++robot;
      disagree += e[k].object != t[k].object || std::abs(e[k].t - t[k].t) > 20e-6f ||
                  e[k].normal_B.dot(t[k].normal_B) < std::cos(DegToRad(0.1));
    }
    EXPECT_GT(robot, 10000);  // the arm fills much of the fan (13,415 and 14,019 rays)
    EXPECT_LE(disagree, robot / 1000);
  }
}

TEST(Scene, BoundsFollowThePosture) {
  Scene scene(testing::Ur5());
  scene.SetPosture(testing::Posture(0, -90, 0));
  const auto up = scene.LabelBoundsCorners(5);  // the forearm, straight up over the shoulder
  scene.SetPosture(testing::Posture(0, 0, 0));
  const auto out = scene.LabelBoundsCorners(5);  // straight out along -x
  ASSERT_EQ(up.size() % 8, 0u);
  ASSERT_FALSE(up.empty());
  double up_z = -1e9, out_x = 1e9;
  for (const auto& p : up) up_z = std::max(up_z, p.z());
  for (const auto& p : out) out_x = std::min(out_x, p.x());
  EXPECT_GT(up_z, 0.8);    // d1 + |a2| + |a3| = 0.906 m up at the wrist end
  EXPECT_LT(out_x, -0.7);  // a2 + a3 = -0.817 m out
  EXPECT_TRUE(scene.LabelBoundsCorners(kLabelOccluder).empty());
  EXPECT_EQ(scene.ObjectBoundsCorners().size() % 8, 0u);
}

}  // namespace
}  // namespace cylpose::simulator
