#include "reports/scoring.h"

#include <cmath>

#include <gtest/gtest.h>

namespace cylpose::reports {
namespace {

constexpr JointStatus M = JointStatus::kMeasured, C = JointStatus::kCompensated,
                      U = JointStatus::kUnmeasurable;

TEST(WrapDeg, MapsIntoTheHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapDeg(180), 180);
  EXPECT_DOUBLE_EQ(WrapDeg(-180), 180);
  EXPECT_DOUBLE_EQ(WrapDeg(190), -170);
  EXPECT_DOUBLE_EQ(WrapDeg(-190), 170);
  EXPECT_DOUBLE_EQ(WrapDeg(540), 180);
  EXPECT_DOUBLE_EQ(WrapDeg(-0.5), -0.5);
  EXPECT_DOUBLE_EQ(WrapDeg(719), -1);
}

// Errors by hand: truth - estimate = 1, -2, 3, and 179 - (-179) = 358 -> -2 (wrapped); the
// unmeasurable entry is counted, not scored.
TEST(ScoreJoint, MatchesHandComputedStatistics) {
  const ErrorStats s =
      ScoreJoint({10, 20, 30, 179, 0}, {9, 22, 27, -179, std::nan("")}, {M, M, C, M, U});
  EXPECT_EQ(s.measured, 3);
  EXPECT_EQ(s.compensated, 1);
  EXPECT_EQ(s.unmeasurable, 1);
  // e = {1, -2, 3, -2}: mean 0, |e| mean 2, sum of squares 18.
  EXPECT_DOUBLE_EQ(s.mean_deg, 0.0);
  EXPECT_DOUBLE_EQ(s.mae_deg, 2.0);
  EXPECT_DOUBLE_EQ(s.std_deg, std::sqrt(18.0 / 3));  // n - 1
  EXPECT_DOUBLE_EQ(s.rmse_deg, std::sqrt(18.0 / 4));
  EXPECT_DOUBLE_EQ(s.max_abs_deg, 3.0);
  // |e| sorted {1, 2, 2, 3}: rank 0.95 * 3 = 2.85 -> 2 + 0.85 * (3 - 2).
  EXPECT_DOUBLE_EQ(s.p95_abs_deg, 2.85);
}

TEST(ScoreJoint, EmptyAndSingleSamples) {
  const ErrorStats none = ScoreJoint({1, 2}, {std::nan(""), std::nan("")}, {U, U});
  EXPECT_EQ(none.scored(), 0);
  EXPECT_EQ(none.unmeasurable, 2);
  // A statistic over nothing is no number; the counts are still counts.
  for (double x : {none.mean_deg, none.mae_deg, none.std_deg, none.rmse_deg, none.max_abs_deg,
                   none.p95_abs_deg}) {
    EXPECT_TRUE(std::isnan(x));
  }
  EXPECT_EQ(none.over_5_deg, 0);
  const ErrorStats one = ScoreJoint({5}, {4}, {M});
  EXPECT_DOUBLE_EQ(one.mean_deg, 1);
  EXPECT_TRUE(std::isnan(one.std_deg));  // the sample deviation is undefined for n = 1
  EXPECT_DOUBLE_EQ(one.p95_abs_deg, 1);
  EXPECT_THROW(ScoreJoint({1}, {1, 2}, {M}), std::invalid_argument);
}

TEST(ReductionPct, IsRelativeToTheBaseline) {
  EXPECT_DOUBLE_EQ(ReductionPct(2.0, 1.5), 25.0);
  EXPECT_DOUBLE_EQ(ReductionPct(2.0, 3.0), -50.0);
  EXPECT_TRUE(std::isnan(ReductionPct(0.0, 1.0)));  // relative to nothing
  EXPECT_TRUE(std::isnan(ReductionPct(kNaN, 1.0)));
}

}  // namespace
}  // namespace cylpose::reports
