#include "reports/evaluation.h"

#include <cmath>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "reports/plots.h"
#include "tests/support/temp_dir.h"

namespace cylpose::reports {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TestDir;

JointEstimate Estimate(double q1, double q2, double q3, double ms) {
  JointEstimate e;
  // Element by element: a braced list of three would set q4-q6 to 0 and "measured".
  e.q_deg[0] = q1;
  e.q_deg[1] = q2;
  e.q_deg[2] = q3;
  e.status[0] = JointStatus::kMeasured;
  e.status[1] = JointStatus::kCompensated;
  e.status[2] = JointStatus::kMeasured;
  e.times.total_ms = ms;
  return e;
}

// A six-joint estimate (model_fit's shape): q4 measured, q5 and q6 not, sigmas where measured.
JointEstimate SixJoints() {
  JointEstimate e = Estimate(10.5, -90.25, 20.125, 7);
  e.num_joints = kMaxJoints;
  e.status[2] = JointStatus::kMeasured;
  e.q_deg[3] = -89.5;
  e.status[3] = JointStatus::kMeasured;
  e.sigma_deg = {0.01, 0.02, 0.03, 0.4, kNaN, kNaN};
  e.q_deg[4] = e.q_deg[5] = kNaN;
  return e;
}

TEST(ErrorsCsv, RowsReadBackAreTheRowsWritten) {
  JointEstimate unmeasurable = Estimate(1, 2, 3, 4);
  unmeasurable.status[1] = JointStatus::kUnmeasurable;
  unmeasurable.q_deg[1] = std::nan("");
  const std::vector<ErrorRow> rows = {
      MakeErrorRow(0, "original", {1.0 / 3, -90, 2.0 / 7}, Estimate(0.1234567891, -90, 0, 12.34567),
                   812, 1),
      MakeErrorRow(7, "proposed", {-179.9999996, 0, 0}, unmeasurable, 0, 0),
      MakeErrorRow(8, "model_fit", {10, -90, 20, -90, 30, 40}, SixJoints(), 300, 0)};
  // Rounded as written: 1e-6 degrees, 1e-3 ms.
  EXPECT_DOUBLE_EQ(rows[0].truth_deg[0], 0.333333);
  EXPECT_DOUBLE_EQ(rows[0].estimate.q_deg[0], 0.123457);
  EXPECT_DOUBLE_EQ(rows[0].estimate.times.total_ms, 12.346);
  EXPECT_TRUE(std::isnan(rows[1].estimate.q_deg[1]));
  const fs::path path = TestDir() / "errors.csv";
  std::ofstream(path) << ErrorsCsvHeader() << "\n"
                      << ErrorsCsvRow(rows[0]) << "\n"
                      << ErrorsCsvRow(rows[1]) << "\n"
                      << ErrorsCsvRow(rows[2]) << "\n";
  EXPECT_THAT(ErrorsCsvRow(rows[1]), HasSubstr(",1.000000,,3.000000,measured,unmeasurable,"));
  const std::vector<ErrorRow> back = ReadErrors(path);
  ASSERT_EQ(back.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].estimate.num_joints, rows[i].estimate.num_joints);
    EXPECT_EQ(back[i].frame, rows[i].frame);
    EXPECT_EQ(back[i].method, rows[i].method);
    EXPECT_EQ(back[i].link2_visible_points, rows[i].link2_visible_points);
    EXPECT_EQ(back[i].swept_joint, rows[i].swept_joint);
    EXPECT_EQ(back[i].estimate.status, rows[i].estimate.status);
    EXPECT_EQ(back[i].estimate.times.total_ms, rows[i].estimate.times.total_ms);
    for (int j = 0; j < kMaxJoints; ++j) {
      EXPECT_EQ(back[i].truth_deg[j], rows[i].truth_deg[j]);  // bit for bit
      if (rows[i].estimate.status[j] != JointStatus::kUnmeasurable) {
        EXPECT_EQ(back[i].estimate.q_deg[j], rows[i].estimate.q_deg[j]);
      }
      EXPECT_EQ(std::isnan(back[i].estimate.sigma_deg[j]),
                std::isnan(rows[i].estimate.sigma_deg[j]));
      if (!std::isnan(rows[i].estimate.sigma_deg[j])) {
        EXPECT_EQ(back[i].estimate.sigma_deg[j], rows[i].estimate.sigma_deg[j]);
      }
    }
  }
  // A bad field names file, line and column; the columns after swept_joint are optional.
  std::ofstream(path) << "frame,method,q1_true_deg,q2_true_deg,q3_true_deg,q1_est_deg,q2_est_deg,"
                         "q3_est_deg,q1_status,q2_status,q3_status,ms,link2_visible_points,"
                         "swept_joint\n"
                      << "0,original,1,2,3,1,2,3,measured,measured,measured,5,10,9\n";
  try {
    ReadErrors(path);
    ADD_FAILURE() << "accepted swept_joint 9";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("errors.csv:2: swept_joint: must be 0 to 6"));
  }
}

TEST(Shard, ParsesIOverNAndRejectsTheRest) {
  const Shard s = ParseShard("2/5", "--shard");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  EXPECT_TRUE(s.Contains(7));
  EXPECT_FALSE(s.Contains(8));
  for (const char* bad : {"5/5", "-1/3", "1/0", "1", "1/2x", "a/b", ""}) {
    EXPECT_THROW(ParseShard(bad, "--shard"), InputError) << bad;
  }
}

TEST(Overlay, ShowsTheFrameWithFewestLinkTwoPointsEarliestFirst) {
  const JointEstimate e = Estimate(0, 0, 0, 1);
  EXPECT_EQ(OverlayFrame({}), -1);
  EXPECT_EQ(OverlayFrame({MakeErrorRow(3, "a", {}, e, 40, 0), MakeErrorRow(1, "a", {}, e, 12, 0),
                          MakeErrorRow(5, "a", {}, e, 12, 0), MakeErrorRow(0, "a", {}, e, 90, 0)}),
            1);
}

TEST(Plots, TheScriptDrawsEveryPlotAndCountsWhatFallsOutside) {
  std::vector<ErrorRow> rows;
  // q1 swept over 10 frames with errors of 0.1; one gross failure of 90 degrees at frame 9.
  for (int f = 0; f < 10; ++f) {
    rows.push_back(MakeErrorRow(f, "proposed", {f * 10.0, -90, 0},
                                Estimate(f * 10.0 - 0.1, -90.1, 0.1, 5), 100 * f, 1));
  }
  rows.back().estimate.q_deg[0] = 0;  // truth 90
  std::vector<Plot> plots;
  const std::string script = PlotScript("/out", rows, &plots);
  ASSERT_EQ(plots.size(), 5u);
  for (const Plot& p : plots) EXPECT_THAT(script, HasSubstr("'/out/" + p.file + ".tmp'"));
  // 1.5 x the 99th percentile of |e| (0.1 for 29 of 30 estimates): the 90 is left out, counted.
  EXPECT_THAT(plots[0].caption, HasSubstr("(frames of its sweep); 1 points beyond +-0.2 deg"));
  EXPECT_THAT(plots[3].caption, HasSubstr("1 estimates beyond +-0.2 deg"));
  EXPECT_THAT(script, HasSubstr("set arrow 1 from 500"));
}

TEST(Merge, RefusesShardsOfAnotherScenarioOrFramesOutsideTheShard) {
  const fs::path dir = TestDir();
  const JointEstimate e = Estimate(0, 0, 0, 1);
  for (int i = 0; i < 2; ++i) {
    Evaluation shard;
    shard.scenario = i == 0 ? "a" : "b";
    shard.shard = {i, 2};
    shard.rows = {MakeErrorRow(i, "proposed", {}, e, 10, 0)};
    shard.frames = 1;
    WriteEvaluation(dir / std::to_string(i), shard);
  }
  try {
    MergeShards({dir / "0", dir / "1"}, dir / "out");
    ADD_FAILURE() << "merged two scenarios";
  } catch (const InputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("1/summary.json: scenario: 'b', but"));
  }
  Evaluation wrong;
  wrong.scenario = "a";
  wrong.shard = {1, 2};
  wrong.rows = {MakeErrorRow(2, "proposed", {}, e, 10, 0)};  // frame 2 is shard 0's
  wrong.frames = 1;
  WriteEvaluation(dir / "1", wrong);
  try {
    MergeShards({dir / "0", dir / "1"}, dir / "out");
    ADD_FAILURE() << "merged a frame of another shard";
  } catch (const InputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("frame 2 is not in shard 1/2"));
  }
}

}  // namespace
}  // namespace cylpose::reports
