#include "simulator/internal/link_visibility.h"

#include <gtest/gtest.h>

#include "robots/kinematic_model.h"
#include "simulator/rig.h"
#include "tests/support/one_cylinder.h"

namespace cylpose::simulator::internal {
namespace {

using testing::OneCylinder;

// A camera 2 m away on +x looking at the cylinder: its box is around the image centre, widened
// by 8 px, and the link is above the floor as the camera is.
TEST(LinkVisibility, TheLinksBoxIsItsProjectionWidened) {
  const robots::KinematicModel model = OneCylinder();
  Scene scene(model);
  scene.SetPosture(Eigen::VectorXd::Zero(0));
  const CameraIntrinsics K = KinectV2Intrinsics();
  const Eigen::Isometry3d X_BC =
      LookAt(Eigen::Vector3d(2, 0, 0), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  const std::vector<AloneBox> boxes = AloneBoxes(scene, K, X_BC);
  ASSERT_EQ(boxes.size(), 1u);
  const AloneBox& b = boxes[0];
  EXPECT_EQ(b.link, 3);
  EXPECT_TRUE(b.floor_hides_nothing);
  // Half-width of the bounds seen from 1.9 m: fx 0.1 / 1.9 = 19 px; half-height 0.3 / 1.9
  // fx = 58 px (the nearer corners reach a little wider); plus the 8 px margin.
  EXPECT_NEAR((b.u0 + b.u1) / 2.0, K.cx_px, 2);
  EXPECT_NEAR((b.v0 + b.v1) / 2.0, K.cy_px, 2);
  EXPECT_GE(b.u1 - b.u0, 2 * (19 + 8));
  EXPECT_LE(b.u1 - b.u0, 2 * (24 + 8) + 2);
  EXPECT_GE(b.v1 - b.v0, 2 * (58 + 8));
  EXPECT_LE(b.v1 - b.v0, 2 * (62 + 8) + 2);
}

// Of the rays of a chunk, only those that did not hit the link, hit something (not sky) and
// could reach it are cast against the link alone; those that meet it count.
TEST(LinkVisibility, CountsTheRaysAnOccluderTookFromTheLink) {
  const robots::KinematicModel model = OneCylinder();
  Scene scene(model);
  scene.SetPosture(Eigen::VectorXd::Zero(0));
  const Eigen::Vector3f origin(2, 0, 0);
  const AloneBox box{3, 0, 4, 0, 0, true};  // one row of five pixels
  // Rays: at the cylinder (occluder in front), at the cylinder (the link itself), at it again
  // (floor: cannot hide it from this side), at it (sky), away from it (occluder).
  const std::uint8_t label[5] = {kLabelOccluder, 3, kLabelFloor, kLabelNothing, kLabelOccluder};
  const float ax[5] = {-1, -1, -1, -1, 1}, ay[5] = {0, 0, 0, 0, 0}, az[5] = {0, 0, 0, 0, 0};
  AloneScratch scratch;
  std::array<int, 9> hits{};
  CountAloneHits(scene, {box}, origin, 5, 0, 1, label, ax, ay, az, &scratch, &hits);
  EXPECT_EQ(hits[3], 1);
  for (int l = 0; l < 9; ++l) {
    if (l != 3) {
      EXPECT_EQ(hits[l], 0) << l;
    }
  }
}

}  // namespace
}  // namespace cylpose::simulator::internal
