#include "harness/estimate.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/dataset_paths.h"
#include "core/error.h"
#include "harness/render.h"
#include "tests/support/temp_dir.h"

namespace cylpose::harness {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Three frames of the smoke scenario rendered once per test.
fs::path Dataset(const fs::path& dir) {
  RenderOptions o;
  o.out_dir = dir / "data";
  o.max_frames = 3;
  o.threads = 2;
  RenderDataset(scenarios::LoadScenario(std::string(CYLPOSE_SOURCE_DIR) + "/scenarios/smoke.yaml"),
                o);
  return o.out_dir;
}

std::vector<std::string> Lines(const fs::path& path) {
  std::ifstream file(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(file, line);) lines.push_back(line);
  return lines;
}

TEST(EstimateDataset, WritesARowPerFrameAndScoresAgainstTheTruth) {
  const fs::path dir = testing::TestDir();
  const fs::path data = Dataset(dir);
  EstimateOptions o;
  o.out = dir / "estimates.csv";
  const EstimateOutcome out = EstimateDataset(data, o);
  EXPECT_EQ(out.frames, 3);
  EXPECT_EQ(out.skipped, 0);
  const std::vector<std::string> lines = Lines(o.out);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_THAT(lines[0], HasSubstr("frame,q1_est_deg,q2_est_deg,q3_est_deg,q1_status"));
  const auto j = nlohmann::json::parse(ScoreEstimates(data, o.out, "mine"));
  EXPECT_EQ(j["frames"], 3);
  // The smoke scenario's postures with an operator: proposed measures q1 on most frames, and
  // within its smoke gate of 2 degrees on average.
  EXPECT_GE(j["methods"]["mine"]["joints"]["q1"]["measured"].get<int>() +
                j["methods"]["mine"]["joints"]["q1"]["compensated"].get<int>(),
            2);
  EXPECT_LT(j["methods"]["mine"]["joints"]["q1"]["mae_deg"].get<double>(), 2.0);
}

TEST(EstimateDataset, AMissingCloudIsBadInputUnlessSkipped) {
  const fs::path dir = testing::TestDir();
  const fs::path data = Dataset(dir);
  fs::remove(DatasetPaths(data).cloud(1, "camera2"));
  EstimateOptions o;
  o.out = dir / "estimates.csv";
  try {
    EstimateDataset(data, o);
    FAIL() << "estimated a frame without its cloud";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("000001/camera2.pcd"));
  }
  EXPECT_FALSE(fs::exists(o.out));  // nothing half-written
  o.skip_bad_frames = true;
  const EstimateOutcome out = EstimateDataset(data, o);
  EXPECT_EQ(out.skipped, 1);
  EXPECT_EQ(Lines(o.out).size(), 3u);  // header and two frames
  // Scored, the skipped frame counts as unmeasurable.
  const auto j = nlohmann::json::parse(ScoreEstimates(data, o.out, "mine"));
  EXPECT_GE(j["methods"]["mine"]["joints"]["q1"]["unmeasurable"].get<int>(), 1);
}

}  // namespace
}  // namespace cylpose::harness
