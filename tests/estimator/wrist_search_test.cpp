#include <cmath>

#include <gtest/gtest.h>

#include "core/units.h"
#include "tests/support/model_fit_frames.h"

namespace cylpose::estimator::model_fit {
namespace {

// The grid over q4 (24 steps of 15 deg) and q5 (12 of 30 deg): with q1-q3 true and the wrist
// unknown, one of its best starts lies within a cell of the true wrist, and the choice among them
// fits q4 and q5 to within a degree (a fit on the wrist's points alone; the whole fit refines it).
TEST(WristSearch, FindsTheWristFromTheArmAlone) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd truth = cylpose::testing::ModelFitPosture();
  Workspace w;
  g.Collect(cylpose::testing::NoiseFreeFrame(truth), &w);
  Eigen::VectorXd arm = truth;
  arm[3] = arm[4] = 0;
  g.NearWrist(w.points, arm, &w.near);
  ASSERT_GE(static_cast<int>(w.near.size()), g.options().min_informative_points);
  const std::vector<Eigen::VectorXd> starts = g.SearchWrist(w.near, arm, 3);
  ASSERT_FALSE(starts.empty());
  bool near_truth = false;
  for (const Eigen::VectorXd& s : starts) {
    near_truth = near_truth || (std::abs(RadToDeg(WrapRad(s[3] - truth[3]))) <= 15 &&
                                std::abs(RadToDeg(WrapRad(s[4] - truth[4]))) <= 30);
  }
  EXPECT_TRUE(near_truth);
  bool ambiguous = true;
  const Eigen::VectorXd chosen = g.ChooseWrist(starts, &w, &ambiguous);
  EXPECT_NEAR(RadToDeg(WrapRad(chosen[3] - truth[3])), 0, 1.0);
  EXPECT_NEAR(RadToDeg(WrapRad(chosen[4] - truth[4])), 0, 1.0);
  // The wrist's cost is lowest at the truth.
  EXPECT_LT(g.WristCost(w.near, truth), g.WristCost(w.near, arm));
}

TEST(WristSearch, WithoutPointsNearTheWristKeepsTheStart) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd q = cylpose::testing::ModelFitPosture();
  const std::vector<Eigen::VectorXd> starts = g.SearchWrist({}, q, 3);
  ASSERT_EQ(starts.size(), 1u);
  EXPECT_EQ(starts[0], q);
}

}  // namespace
}  // namespace cylpose::estimator::model_fit
