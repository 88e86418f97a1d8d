#include "reports/evaluation.h"

#include <cmath>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "tests/support/estimates.h"
#include "tests/support/temp_dir.h"

namespace cylpose::reports {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TestDir;

TEST(Overlay, ShowsTheFrameWithFewestLinkTwoPointsEarliestFirst) {
  const JointEstimate e = testing::MeasuredAndCompensated(0, 0, 0, 1);
  EXPECT_EQ(OverlayFrame({}), -1);
  EXPECT_EQ(OverlayFrame({MakeErrorRow(3, "a", {}, e, 40, 0), MakeErrorRow(1, "a", {}, e, 12, 0),
                          MakeErrorRow(5, "a", {}, e, 12, 0), MakeErrorRow(0, "a", {}, e, 90, 0)}),
            1);
}

// Shard `index` of two: one row of proposed at `frame`, with `link2_points` and the run's
// description `run`.
Evaluation OneRowShard(const std::string& scenario, int index, int frame,
                       const std::string& run = "", int link2_points = 10) {
  Evaluation shard;
  shard.scenario = scenario;
  shard.shard = {index, 2};
  shard.run = run;
  shard.rows = {MakeErrorRow(frame, "proposed", {}, testing::MeasuredAndCompensated(0, 0, 0, 1),
                             link2_points, 0)};
  shard.frames = 1;
  return shard;
}

// The message MergeShards refuses dir/0 and dir/1 with; a failure when it merges them.
std::string MergeError(const fs::path& dir) {
  try {
    MergeShards({dir / "0", dir / "1"});
  } catch (const InputError& error) {
    return error.what();
  }
  ADD_FAILURE() << "merged shards it should refuse";
  return "";
}

TEST(Merge, RefusesShardsOfAnotherScenarioOrFramesOutsideTheShard) {
  const fs::path dir = TestDir();
  WriteEvaluation(dir / "0", OneRowShard("a", 0, 0));
  WriteEvaluation(dir / "1", OneRowShard("b", 1, 1));
  EXPECT_THAT(MergeError(dir), HasSubstr("1/summary.json: scenario: 'b', but"));
  WriteEvaluation(dir / "1", OneRowShard("a", 1, 2));  // frame 2 is shard 0's
  EXPECT_THAT(MergeError(dir), HasSubstr("frame 2 is not in shard 1/2"));
}

TEST(Merge, RefusesShardsOfAnotherRunNamingWhatDiffers) {
  const fs::path dir = TestDir();
  WriteEvaluation(dir / "0", OneRowShard("a", 0, 0, R"({"seed": 1, "rig": {"noise": 1}})"));
  WriteEvaluation(dir / "1", OneRowShard("a", 1, 1, R"({"seed": 1, "rig": {"noise": 2}})"));
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir / "0/summary.json"))["run"]["rig"]["noise"], 1);
  EXPECT_THAT(MergeError(dir), HasSubstr("1/summary.json: run.rig.noise: another run than the "
                                         "first shard's: 2 here, 1 in"));
  // A shard without a description (written before it existed) beside one with it.
  WriteEvaluation(dir / "1", OneRowShard("a", 1, 1));
  EXPECT_THAT(MergeError(dir),
              HasSubstr("1/summary.json: run: another run than the first shard's"));
}

TEST(WriteEvaluation, WritesTheOverlayItIsGivenAndRemovesAStaleOne) {
  const fs::path dir = TestDir();
  Evaluation e;
  e.scenario = "a";
  e.frames = 1;
  e.rows = {MakeErrorRow(4, "proposed", {}, testing::MeasuredAndCompensated(0, 0, 0, 1), 10, 0)};
  e.overlay_png = {1, 2, 3};
  WriteEvaluation(dir, e);
  std::ifstream png(dir / "overlay.png", std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(png), {}), std::string("\x01\x02\x03"));
  std::ifstream report(dir / "report.md");
  EXPECT_THAT(std::string(std::istreambuf_iterator<char>(report), {}),
              HasSubstr("![overlay.png](overlay.png)\n\nFrame 4"));
  e.overlay_png.clear();
  WriteEvaluation(dir, e);
  EXPECT_FALSE(fs::exists(dir / "overlay.png"));
}

TEST(Merge, TakesTheOverlayFromTheShardThatHoldsItsFrame) {
  const fs::path dir = TestDir();
  for (int i = 0; i < 2; ++i) {
    // Frame 1 (shard 1) has the fewest link 2 points.
    Evaluation shard = OneRowShard("a", i, i, "", i == 1 ? 5 : 50);
    shard.overlay_png = {static_cast<std::uint8_t>(10 + i)};
    WriteEvaluation(dir / std::to_string(i), shard);
  }
  const Evaluation merged = MergeShards({dir / "0", dir / "1"});
  EXPECT_EQ(merged.frames, 2);
  EXPECT_EQ(merged.overlay_png, std::vector<std::uint8_t>{11});
}

}  // namespace
}  // namespace cylpose::reports
