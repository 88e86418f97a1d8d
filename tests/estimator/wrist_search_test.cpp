#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "core/units.h"
#include "estimator/internal/pcl_stages.h"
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
  g.NearWrist(arm, &w);
  ASSERT_GE(static_cast<int>(w.near.size()), g.options().min_informative_points);
  const std::vector<Eigen::VectorXd> starts = g.SearchWrist(w.near, arm, 1);
  ASSERT_FALSE(starts.empty());
  bool near_truth = false;
  for (const Eigen::VectorXd& s : starts) {
    near_truth = near_truth || (std::abs(RadToDeg(WrapRad(s[3] - truth[3]))) <= 15 &&
                                std::abs(RadToDeg(WrapRad(s[4] - truth[4]))) <= 30);
  }
  EXPECT_TRUE(near_truth);
  std::array<bool, 2> ambiguous{true, true};
  const Eigen::VectorXd chosen = g.ChooseWrist(starts, &w, &ambiguous);
  EXPECT_NEAR(RadToDeg(WrapRad(chosen[3] - truth[3])), 0, 1.0);
  EXPECT_NEAR(RadToDeg(WrapRad(chosen[4] - truth[4])), 0, 1.0);
  // The wrist's cost is lowest at the truth.
  EXPECT_LT(g.WristCost(w.near, truth), g.WristCost(w.near, arm));
}

// The wrist's points come at full density, not as the share of Collect's unpainted quota that
// the grey housings leave them: with a quota of 200 unpainted points the whole frame keeps a few
// dozen of the wrist's, NearWrist the wrist's every point up to that quota of its own; the
// whole fit's points (WithWrist) are the collected ones with those on the wrist replaced, so
// none is lost or counted twice.
TEST(WristSearch, TakesTheWristsPointsAtFullDensity) {
  ModelFitOptions options;
  options.max_unpainted_points = 200;
  const FitGeometry g(cylpose::testing::Ur5(), options);
  const Eigen::VectorXd truth = cylpose::testing::ModelFitPosture();
  Workspace w;
  g.Collect(cylpose::testing::NoiseFreeFrame(truth), &w);
  std::vector<Eigen::Vector3d> axis, origin;
  g.model().JointAxes(g.model().LinkPoses(truth), &axis, &origin);
  auto near = [&](const FitPoint& p) {
    return p.paint == kUnpainted && (p.p_B - origin[4]).norm() < g.wrist_radius_m();
  };
  auto count = [&](const std::vector<FitPoint>& points, size_t end) {
    return static_cast<size_t>(std::count_if(points.begin(), points.begin() + end, near));
  };
  const size_t moving = w.points.size() - w.num_anchors;
  std::vector<FitPoint> unpainted;
  for (size_t i = 0; i < w.unpainted.size(); ++i) unpainted.push_back(w.Unpainted(i));
  const size_t thinned = count(w.points, moving), seen = count(unpainted, unpainted.size());
  g.NearWrist(truth, &w);
  const size_t stride = ThinningStride(seen, options.max_unpainted_points);
  EXPECT_EQ(w.near.size(), (seen + stride - 1) / stride);  // (none on a static visual here)
  EXPECT_GT(w.near.size(), 2 * thinned) << seen << " seen";
  // Noise-free, every point around the wrist lies on its surfaces at the true posture, so the
  // whole fit's set swaps all the thinned ones for all of these.
  g.WithWrist(truth, &w, &w.with_wrist);
  EXPECT_EQ(count(w.with_wrist, w.with_wrist.size()), w.near.size());
  EXPECT_EQ(w.with_wrist.size(), w.points.size() - thinned + w.near.size());
}

TEST(WristSearch, WithoutPointsNearTheWristKeepsTheStart) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd q = cylpose::testing::ModelFitPosture();
  const std::vector<Eigen::VectorXd> starts = g.SearchWrist({}, q, 1);
  ASSERT_EQ(starts.size(), 1u);
  EXPECT_EQ(starts[0], q);
}

}  // namespace
}  // namespace cylpose::estimator::model_fit
