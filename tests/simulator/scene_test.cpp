// The Embree scene against geometry whose ray hits are known in closed form.
#include "simulator/scene.h"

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

// A ray along -x from x = 2 meets the cylinder's side at x = r: t = 2 - r, to the tessellation's
// sagitta (r (1 - cos(pi / 128)) = 3e-5 m at 128 segments) and float rounding.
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
