#include "reports/csv.h"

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

// A six-joint estimate (model_fit's shape): q4 measured, q5 and q6 not, sigmas where measured.
JointEstimate SixJoints() {
  JointEstimate e = testing::MeasuredAndCompensated(10.5, -90.25, 20.125, 7);
  e.num_joints = kMaxJoints;
  e.status[2] = JointStatus::kMeasured;
  e.q_deg[3] = -89.5;
  e.status[3] = JointStatus::kMeasured;
  e.sigma_deg = {0.01, 0.02, 0.03, 0.4, kNaN, kNaN};
  e.q_deg[4] = e.q_deg[5] = kNaN;
  return e;
}

TEST(ErrorsCsv, RowsReadBackAreTheRowsWritten) {
  JointEstimate unmeasurable = testing::MeasuredAndCompensated(1, 2, 3, 4);
  unmeasurable.status[1] = JointStatus::kUnmeasurable;
  unmeasurable.q_deg[1] = std::nan("");
  const std::vector<ErrorRow> rows = {
      MakeErrorRow(0, "original", {1.0 / 3, -90, 2.0 / 7},
                   testing::MeasuredAndCompensated(0.1234567891, -90, 0, 12.34567), 812, 1),
      MakeErrorRow(7, "proposed", {-179.9999996, 0, 0}, unmeasurable, 0, 0),
      MakeErrorRow(8, "model_fit", {10, -90, 20, -90, 30, 40}, SixJoints(), 300, 0,
                   {kNaN, 0.5, 1.0 / 3, 0, 1, kNaN, 0.25, 0.75, 0.125})};
  // Rounded as written: 1e-6 degrees, 1e-3 ms.
  EXPECT_DOUBLE_EQ(rows[0].truth_deg[0], 0.333333);
  EXPECT_DOUBLE_EQ(rows[0].estimate.q_deg[0], 0.123457);
  EXPECT_DOUBLE_EQ(rows[0].estimate.times.total_ms, 12.346);
  EXPECT_TRUE(std::isnan(rows[1].estimate.q_deg[1]));
  EXPECT_DOUBLE_EQ(rows[2].visible_fraction[2], 0.333333);
  EXPECT_THAT(
      ErrorsCsvRow(rows[2]),
      ::testing::EndsWith(",0.500000,0.333333,0.000000,1.000000,,0.250000,0.750000,0.125000"));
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
    for (int l = 1; l <= kNumPaperLinks; ++l) {  // NaN read back as NaN (an empty field)
      EXPECT_EQ(std::isnan(back[i].visible_fraction[l]), std::isnan(rows[i].visible_fraction[l]));
      if (!std::isnan(rows[i].visible_fraction[l])) {
        EXPECT_EQ(back[i].visible_fraction[l], rows[i].visible_fraction[l]) << l;
      }
    }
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
  std::ofstream(path) << "frame,method,q1_true_deg,q2_true_deg,q3_true_deg,q1_est_deg,q2_est_deg,"
                         "q3_est_deg,q1_status,q2_status,q3_status,ms,link2_visible_points,"
                         "swept_joint,link3_visible_fraction\n"
                      << "0,original,1,2,3,1,2,3,measured,measured,measured,5,10,0,1.5\n";
  try {
    ReadErrors(path);
    ADD_FAILURE() << "accepted a visible fraction of 1.5";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("errors.csv:2: link3_visible_fraction: must be in [0, 1]"));
  }
}

}  // namespace
}  // namespace cylpose::reports
