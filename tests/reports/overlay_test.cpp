#include "reports/overlay.h"

#include <gtest/gtest.h>

#include "core/camera.h"

namespace cylpose::reports {
namespace {

// PNG's signature and the IHDR chunk's width and height (big-endian, bytes 16-23).
int Be32(const std::vector<std::uint8_t>& b, size_t at) {
  return b[at] << 24 | b[at + 1] << 16 | b[at + 2] << 8 | b[at + 3];
}

View GreyView() {
  View view;
  view.camera_name = "c";
  view.intrinsics = KinectV2Intrinsics();
  view.X_BC.translation() = Eigen::Vector3d(2, 0, 0);
  view.rgb.assign(3 * view.intrinsics.num_pixels(), 100);
  return view;
}

TEST(OverlayPng, IsAPngOfTheViewsSize) {
  const View view = GreyView();
  JointEstimate e;
  const std::vector<std::uint8_t> png = OverlayPng(view, e, kNoJointDeg, "caption");
  ASSERT_GT(png.size(), 24u);
  const std::vector<std::uint8_t> signature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  EXPECT_TRUE(std::equal(signature.begin(), signature.end(), png.begin()));
  EXPECT_EQ(Be32(png, 16), view.intrinsics.width_px);
  EXPECT_EQ(Be32(png, 20), view.intrinsics.height_px);
}

// A fitted cylinder in view is drawn: the image differs from the one without it.
TEST(OverlayPng, DrawsTheFittedCylinders) {
  const View view = GreyView();
  JointEstimate without, with;
  CylinderFit& fit = with.cylinders[PaperLink::kUpperArm];
  fit.valid = true;
  fit.point_B = Eigen::Vector3d(4, 0, -0.2);  // 2 m in front of the camera below
  fit.axis_B = Eigen::Vector3d(0, 0, 1);
  fit.length_m = 0.4;
  fit.radius_m = 0.05;
  // The camera at (2, 0, 0) looking along +x (optical z), its x along -y and y along -z.
  View looking = view;
  looking.X_BC.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  EXPECT_NE(OverlayPng(looking, with, kNoJointDeg, "x"),
            OverlayPng(looking, without, kNoJointDeg, "x"));
}

TEST(OverlayPng, IsEmptyWithoutColour) {
  View view = GreyView();
  view.rgb.clear();
  EXPECT_TRUE(OverlayPng(view, JointEstimate{}, kNoJointDeg, "c").empty());
}

}  // namespace
}  // namespace cylpose::reports
