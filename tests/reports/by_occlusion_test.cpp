#include "reports/by_occlusion.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/support/estimates.h"

namespace cylpose::reports {
namespace {

// Rows whose link 3 fraction falls in known bins, with known errors: each bin scores exactly
// its rows, an empty bin has no number, and a link no row knows is absent.
TEST(ByOcclusion, EachBinScoresTheRowsOfItsFraction) {
  std::vector<ErrorRow> rows;
  auto add = [&](const std::string& method, double fraction, double error_deg, bool answered) {
    JointEstimate e = testing::MeasuredAndCompensated(10 + error_deg, -90, 0, 5);
    e.status[1] = JointStatus::kMeasured;  // q1 off by error_deg, q2 and q3 exact
    if (!answered) {
      for (int j = 0; j < 3; ++j) {
        e.status[j] = JointStatus::kUnmeasurable;
        e.q_deg[j] = kNaN;
      }
    }
    PerLinkFraction f = NoFractions();
    f[3] = fraction;
    rows.push_back(MakeErrorRow(static_cast<int>(rows.size()), method, {10, -90, 0}, e, 0, 0, f));
  };
  add("proposed", 0.05, 6, true);   // bin 0
  add("proposed", 0.15, 3, true);   // bin 1
  add("proposed", 0.19, 1, true);   // bin 1
  add("proposed", 0.15, 0, false);  // bin 1, unanswered
  add("proposed", 1.0, 0.5, true);  // the last bin holds 1
  add("original", 0.55, 2, true);
  const auto by = ByOcclusion(rows, 10);
  ASSERT_EQ(by.size(), 2u);
  const std::vector<LinkOcclusion>& p = by.at("proposed");
  ASSERT_EQ(p.size(), 1u);  // link 3 alone
  EXPECT_EQ(p[0].link, 3);
  ASSERT_EQ(p[0].bins.size(), 10u);
  const OcclusionBin& b1 = p[0].bins[1];
  EXPECT_DOUBLE_EQ(b1.lo, 0.1);
  EXPECT_DOUBLE_EQ(b1.hi, 0.2);
  EXPECT_EQ(b1.frames, 3);
  EXPECT_EQ(b1.joints[0].scored(), 2);
  EXPECT_EQ(b1.joints[0].unmeasurable, 1);
  EXPECT_DOUBLE_EQ(b1.joints[0].mae_deg, 2.0);  // (3 + 1) / 2
  EXPECT_EQ(b1.all.scored(), 6);
  EXPECT_DOUBLE_EQ(b1.all.mae_deg, 4.0 / 6);
  EXPECT_EQ(p[0].bins[0].joints[0].over_5_deg, 1);
  EXPECT_EQ(p[0].bins[9].frames, 1);
  EXPECT_DOUBLE_EQ(p[0].bins[9].joints[0].mae_deg, 0.5);
  EXPECT_EQ(p[0].bins[4].frames, 0);
  EXPECT_TRUE(std::isnan(p[0].bins[4].all.mae_deg));
  EXPECT_EQ(p[0].bins[4].joints.size(), 3u);
  EXPECT_EQ(by.at("original")[0].bins[5].frames, 1);
  EXPECT_TRUE(ByOcclusion({MakeErrorRow(0, "x", {1, 2, 3}, JointEstimate{}, 0, 0)}).empty());
}

}  // namespace
}  // namespace cylpose::reports
