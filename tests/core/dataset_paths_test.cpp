#include "core/dataset_paths.h"

#include <gtest/gtest.h>

namespace cylpose {
namespace {

// The layout of DESIGN.md section 5, spelled out: other tools rely on these names.
TEST(DatasetPaths, NameEveryFileOfTheContract) {
  const DatasetPaths p("/data/run");
  EXPECT_EQ(p.cameras_json(), "/data/run/cameras.json");
  EXPECT_EQ(p.frames_csv(), "/data/run/frames.csv");
  EXPECT_EQ(p.frames_dir(), "/data/run/frames");
  EXPECT_EQ(p.frame_dir(42), "/data/run/frames/000042");
  EXPECT_EQ(p.cloud(7, "camera1"), "/data/run/frames/000007/camera1.pcd");
  EXPECT_EQ(DatasetPaths::DepthFile("c"), "c_depth.png");
  EXPECT_EQ(DatasetPaths::RgbFile("c"), "c_rgb.png");
  EXPECT_EQ(DatasetPaths::LabelFile("c"), "c_label.png");
}

TEST(FrameFolderName, IsSixDigitsAndParsesBack) {
  EXPECT_EQ(FrameFolderName(0), "000000");
  EXPECT_EQ(FrameFolderName(1234567), "1234567");  // wider frames keep every digit
  int frame = -1;
  EXPECT_TRUE(ParseFrameFolderName("000042", &frame));
  EXPECT_EQ(frame, 42);
  EXPECT_TRUE(ParseFrameFolderName("999999999", &frame));
  EXPECT_EQ(frame, 999999999);
  for (const char* bad : {"", "00004a", "000042.tmp", "-1", "1234567890"}) {
    frame = -1;
    EXPECT_FALSE(ParseFrameFolderName(bad, &frame)) << bad;
    EXPECT_EQ(frame, -1) << bad;  // untouched
  }
}

}  // namespace
}  // namespace cylpose
