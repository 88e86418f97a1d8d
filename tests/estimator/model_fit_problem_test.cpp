#include <cmath>

#include <gtest/gtest.h>

#include "core/units.h"
#include "tests/support/model_fit_frames.h"

namespace cylpose::estimator::model_fit {
namespace {

// From a few degrees off on a noise-free frame the gates' fits converge onto the truth: the
// render's own errors (polygonal cylinders, 1 mm depth steps) move joints by hundredths of a
// degree, so 0.05 deg is several times what they cause. The covariance gives q1-q5 a finite
// sigma; q6 turns the wrist-3 cylinder about its own axis, which no point sees.
TEST(FitProblem, ConvergesFromAFewDegreesOffAndGivesEachDeterminedJointASigma) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd truth = cylpose::testing::ModelFitPosture();
  Workspace w;
  g.Collect(cylpose::testing::NoiseFreeFrame(truth), &w);
  Eigen::VectorXd start = truth;
  const double off_deg[6] = {2, -2, 2, 3, -3, 0};
  for (int j = 0; j < 6; ++j) start[j] += DegToRad(off_deg[j]);
  const FitResult fit = g.Fit(w.points, start, &w);
  for (int j = 0; j < 5; ++j) {
    EXPECT_NEAR(RadToDeg(fit.q_rad[j] - truth[j]), 0, 0.05) << "q" << j + 1;
    EXPECT_TRUE(std::isfinite(fit.sigma_rad[j])) << "q" << j + 1;
    EXPECT_LT(RadToDeg(fit.sigma_rad[j]), 1.0) << "q" << j + 1;
    EXPECT_GE(fit.informative[j], g.options().min_informative_points) << "q" << j + 1;
  }
  EXPECT_TRUE(std::isinf(fit.sigma_rad[5]));
}

// Joints left out of `allowed` stay where they started.
TEST(FitProblem, HoldsTheJointsItIsNotAllowedToMove) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd truth = cylpose::testing::ModelFitPosture();
  Workspace w;
  g.Collect(cylpose::testing::NoiseFreeFrame(truth), &w);
  Eigen::VectorXd start = truth;
  start[0] += DegToRad(3);
  start[3] += DegToRad(3);
  std::array<bool, kJoints> allowed{};
  allowed[3] = true;  // q4 only
  const FitResult fit = g.Fit(w.points, start, &w, &allowed);
  EXPECT_EQ(fit.q_rad[0], start[0]);
  for (int j = 1; j < 6; ++j) {
    if (j != 3) {
      EXPECT_EQ(fit.q_rad[j], start[j]) << "q" << j + 1;
    }
  }
  EXPECT_NE(fit.q_rad[3], start[3]);
}

}  // namespace
}  // namespace cylpose::estimator::model_fit
