#include "simulator/rig.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/units.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"

namespace cylpose::simulator {
namespace {
using ::testing::HasSubstr;

// The paper's Table 1 postures (DESIGN.md section 3): three 1-degree sweeps, 543 postures.
std::vector<Eigen::VectorXd> PaperPostures() {
  std::vector<Eigen::VectorXd> postures;
  auto add = [&](double q1, double q2, double q3) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
    q << DegToRad(q1), DegToRad(q2), DegToRad(q3), DegToRad(-90), 0, 0;
    postures.push_back(q);
  };
  for (int a = -90; a <= 90; ++a) add(a, -90, 0);
  for (int a = -180; a <= 0; ++a) add(0, a, 0);
  for (int a = -90; a <= 90; ++a) add(0, -90, a);
  return postures;
}

// Both cameras must see the whole arm at every paper posture: every end of every robot
// cylinder (the pedestal aside) inside the image, with a margin of 5 px, and within range.
TEST(PaperRig, BothCamerasSeeTheWholeArmOverThePaperPostures) {
  const robots::KinematicModel model(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  const Rig rig = PaperRig();
  ASSERT_EQ(rig.cameras.size(), 2u);
  const auto postures = PaperPostures();
  ASSERT_EQ(postures.size(), 543u);
  double nearest_m[2] = {1e9, 1e9};
  for (const Eigen::VectorXd& q : postures) {
    for (const robots::PosedVisual& p : model.PosedVisuals(q)) {
      if (p.visual().type != robots::ShapeType::kCylinder) continue;
      for (double end : {-0.5, 0.5}) {
        const Eigen::Vector3d p_B = p.X_BG * Eigen::Vector3d(0, 0, end * p.visual().length_m);
        for (int c = 0; c < 2; ++c) {
          const RigCamera& cam = rig.cameras[c];
          const Eigen::Vector3d p_C = cam.X_BC.inverse() * p_B;
          const Eigen::Vector2d uv = cam.sensor.intrinsics.Project(p_C);
          nearest_m[c] = std::min(nearest_m[c], p_C.norm());
          EXPECT_GT(p_C.z(), cam.sensor.min_range_m + 0.1) << cam.name << " " << p.visual().name;
          EXPECT_LT(p_C.z(), cam.sensor.max_range_m);
          EXPECT_GE(uv.x(), 5) << cam.name << " " << p.visual().name << " q " << q.transpose();
          EXPECT_LE(uv.x(), cam.sensor.intrinsics.width_px - 6)
              << cam.name << " " << p.visual().name;
          EXPECT_GE(uv.y(), 5) << cam.name << " " << p.visual().name;
          EXPECT_LE(uv.y(), cam.sensor.intrinsics.height_px - 6)
              << cam.name << " " << p.visual().name;
        }
      }
    }
  }
  std::printf("nearest arm axis point: camera1 %.3f m, camera2 %.3f m\n", nearest_m[0],
              nearest_m[1]);
}

TEST(PaperRig, CameraOneIsAlignedAsThePaperSays) {
  const Rig rig = PaperRig();
  const Eigen::Matrix3d R = rig.cameras[0].X_BC.linear();
  EXPECT_TRUE(R.col(0).isApprox(Eigen::Vector3d::UnitX()));   // x along joint 1's zero direction
  EXPECT_TRUE(R.col(1).isApprox(-Eigen::Vector3d::UnitZ()));  // image vertical along link 1
  EXPECT_NEAR(rig.cameras[0].X_BC.translation().z(), 1.333 - 0.7, 1e-12);
  EXPECT_NEAR(rig.cameras[1].X_BC.translation().z(), 1.273 - 0.7, 1e-12);
  const Eigen::Vector3d d_C1 =
      R.transpose() * (rig.cameras[1].X_BC.translation() - rig.cameras[0].X_BC.translation());
  EXPECT_NEAR(d_C1.x(), 1.22, 1e-12);
  // The paper's 1.24 m along z is not kept: see PaperRig() for why camera 2 stands across the arm.
  EXPECT_GT(d_C1.z(), 2.0);
}

TEST(Rig, BadCamerasAreNamed) {
  Rig rig = PaperRig();
  rig.cameras[1].name = "camera1";
  try {
    rig.Validate("rig.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "rig.yaml: cameras[1].name: duplicate camera name 'camera1'");
  }
  rig = PaperRig();
  rig.cameras[0].X_BC.matrix()(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(rig.Validate("r"), InputError);
  rig = PaperRig();
  rig.cameras[0].X_BC.matrix()(0, 1) += 0.1;  // shear: not a rotation
  try {
    rig.Validate("r");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("r: cameras[0].X_BC: is not a rigid transform"));
  }
}

TEST(Rig, CalibrationErrorMovesTheTrueRigDeterministically) {
  const Rig nominal = PaperRig();
  const CalibrationError error{1.0, 0.01};
  const Rig a = PerturbRig(nominal, error, 5), b = PerturbRig(nominal, error, 5);
  const Rig c = PerturbRig(nominal, error, 6);
  for (size_t i = 0; i < nominal.cameras.size(); ++i) {
    EXPECT_EQ(a.cameras[i].X_BC.matrix(), b.cameras[i].X_BC.matrix());
    EXPECT_NE(a.cameras[i].X_BC.matrix(), c.cameras[i].X_BC.matrix());
    CheckRigidTransform(a.cameras[i].X_BC.matrix(), "perturbed", "X_BC");
  }
  EXPECT_EQ(PerturbRig(nominal, {}, 5).cameras[0].X_BC.matrix(), nominal.cameras[0].X_BC.matrix());
}

// rig.h's distribution, checked on its moments over many seeds: the rotation angle is
// N(0, rotation_deg^2) about the camera's own centre (it leaves the translation alone), each
// translation component N(0, translation_m^2), and each part is zero when its sigma is. A
// perturbation in radians read as degrees (57x), a missing rotation, or a rotation about the
// base origin (which moves the camera centre) fails here.
TEST(Rig, CalibrationErrorHasTheStatedSpreadInRotationAndTranslation) {
  const Rig nominal = PaperRig();
  constexpr int kSeeds = 500;
  double angle_sq = 0, shift_sq = 0;
  int n = 0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    const Rig rotated = PerturbRig(nominal, {2.0, 0.0}, seed);
    const Rig shifted = PerturbRig(nominal, {0.0, 0.01}, seed);
    for (size_t i = 0; i < nominal.cameras.size(); ++i) {
      const Eigen::Isometry3d& X0 = nominal.cameras[i].X_BC;
      EXPECT_NEAR((rotated.cameras[i].X_BC.translation() - X0.translation()).norm(), 0, 1e-12);
      EXPECT_NEAR((shifted.cameras[i].X_BC.linear() - X0.linear()).norm(), 0, 1e-12);
      const double angle =
          Eigen::AngleAxisd(rotated.cameras[i].X_BC.linear() * X0.linear().transpose()).angle();
      angle_sq += RadToDeg(angle) * RadToDeg(angle);
      shift_sq += (shifted.cameras[i].X_BC.translation() - X0.translation()).squaredNorm();
      ++n;
    }
  }
  // The sample variance of n normal draws has a relative standard error of sqrt(2 / n) (4.5 %
  // for 1,000 angles, 2.6 % for 3,000 translation components): 4 standard errors of room.
  const double angle_var = angle_sq / n, shift_var = shift_sq / (3.0 * n);
  std::printf("rotation sigma %.4f deg (2), translation sigma %.5f m (0.01)\n",
              std::sqrt(angle_var), std::sqrt(shift_var));
  EXPECT_NEAR(angle_var, 4.0, 4.0 * 4 * std::sqrt(2.0 / n));
  EXPECT_NEAR(shift_var, 1e-4, 1e-4 * 4 * std::sqrt(2.0 / (3.0 * n)));
}

}  // namespace
}  // namespace cylpose::simulator
