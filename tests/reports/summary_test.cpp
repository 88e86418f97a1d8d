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

}  // namespace
}  // namespace cylpose::reports
