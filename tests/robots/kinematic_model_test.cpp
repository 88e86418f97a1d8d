// The shipped UR5 URDF against UR's published DH table, and its paper-link geometry.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/units.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"

namespace cylpose::robots {
namespace {

// Standard DH parameters (CB3) as Universal Robots publish them; alpha is the same for all.
struct DhTable {
  const char* robot;  // robots/<robot>/<robot>.urdf
  double d[6];
  double a[6];
};
void PrintTo(const DhTable& table, std::ostream* os) { *os << table.robot; }
constexpr DhTable kUr5{
    "ur5", {0.089159, 0, 0, 0.10915, 0.09465, 0.0823}, {0, -0.425, -0.39225, 0, 0, 0}};
constexpr DhTable kTables[] = {
    kUr5,
    {"ur5_detailed", {0.089159, 0, 0, 0.10915, 0.09465, 0.0823}, {0, -0.425, -0.39225, 0, 0, 0}},
    {"ur10", {0.1273, 0, 0, 0.163941, 0.1157, 0.0922}, {0, -0.612, -0.5723, 0, 0, 0}},
    {"ur3", {0.1519, 0, 0, 0.11235, 0.08535, 0.0819}, {0, -0.24365, -0.21325, 0, 0, 0}},
};
constexpr double kAlpha[6] = {kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0};

// An independent DH implementation: T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i), written out as the
// textbook 4x4 rather than composed from Eigen's rotation types.
Eigen::Matrix4d DhTransform(const DhTable& table, int i, double q) {
  const double cq = std::cos(q), sq = std::sin(q);
  const double ca = std::cos(kAlpha[i]), sa = std::sin(kAlpha[i]);
  Eigen::Matrix4d T;
  T << cq, -sq * ca, sq * sa, table.a[i] * cq,  //
      sq, cq * ca, -cq * sa, table.a[i] * sq,   //
      0, sa, ca, table.d[i],                    //
      0, 0, 0, 1;
  return T;
}

Eigen::Matrix4d RotZ(double q) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<2, 2>() << std::cos(q), -std::sin(q), std::sin(q), std::cos(q);
  return T;
}

double RotationAngleBetween(const Eigen::Matrix3d& R1, const Eigen::Matrix3d& R2) {
  // AngleAxis goes through a quaternion and atan2, which keeps precision near zero (acos would
  // not: acos(1 - 1e-16) is already 1.5e-8).
  return Eigen::AngleAxisd(R1.transpose() * R2).angle();
}

class Ur5Test : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new KinematicModel(ParseUrdfFile(ShippedUrdfPath("ur5")));
  }
  static void TearDownTestSuite() { delete model_; }
  static const KinematicModel& model() { return *model_; }

  static Eigen::Isometry3d LinkPose(const std::vector<Eigen::Isometry3d>& X_BL,
                                    const std::string& name) {
    return X_BL[model().LinkIndex(name)];
  }

 private:
  static KinematicModel* model_;
};
KinematicModel* Ur5Test::model_ = nullptr;

TEST_F(Ur5Test, HasSixRevoluteJointsInChainOrder) {
  const std::vector<std::string> expected = {"shoulder_pan_joint", "shoulder_lift_joint",
                                             "elbow_joint",        "wrist_1_joint",
                                             "wrist_2_joint",      "wrist_3_joint"};
  EXPECT_EQ(model().joint_names(), expected);
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(model().lower_limits_rad()[i], -2 * kPi);
    EXPECT_DOUBLE_EQ(model().upper_limits_rad()[i], 2 * kPi);
  }
}

// Posing again only the links one joint moves gives LinkPoses' poses bit for bit (the wrist
// search relies on it), for each joint in turn; and the links that joint does not move keep
// their old poses, which a pose left from another q would expose.
TEST_F(Ur5Test, UpdatedLinkPosesAreLinkPosesBitForBit) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  Eigen::VectorXd q(6);
  for (int i = 0; i < 6; ++i) q[i] = angle(rng);
  std::vector<Eigen::Isometry3d> X_BL = model().LinkPoses(q);
  for (int step = 0; step < 60; ++step) {
    const int joint = step % 6;
    q[joint] = angle(rng);
    model().UpdateLinkPoses(q, joint, &X_BL);
    const std::vector<Eigen::Isometry3d> expected = model().LinkPoses(q);
    ASSERT_EQ(X_BL.size(), expected.size());
    for (size_t l = 0; l < X_BL.size(); ++l) {
      ASSERT_TRUE(X_BL[l].matrix() == expected[l].matrix()) << "link " << l << " step " << step;
    }
  }
}

// Every shipped UR, cylinders or meshes, against its own table.
class DhTest : public ::testing::TestWithParam<DhTable> {};

TEST_P(DhTest, ForwardKinematicsEqualsDhTableAtRandomConfigurations) {
  const DhTable& table = GetParam();
  UrdfOptions options;
  options.load_meshes = false;
  const KinematicModel model(ParseUrdfFile(ShippedUrdfPath(table.robot), options));
  ASSERT_EQ(model.num_joints(), 6);
  // The link moved by joint k+1 (k = 0..5) is DH frame k rotated by q_{k+1}; the flange is DH
  // frame 6.
  const char* kLinkOfJoint[6] = {"shoulder_link", "upper_arm_link", "forearm_link",
                                 "wrist_1_link",  "wrist_2_link",   "wrist_3_link"};
  std::mt19937_64 rng(20261214);
  double worst_position_m = 0, worst_rotation_rad = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    Eigen::VectorXd q(6);
    for (int i = 0; i < 6; ++i) {
      q[i] = std::uniform_real_distribution<double>(model.lower_limits_rad()[i],
                                                    model.upper_limits_rad()[i])(rng);
    }
    const std::vector<Eigen::Isometry3d> X_BL = model.LinkPoses(q);
    Eigen::Matrix4d dh = Eigen::Matrix4d::Identity();
    auto compare = [&](const Eigen::Matrix4d& expected, const Eigen::Isometry3d& actual) {
      worst_position_m = std::max(worst_position_m,
                                  (expected.topRightCorner<3, 1>() - actual.translation()).norm());
      worst_rotation_rad =
          std::max(worst_rotation_rad,
                   RotationAngleBetween(expected.topLeftCorner<3, 3>(), actual.linear()));
    };
    for (int k = 0; k < 6; ++k) {
      compare(dh * RotZ(q[k]), X_BL[model.LinkIndex(kLinkOfJoint[k])]);
      dh = dh * DhTransform(table, k, q[k]);
    }
    compare(dh, X_BL[model.LinkIndex("flange")]);
  }
  // Both sides compose seven transforms of metre-sized numbers in double precision (about 1e-16
  // relative each); 1e-9 m and 1e-9 rad, the bound, leave six orders of magnitude for
  // rounding, while any wrong offset, sign or axis in the URDF shows up at 1e-3 or more.
  EXPECT_LT(worst_position_m, 1e-9);
  EXPECT_LT(worst_rotation_rad, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, DhTest, ::testing::ValuesIn(kTables),
                         [](const auto& info) { return std::string(info.param.robot); });

TEST_F(Ur5Test, FlangeAtZeroIsWhereTheDhTableSaysItIs) {
  const auto X_BL = model().LinkPoses(Eigen::VectorXd::Zero(6));
  const Eigen::Vector3d p_BF = LinkPose(X_BL, "flange").translation();
  // (a2 + a3, -(d4 + d6), d1 - d5): sums of the table's decimals, so only rounding (1e-16)
  // separates them from FK.
  EXPECT_NEAR(p_BF.x(), kUr5.a[1] + kUr5.a[2], 1e-12);
  EXPECT_NEAR(p_BF.y(), -(kUr5.d[3] + kUr5.d[5]), 1e-12);
  EXPECT_NEAR(p_BF.z(), kUr5.d[0] - kUr5.d[4], 1e-12);
  // The figures DESIGN.md prints, (-0.81725, -0.19145, -0.00549), are these to five decimals
  // (d1 - d5 = -0.005491): half a unit of the fifth decimal is the honest tolerance.
  EXPECT_NEAR(p_BF.x(), -0.81725, 5e-6);
  EXPECT_NEAR(p_BF.y(), -0.19145, 5e-6);
  EXPECT_NEAR(p_BF.z(), -0.00549, 5e-6);
}

enum class Paint { kGrey, kBlue, kRed, kGreen, kBlack };

// Classifies an RGB colour the way a person would name it.
Paint Classify(const Eigen::Vector4d& rgba) {
  const double r = rgba[0], g = rgba[1], b = rgba[2];
  const double max = std::max({r, g, b}), min = std::min({r, g, b});
  if (max < 0.15) return Paint::kBlack;
  if (max - min < 0.1) return Paint::kGrey;
  if (b == max && b > 2 * r && b > 2 * g) return Paint::kBlue;
  if (r == max && r > 2 * g && r > 2 * b) return Paint::kRed;
  if (g == max && g > 2 * r && g > 2 * b) return Paint::kGreen;
  return Paint::kGrey;  // anything else would fail the comparison below unless grey was expected
}

TEST_F(Ur5Test, EveryPaperLinkHasAVisualPaintedAsThePaperPaintsIt) {
  const Paint expected[9] = {Paint::kGrey,  Paint::kGrey,  Paint::kBlue,
                             Paint::kRed,   Paint::kGrey,  Paint::kGreen,
                             Paint::kBlack, Paint::kBlack, Paint::kBlack};
  int count[9] = {};
  for (const ModelVisual& v : model().visuals()) {
    ASSERT_GE(v.visual.paper_link, 0);
    ASSERT_LE(v.visual.paper_link, 8);
    ++count[v.visual.paper_link];
    if (v.visual.paper_link == 0) continue;
    EXPECT_EQ(Classify(v.visual.rgba), expected[v.visual.paper_link]) << v.visual.name;
  }
  for (int link = 1; link <= 8; ++link) EXPECT_GE(count[link], 1) << "paper link " << link;
  EXPECT_EQ(count[0], 1);  // the pedestal
}

const ModelVisual& OnlyVisualOfPaperLink(const KinematicModel& model, int paper_link) {
  const ModelVisual* found = nullptr;
  for (const ModelVisual& v : model.visuals()) {
    if (v.visual.paper_link == paper_link) {
      EXPECT_EQ(found, nullptr) << "paper link " << paper_link << " has two visuals";
      found = &v;
    }
  }
  if (found == nullptr) throw std::runtime_error("no visual for paper link");
  return *found;
}

double DistanceToLine(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                      const Eigen::Vector3d& b) {
  const Eigen::Vector3d u = (b - a).normalized();
  return ((p - a) - (p - a).dot(u) * u).norm();
}

// Paper links 2, 3, 5 are the cylinders the estimator fits: their axes must be the joint-2 axis,
// the shoulder->elbow line and the elbow->wrist-1 line, at q = 0 and, since they ride on the
// right links, at any other posture too.
TEST_F(Ur5Test, PaperCylindersLieOnTheirKinematicAxes) {
  const double kShoulderOffset = 0.13585, kElbowOffset = 0.13585 - 0.1197;
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
    if (trial > 0) {
      for (int i = 0; i < 6; ++i) q[i] = std::uniform_real_distribution<double>(-kPi, kPi)(rng);
    }
    const auto X_BL = model().LinkPoses(q);
    const auto posed = model().PosedVisuals(X_BL);
    auto geometry_pose = [&](int paper_link) {
      return posed[&OnlyVisualOfPaperLink(model(), paper_link) - model().visuals().data()].X_BG;
    };
    const Eigen::Isometry3d upper_arm = LinkPose(X_BL, "upper_arm_link");
    const Eigen::Isometry3d forearm = LinkPose(X_BL, "forearm_link");
    const Eigen::Isometry3d wrist_1 = LinkPose(X_BL, "wrist_1_link");
    // Joint axes are the z axes of the links they move.
    const Eigen::Vector3d joint2_axis = upper_arm.linear().col(2);
    const Eigen::Vector3d shoulder = upper_arm.translation() + kShoulderOffset * joint2_axis;
    const Eigen::Vector3d elbow_upper = forearm.translation() + kShoulderOffset * joint2_axis;
    const Eigen::Vector3d elbow_fore = forearm.translation() + kElbowOffset * joint2_axis;
    const Eigen::Vector3d wrist = wrist_1.translation() + kElbowOffset * joint2_axis;

    struct Expected {
      int paper_link;
      Eigen::Vector3d a, b;  // two points on the axis
    };
    const Expected cases[3] = {
        {2, upper_arm.translation(), upper_arm.translation() + joint2_axis},
        {3, shoulder, elbow_upper},
        {5, elbow_fore, wrist},
    };
    for (const Expected& c : cases) {
      const Eigen::Isometry3d X_BG = geometry_pose(c.paper_link);
      EXPECT_EQ(OnlyVisualOfPaperLink(model(), c.paper_link).visual.type, ShapeType::kCylinder);
      // Cylinder axis is G's z. Rounding only: 1e-12.
      const Eigen::Vector3d axis = X_BG.linear().col(2);
      EXPECT_NEAR(std::abs(axis.dot((c.b - c.a).normalized())), 1.0, 1e-12)
          << "paper link " << c.paper_link << " trial " << trial;
      EXPECT_LT(DistanceToLine(X_BG.translation(), c.a, c.b), 1e-12)
          << "paper link " << c.paper_link;
    }
    if (trial == 0) {
      // At zero the arm lies along -x of the base and the joint-2 axis along -y.
      EXPECT_NEAR(joint2_axis.y(), -1.0, 1e-12);
      EXPECT_NEAR((elbow_upper - shoulder).normalized().x(), -1.0, 1e-12);
      EXPECT_NEAR((wrist - elbow_fore).normalized().x(), -1.0, 1e-12);
    }
  }
}

TEST_F(Ur5Test, PaperCylinderRadiiAreTheMeasuredOnes) {
  EXPECT_DOUBLE_EQ(OnlyVisualOfPaperLink(model(), 2).visual.radius_m, 0.060);
  const double r3 = OnlyVisualOfPaperLink(model(), 3).visual.radius_m;
  EXPECT_GE(r3, 0.054);
  EXPECT_LE(r3, 0.057);
  EXPECT_DOUBLE_EQ(OnlyVisualOfPaperLink(model(), 5).visual.radius_m, 0.040);
}

TEST_F(Ur5Test, PedestalReachesTheFloorSevenTenthsBelowTheBase) {
  const auto posed = model().PosedVisuals(Eigen::VectorXd::Zero(6));
  for (const PosedVisual& p : posed) {
    if (p.visual().name != "pedestal") continue;
    EXPECT_EQ(p.visual().type, ShapeType::kBox);
    EXPECT_NEAR(p.X_BG.translation().z() + p.visual().box_size_m.z() / 2, 0.0, 1e-12);
    EXPECT_NEAR(p.X_BG.translation().z() - p.visual().box_size_m.z() / 2, -0.7, 1e-12);
    return;
  }
  FAIL() << "no pedestal visual";
}

}  // namespace
}  // namespace cylpose::robots
