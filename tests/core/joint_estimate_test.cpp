#include "core/joint_estimate.h"

#include <cmath>

#include <gtest/gtest.h>

namespace cylpose {
namespace {

TEST(JointStatus, SpellsTheCsvContractAndParsesBack) {
  EXPECT_STREQ(ToString(JointStatus::kMeasured), "measured");
  EXPECT_STREQ(ToString(JointStatus::kCompensated), "compensated");
  EXPECT_STREQ(ToString(JointStatus::kUnmeasurable), "unmeasurable");
  for (JointStatus s :
       {JointStatus::kMeasured, JointStatus::kCompensated, JointStatus::kUnmeasurable}) {
    JointStatus parsed =
        s == JointStatus::kMeasured ? JointStatus::kUnmeasurable : JointStatus::kMeasured;
    EXPECT_TRUE(ParseJointStatus(ToString(s), &parsed));
    EXPECT_EQ(parsed, s);
  }
  JointStatus untouched = JointStatus::kCompensated;
  EXPECT_FALSE(ParseJointStatus("Measured", &untouched));
  EXPECT_FALSE(ParseJointStatus("", &untouched));
  EXPECT_EQ(untouched, JointStatus::kCompensated);
}

// An estimator that has not determined a joint says so: a default estimate is all unmeasurable,
// with no number to mistake for an angle.
TEST(JointEstimate, StartsUnmeasurableWithNoValues) {
  const JointEstimate e;
  for (int j = 0; j < kMaxJoints; ++j) {
    EXPECT_EQ(e.status[j], JointStatus::kUnmeasurable);
    EXPECT_TRUE(std::isnan(e.q_deg[j]));
    EXPECT_TRUE(std::isnan(e.sigma_deg[j]));
  }
  for (PaperLink link : kPaintedLinks) EXPECT_FALSE(e.cylinders[link].valid);
}

TEST(PerPaperLink, IsIndexedByTheLinkNumber) {
  PerPaperLink<int> counts;
  counts[PaperLink::kForearm] = 5;
  EXPECT_EQ(counts.by_number[5], 5);
  EXPECT_EQ(Number(kPaintedLinks[0]), 2);
  EXPECT_EQ(Number(kPaintedLinks[1]), 3);
  EXPECT_EQ(Number(kPaintedLinks[2]), 5);
  for (int i = 0; i < kNumPaperLinks; ++i) EXPECT_EQ(Number(kAllPaperLinks[i]), i + 1);
}

}  // namespace
}  // namespace cylpose
