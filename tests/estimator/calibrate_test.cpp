#include "estimator/calibrate.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/units.h"
#include "simulator/rig.h"
#include "simulator/simulator.h"
#include "tests/support/ur5.h"

namespace cylpose::estimator {
namespace {

using testing::Ur5;

// Eight postures spread over the paper's ranges, the wrist turned too.
std::vector<Eigen::VectorXd> Postures() {
  std::vector<Eigen::VectorXd> q;
  for (int k = 0; k < 8; ++k) {
    Eigen::VectorXd v(6);
    v << DegToRad(-80 + 22 * k), DegToRad(-160 + 19 * k), DegToRad(70 - 18 * k),
        DegToRad(-150 + 40 * k), DegToRad(-60 + 15 * k), 0;
    q.push_back(v);
  }
  return q;
}

struct Rendered {
  std::vector<Observation> frames;
  simulator::Rig truth;
};

Rendered Render(const simulator::Rig& rig, double rotation_deg, double translation_m) {
  simulator::SimulatorOptions options;
  options.seed = 77;
  options.threads = 2;
  options.calibration_error = {rotation_deg, translation_m};
  simulator::Simulator sim(Ur5(), rig, options);
  Rendered out;
  const std::vector<Eigen::VectorXd> q = Postures();
  for (size_t f = 0; f < q.size(); ++f) {
    out.frames.push_back(sim.Render(static_cast<int>(f), q[f]).observation);
  }
  out.truth = sim.true_rig();
  return out;
}

double AngleDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return RadToDeg(Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle());
}

// Both cameras of the paper rig, really 1 deg / 10 mm (sigma) from their calibration, come back
// to the rig that rendered within the goal (0.05 deg, 1 mm; on 20 frames of
// scenarios/calibrate.yaml the errors were 0.006-0.02 deg and 0.15-0.5 mm, these 8 leave room).
// The start was far off (so the test would fail if the fit did nothing).
TEST(CalibrateCameras, RecoversTheRigThatRenderedFromItsNominalPose) {
  const Rendered r = Render(simulator::PaperRig(), 1.0, 0.01);
  const std::vector<CameraCalibration> cal = CalibrateCameras(Ur5(), r.frames, Postures());
  ASSERT_EQ(cal.size(), 2u);
  for (size_t c = 0; c < cal.size(); ++c) {
    const Eigen::Isometry3d& truth = r.truth.cameras[c].X_BC;
    EXPECT_EQ(cal[c].camera, r.truth.cameras[c].name);
    EXPECT_EQ(cal[c].frames, 8);
    EXPECT_GT(AngleDeg(cal[c].X_BC_start, truth) +
                  1e3 * (cal[c].X_BC_start.translation() - truth.translation()).norm(),
              1.0);
    EXPECT_LT(AngleDeg(cal[c].X_BC, truth), 0.05) << cal[c].camera;
    EXPECT_LT(1e3 * (cal[c].X_BC.translation() - truth.translation()).norm(), 1.0) << cal[c].camera;
    // The residual is the sensor's noise (Kinect v2 at 1.3-3 m: 1-4 mm), not the start's error.
    EXPECT_LT(cal[c].residual_rms_mm, 5.0);
    EXPECT_GT(cal[c].points, 10000);
    EXPECT_GT(cal[c].sigma_rotation_deg.minCoeff(), 0.0);
    EXPECT_LT(cal[c].sigma_rotation_deg.maxCoeff(), 0.05);
  }
}

// A camera that sees only the floor (turned to look straight down in front of itself) has no
// point on the robot: an InputError naming it, not a pose.
TEST(CalibrateCameras, ACameraThatSeesNoRobotIsAnErrorNamingIt) {
  simulator::Rig rig = simulator::PaperRig();
  const Eigen::Vector3d p = rig.cameras[1].X_BC.translation();
  rig.cameras[1].X_BC = simulator::LookAt(p, p + Eigen::Vector3d(0.3, 0.3, -1.0));
  const Rendered r = Render(rig, 0.0, 0.0);
  try {
    CalibrateCameras(Ur5(), r.frames, Postures());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "camera2");
    EXPECT_NE(e.problem().find("sees no robot"), std::string::npos) << e.what();
  }
}

TEST(CalibrateCameras, RefusesImpossibleOptions) {
  CalibrationOptions o;
  o.gates_m = {};
  EXPECT_THROW(o.Validate("x"), InputError);
  o = {};
  o.gates_m = {0.1, -1};
  EXPECT_THROW(o.Validate("x"), InputError);
  o = {};
  o.min_points = 2;
  EXPECT_THROW(o.Validate("x"), InputError);
}

}  // namespace
}  // namespace cylpose::estimator
