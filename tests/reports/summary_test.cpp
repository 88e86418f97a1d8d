#include "reports/summary.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/support/estimates.h"
#include "tests/support/summaries.h"

namespace cylpose::reports {
namespace {

TEST(Summarize, PoolsJointsAndTimesTheEstimator) {
  MethodResults r;
  r.Add({0, -90, 0}, testing::PaperEstimate(1, -90, 0, 10));
  r.Add({10, -80, 5}, testing::PaperEstimate(8, -81, 5, 30));
  r.Add({20, -70, 10}, testing::PaperEstimate(0, -70, 11, 20,
                                              {JointStatus::kUnmeasurable, JointStatus::kMeasured,
                                               JointStatus::kMeasured}));
  const MethodSummary s = Summarize(r);
  EXPECT_EQ(s.joints[0].scored(), 2);
  EXPECT_EQ(s.joints[0].unmeasurable, 1);
  EXPECT_DOUBLE_EQ(s.joints[0].mae_deg, 1.5);  // |0 - 1|, |10 - 8|
  EXPECT_EQ(s.all.scored(), 8);
  // Pooled errors: q1 {-1, 2}, q2 {0, 1, 0}, q3 {0, 0, -1}: |e| sums to 5 over 8.
  EXPECT_DOUBLE_EQ(s.all.mae_deg, 5.0 / 8);
  EXPECT_DOUBLE_EQ(s.ms_per_frame_median, 20);
  EXPECT_DOUBLE_EQ(s.frames_per_second, 1000.0 * 3 / 60);
  EXPECT_EQ(s.frames, 3);
}

TEST(Summarize, OverNoFrameHasNoSpeed) {
  const MethodSummary s = Summarize(MethodResults{});
  EXPECT_EQ(s.frames, 0);
  EXPECT_TRUE(std::isnan(s.frames_per_second));
  EXPECT_TRUE(std::isnan(s.ms_per_frame_median));
  EXPECT_TRUE(std::isnan(s.all.mae_deg));
}

TEST(Summarize, CountsTheCameraCorrectionsOfTheFramesMeasuredThroughThem) {
  MethodResults r;
  auto with = [](double deg, double mm, bool measured) {
    JointEstimate e = testing::PaperEstimate(0, -90, 0, 10);
    if (!measured) e.status.fill(JointStatus::kUnmeasurable);
    e.camera_rotation_deg = deg;
    e.camera_translation_mm = mm;
    return e;
  };
  r.Add({0, -90, 0}, testing::PaperEstimate(0, -90, 0, 10));  // no refinement: NaN
  r.Add({0, -90, 0}, with(0, 0, true));                       // judged calibrated
  r.Add({0, -90, 0}, with(1.0, 10, true));
  r.Add({0, -90, 0}, with(3.0, 20, true));
  r.Add({0, -90, 0}, with(20.0, 300, false));  // refused: not among the corrections
  const CorrectionSummary c = Summarize(r).cameras;
  EXPECT_EQ(c.frames, 4);
  EXPECT_EQ(c.refused, 1);
  EXPECT_EQ(c.corrected, 2);
  EXPECT_DOUBLE_EQ(c.rotation_deg_median, 2.0);
  EXPECT_DOUBLE_EQ(c.rotation_deg_max, 3.0);
  EXPECT_DOUBLE_EQ(c.translation_mm_median, 15.0);
  EXPECT_DOUBLE_EQ(c.translation_mm_max, 20.0);
  // Without refinement there is nothing to summarise, and no number.
  const CorrectionSummary none = Summarize(MethodResults{}).cameras;
  EXPECT_EQ(none.frames, 0);
  EXPECT_TRUE(std::isnan(none.rotation_deg_median));
}

}  // namespace
}  // namespace cylpose::reports
