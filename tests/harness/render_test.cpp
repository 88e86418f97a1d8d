#include "harness/render.h"

#include <fstream>

#include <gtest/gtest.h>

#include "core/dataset_paths.h"
#include "core/error.h"
#include "tests/support/temp_dir.h"

namespace cylpose::harness {
namespace {
namespace fs = std::filesystem;

scenarios::Scenario Smoke() {
  return scenarios::LoadScenario(std::string(CYLPOSE_SOURCE_DIR) + "/scenarios/smoke.yaml");
}

TEST(RenderDataset, WritesTheFirstFramesAndRefusesToOverwriteWithoutResume) {
  const fs::path dir = testing::TestDir() / "data";
  RenderOptions o;
  o.out_dir = dir;
  o.max_frames = 2;
  o.threads = 1;
  const RunStatus status = RenderDataset(Smoke(), o);
  EXPECT_EQ(status.interrupted_by, 0);
  EXPECT_EQ(status.total, 2);
  EXPECT_EQ(status.done, 2);
  const DatasetPaths paths(dir);
  EXPECT_TRUE(fs::exists(paths.cameras_json()));
  EXPECT_TRUE(fs::exists(paths.cloud(1, "camera2")));
  EXPECT_FALSE(fs::exists(paths.frame_dir(2)));
  EXPECT_THROW(RenderDataset(Smoke(), o), InputError);
  // Resumed with a larger limit: the two frames are kept (their files untouched), one added.
  const auto written = fs::last_write_time(paths.cloud(0, "camera1"));
  o.resume = true;
  o.max_frames = 3;
  EXPECT_EQ(RenderDataset(Smoke(), o).done, 3);
  EXPECT_EQ(fs::last_write_time(paths.cloud(0, "camera1")), written);
  EXPECT_TRUE(fs::exists(paths.cloud(2, "camera1")));
}

}  // namespace
}  // namespace cylpose::harness
