#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/units.h"
#include "tests/support/model_fit_frames.h"

namespace cylpose::estimator::model_fit {
namespace {

using ::testing::HasSubstr;

// At the truth of a noise-free frame q1-q5 are measured (q6 is not: no point sees it turn), with
// the fitted values and their sigmas.
TEST(Verdict, MeasuresTheJointsTheFitDetermines) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd truth = cylpose::testing::ModelFitPosture();
  Workspace w;
  g.Collect(cylpose::testing::NoiseFreeFrame(truth), &w);
  const FitResult fit = g.Fit(w.points, truth, &w);
  const Verdict v = g.Judge(w.points, fit, &w);
  EXPECT_FALSE(v.rejected);
  EXPECT_EQ(v.estimate.num_joints, 6);
  for (int j = 0; j < 5; ++j) {
    EXPECT_EQ(v.estimate.status[j], JointStatus::kMeasured) << "q" << j + 1;
    EXPECT_DOUBLE_EQ(v.estimate.q_deg[j], RadToDeg(fit.q_rad[j]));
    EXPECT_DOUBLE_EQ(v.estimate.sigma_deg[j], RadToDeg(fit.sigma_rad[j]));
  }
  EXPECT_EQ(v.estimate.status[5], JointStatus::kUnmeasurable);
  EXPECT_TRUE(std::isnan(v.estimate.q_deg[5]));
  EXPECT_THAT(v.estimate.note, HasSubstr("q6: "));
}

// A posture far from the truth, judged as it stands: most of a paint's points lie off their
// link, and the whole fit is rejected rather than any joint reported.
TEST(Verdict, RejectsAFitThatLeavesAPaintOffItsLink) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd truth = cylpose::testing::ModelFitPosture();
  Workspace w;
  g.Collect(cylpose::testing::NoiseFreeFrame(truth), &w);
  Eigen::VectorXd wrong = truth;
  wrong[1] += DegToRad(40);
  g.Pair(w.points, wrong, g.options().gates_m.back(), 1, &w);
  FitResult fit;
  fit.q_rad = wrong;
  fit.sigma_rad.fill(DegToRad(0.1));
  fit.informative.fill(1000);
  const Verdict v = g.Judge(w.points, fit, &w);
  EXPECT_TRUE(v.rejected);
  EXPECT_THAT(v.estimate.note, HasSubstr("the fit pairs"));
  for (int j = 0; j < 6; ++j) EXPECT_EQ(v.estimate.status[j], JointStatus::kUnmeasurable);
}

}  // namespace
}  // namespace cylpose::estimator::model_fit
