// model_fit's camera refinement (ModelFitOptions::refine_cameras) on a rig whose cameras are
// not where cameras.json says.
#include <gtest/gtest.h>

#include "core/units.h"
#include "estimator/model_fit.h"
#include "simulator/rig.h"
#include "simulator/simulator.h"
#include "tests/support/ur5.h"

namespace cylpose::estimator {
namespace {

using testing::Ur5;
using testing::WrappedErrorDeg;

std::vector<Eigen::VectorXd> Postures() {
  std::vector<Eigen::VectorXd> q;
  for (int k = 0; k < 6; ++k) {
    Eigen::VectorXd v(6);
    v << DegToRad(-70 + 27 * k), DegToRad(-150 + 22 * k), DegToRad(60 - 23 * k), DegToRad(-90), 0,
        0;
    q.push_back(v);
  }
  return q;
}

ModelFitOptions Options(bool refine) {
  ModelFitOptions o;
  o.start = EstimatorOptions::ForRobot(Method::kProposed, Implementation::kFast, Ur5());
  o.refine_cameras = refine;
  return o;
}

// Each camera really 1 deg / 10 mm (sigma) from its calibration. Without refinement the views
// disagree and model_fit refuses most frames (it says so); with it, q1-q3 are measured within the
// issue's goal: robustness_base.yaml's 100 frames at this level gave 95 % measured, MAE 0.047
// deg, the largest error 0.198 deg, so 0.3 deg per joint here leaves room, and 5 of 6 frames.
TEST(ModelFitCameras, MeasuresThroughAMiscalibratedRig) {
  simulator::SimulatorOptions so;
  so.seed = 91;
  so.threads = 2;
  so.calibration_error = {1.0, 0.01};
  simulator::Simulator sim(Ur5(), simulator::PaperRig(), so);
  const ModelFit plain(Ur5(), Options(false)), refined(Ur5(), Options(true));
  int measured_plain = 0, measured = 0;
  for (size_t f = 0; f < Postures().size(); ++f) {
    const Eigen::VectorXd q = Postures()[f];
    const Observation o = sim.Render(static_cast<int>(f), q).observation;
    const JointEstimate a = plain.Estimate(o), b = refined.Estimate(o);
    EXPECT_TRUE(std::isnan(a.camera_chi2));
    bool all = true;
    for (int j = 0; j < 3; ++j) {
      measured_plain += a.status[j] == JointStatus::kMeasured;
      if (b.status[j] != JointStatus::kMeasured) {
        all = false;
        continue;
      }
      EXPECT_LT(std::abs(WrappedErrorDeg(RadToDeg(q[j]), b.q_deg[j])), 0.3)
          << "frame " << f << " q" << j + 1;
    }
    measured += all;
    if (all) {  // it corrected the cameras, by about the injected error
      EXPECT_GT(b.camera_rotation_deg, 0.2) << "frame " << f;
      EXPECT_LT(b.camera_rotation_deg, 4.0) << "frame " << f;
      EXPECT_GT(b.camera_chi2, 100) << "frame " << f;
    }
  }
  // Without: mostly refused (robustness_base: none of 300 joints at this level; here one frame
  // of six passed its checks).
  EXPECT_LE(measured_plain, 6);
  EXPECT_GE(measured, 5);
}

}  // namespace
}  // namespace cylpose::estimator
