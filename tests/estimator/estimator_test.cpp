// The estimator end to end on simulated frames: the paper's two methods against ground truth.
#include "estimator/estimator.h"

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/observation.h"
#include "core/units.h"
#include "estimator/internal/angles.h"
#include "estimator/internal/pcl_stages.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"
#include "tests/support/paper_rig.h"
#include "tests/support/ur5.h"

namespace cylpose::estimator {
namespace {

using cylpose::testing::Posture;
using cylpose::testing::Ur5;
using cylpose::testing::WrappedErrorDeg;

// Axes straight from FK give back the joint angles: the formulas' signs and zeroes are the
// URDF's.
TEST(Angles, AxesFromForwardKinematicsGiveBackTheJointAngles) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> any(-kPi, kPi);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::VectorXd q(6);
    for (int i = 0; i < 6; ++i) q[i] = any(rng);
    const auto X = Ur5().LinkPoses(q);
    const Eigen::Vector3d z1 = X[Ur5().LinkIndex("upper_arm_link")].linear().col(2);
    const Eigen::Vector3d shoulder = X[Ur5().LinkIndex("upper_arm_link")].translation();
    const Eigen::Vector3d elbow = X[Ur5().LinkIndex("forearm_link")].translation();
    const Eigen::Vector3d wrist = X[Ur5().LinkIndex("wrist_1_link")].translation();
    // Pure rotations and cross products: rounding only.
    EXPECT_NEAR(WrappedErrorDeg(RadToDeg(q[0]), RadToDeg(Q1FromAxes(z1))), 0, 1e-9);
    EXPECT_NEAR(WrappedErrorDeg(RadToDeg(q[1]), RadToDeg(Q2FromAxes(z1, elbow - shoulder))), 0,
                1e-9);
    EXPECT_NEAR(
        WrappedErrorDeg(RadToDeg(q[2]), RadToDeg(Q3FromAxes(z1, elbow - shoulder, wrist - elbow))),
        0, 1e-9);
  }
}

constexpr Implementation kImplementations[2] = {Implementation::kFast,
                                                Implementation::kPclReference};

struct Trial {
  Eigen::VectorXd q;
  JointEstimate original, proposed;  // by `implementation`
  JointEstimate reference[2];        // original, proposed by the other implementation
  int link2_points;
};

// Random postures in the paper's ranges, estimated by both methods and both implementations;
// `original` and `proposed` are those of `implementation`.
std::vector<Trial> RunRandomPostures(bool noise, int count, std::uint64_t seed,
                                     Implementation implementation = Implementation::kFast) {
  const Implementation other = implementation == Implementation::kFast
                                   ? Implementation::kPclReference
                                   : Implementation::kFast;
  simulator::Simulator sim = cylpose::testing::PaperRigSimulator(noise, seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> q1(-90, 90), q2(-180, 0), q3(-90, 90);
  std::vector<Trial> trials;
  for (int i = 0; i < count; ++i) {
    Trial t;
    t.q = Posture(q1(rng), q2(rng), q3(rng));
    const simulator::RenderedFrame frame = sim.Render(i, t.q);
    t.link2_points = frame.truth.links[PaperLink::kShoulder].visible_points;
    t.original =
        Estimate(frame.observation, EstimatorOptions::ForMethod(Method::kOriginal, implementation));
    t.proposed =
        Estimate(frame.observation, EstimatorOptions::ForMethod(Method::kProposed, implementation));
    t.reference[0] =
        Estimate(frame.observation, EstimatorOptions::ForMethod(Method::kOriginal, other));
    t.reference[1] =
        Estimate(frame.observation, EstimatorOptions::ForMethod(Method::kProposed, other));
    trials.push_back(t);
  }
  return trials;
}

// Noise-free, what is left is the geometry: the cylinders are 128-gons (sagitta 0.017 mm at
// r = 55 mm), which can tilt a fitted axis by about sagitta / length = 0.017 mm / 0.3 m = 0.003
// deg, and an angle takes two axes: 0.01 deg bounds it (measured worst: 0.002). A wrong sign,
// offset or axis convention is degrees.
TEST(Estimator, NoiseFreeRandomPosturesAreRecovered) {
  const std::vector<Trial> trials = RunRandomPostures(false, 50, 2026);
  for (int impl = 0; impl < 2; ++impl) {
    double worst_proposed = 0, worst_original = 0;
    for (const Trial& t : trials) {
      const JointEstimate& original = impl == 0 ? t.original : t.reference[0];
      const JointEstimate& proposed = impl == 0 ? t.proposed : t.reference[1];
      for (int j = 0; j < 3; ++j) {
        const double truth = RadToDeg(t.q[j]);
        ASSERT_NE(proposed.status[j], JointStatus::kUnmeasurable)
            << "joint " << j + 1 << " q " << t.q.head<3>().transpose() << ": " << proposed.note;
        const double ep = std::abs(WrappedErrorDeg(truth, proposed.q_deg[j]));
        worst_proposed = std::max(worst_proposed, ep);
        EXPECT_LT(ep, 0.01) << ToString(kImplementations[impl]) << " proposed joint " << j + 1
                            << " at " << t.q.head<3>().transpose() << " (" << t.link2_points
                            << " link-2 points)";
        if (t.link2_points >= 500 && original.status[j] != JointStatus::kUnmeasurable) {
          const double eo = std::abs(WrappedErrorDeg(truth, original.q_deg[j]));
          worst_original = std::max(worst_original, eo);
          EXPECT_LT(eo, 0.01) << ToString(kImplementations[impl]) << " original joint " << j + 1
                              << " at " << t.q.head<3>().transpose();
        }
      }
    }
    std::printf("noise-free, 50 postures, %s: worst |error| proposed %.3f deg, original %.3f deg\n",
                ToString(kImplementations[impl]), worst_proposed, worst_original);
  }
}

// Rendered 50 postures with Kinect v2 noise: the fast implementation against PCL's. Per joint
// and method its MAE is at most 0.05 degrees above the reference's (never meaningfully worse),
// and for the proposed method, on the joints both get within 10 degrees (leaving out gross
// failures, discrete events either may hit on a frame where the other does not), the two differ
// by at most 0.05 degrees: the accuracy bar of issue #6, a third of the method's own MAE.
// The original method is NOT held to the second bar: without outlier removal its K = 50 kd-tree
// normals on the merged cloud mix both views' noise and flying pixels, the image-space ones do
// not, and the fast original comes out about twice as accurate on q1 (printed). That is why
// `cylpose reproduce` runs pcl_reference: the paper's baseline must stay the paper's.
TEST(Estimator, FastAndPclReferenceAreEquallyAccurate) {
  const std::vector<Trial> trials = RunRandomPostures(true, 50, 31);
  for (int m = 0; m < 2; ++m) {
    for (int j = 0; j < 3; ++j) {
      double sum[2] = {0, 0}, sum_both[2] = {0, 0};
      int n[2] = {0, 0}, gross[2] = {0, 0}, both = 0;
      for (const Trial& t : trials) {
        const JointEstimate* e[2] = {m == 0 ? &t.original : &t.proposed, &t.reference[m]};
        double error[2] = {1e9, 1e9};
        for (int i = 0; i < 2; ++i) {
          if (e[i]->status[j] == JointStatus::kUnmeasurable) continue;
          error[i] = std::abs(WrappedErrorDeg(RadToDeg(t.q[j]), e[i]->q_deg[j]));
          sum[i] += error[i];
          ++n[i];
          gross[i] += error[i] > 10;
        }
        if (error[0] <= 10 && error[1] <= 10) {
          sum_both[0] += error[0];
          sum_both[1] += error[1];
          ++both;
        }
      }
      const char* method = m == 0 ? "original" : "proposed";
      std::printf(
          "%s q%d: MAE fast %.4f deg (%d joints, %d beyond 10 deg), pcl_reference %.4f deg (%d, "
          "%d); on the %d both get within 10 deg: %.4f vs %.4f\n",
          method, j + 1, sum[0] / n[0], n[0], gross[0], sum[1] / n[1], n[1], gross[1], both,
          sum_both[0] / both, sum_both[1] / both);
      EXPECT_LE(sum[0] / n[0], sum[1] / n[1] + 0.05) << method << " q" << j + 1;
      if (m == 1) {
        EXPECT_NEAR(sum_both[0] / both, sum_both[1] / both, 0.05) << method << " q" << j + 1;
      }
      EXPECT_GE(n[0], n[1] - 1);  // the fast path gives up no more often
    }
  }
}

// An operator in front of link 2 leaves it a few dozen points: the proposed method derives its
// axis from links 3 and 5; the original fits what little it has (errors of 3-25 deg here).
// Over these 8 noise seeds of one posture and operator the proposed errors measured: q1 -0.25
// to +0.21, q2 -0.12 to +0.13, q3 -0.29 to +0.29 deg; RMS 0.14, 0.08, 0.16 deg. The bounds are
// about 4 RMS (0.6, 0.3, 0.6): a compensation from the wrong axis, a sign or the upper arm's
// offset (degrees) fails; noise does not.
TEST(Estimator, OccludedLinkTwoIsCompensated) {
  const double bound_deg[3] = {0.6, 0.3, 0.6};
  const double truth_deg[3] = {-45, -45, 30};
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    simulator::SimulatorOptions options;
    options.seed = seed;
    simulator::Simulator sim(Ur5(), simulator::PaperRig(), options);
    Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
    X_BF.translation() = Eigen::Vector3d(0.1, -0.7, -0.7);
    const Eigen::VectorXd q = Posture(-45, -45, 30);
    const simulator::RenderedFrame frame = sim.Render(0, q, simulator::HumanOperator(X_BF));
    ASSERT_LT(frame.truth.links[PaperLink::kShoulder].visible_points, 500);
    const JointEstimate proposed =
        Estimate(frame.observation, EstimatorOptions::ForMethod(Method::kProposed));
    const JointEstimate original =
        Estimate(frame.observation, EstimatorOptions::ForMethod(Method::kOriginal));
    EXPECT_EQ(proposed.status[0], JointStatus::kCompensated) << seed;
    for (int j = 0; j < 3; ++j) {
      ASSERT_NE(proposed.status[j], JointStatus::kUnmeasurable) << seed;
      EXPECT_LT(std::abs(WrappedErrorDeg(truth_deg[j], proposed.q_deg[j])), bound_deg[j])
          << "seed " << seed << " q" << j + 1;
    }
    EXPECT_NE(original.status[0], JointStatus::kCompensated);  // the original never compensates
    std::printf(
        "seed %d, link 2 with %d points: proposed errors %+.3f %+.3f %+.3f deg (q1 %s), "
        "original q1 %.2f (%s)\n",
        static_cast<int>(seed), frame.truth.links[PaperLink::kShoulder].visible_points,
        WrappedErrorDeg(truth_deg[0], proposed.q_deg[0]),
        WrappedErrorDeg(truth_deg[1], proposed.q_deg[1]),
        WrappedErrorDeg(truth_deg[2], proposed.q_deg[2]), ToString(proposed.status[0]),
        original.q_deg[0], ToString(original.status[0]));
  }
}

// Recolours every red point grey: the upper arm is gone.
Observation WithoutLinkThree(Observation observation) {
  for (View& view : observation.views) {
    auto cloud = std::make_shared<CloudXYZRGB>(*view.cloud);
    for (pcl::PointXYZRGB& p : *cloud) {
      if (ClassifyColour(p.r, p.g, p.b, ColourThresholds{}) == Paint::kRed) p.r = p.g = p.b = 128;
    }
    view.cloud = cloud;
  }
  return observation;
}

TEST(Estimator, WithoutLinkThreeJointsTwoAndThreeAreUnmeasurable) {
  simulator::SimulatorOptions options;
  simulator::Simulator sim(Ur5(), simulator::PaperRig(), options);
  const simulator::RenderedFrame frame = sim.Render(0, Posture(20, -70, 40));
  for (Method method : {Method::kOriginal, Method::kProposed}) {
    const JointEstimate e =
        Estimate(WithoutLinkThree(frame.observation), EstimatorOptions::ForMethod(method));
    EXPECT_EQ(e.cluster_points[PaperLink::kUpperArm], 0);
    for (int j : {1, 2}) {
      EXPECT_EQ(e.status[j], JointStatus::kUnmeasurable) << ToString(method) << " q" << j + 1;
      EXPECT_TRUE(std::isnan(e.q_deg[j]));
    }
    EXPECT_NE(e.note.find("link 3"), std::string::npos) << e.note;
  }
}

void ExpectAllUnmeasurable(const Observation& observation, const char* what) {
  for (Implementation impl : kImplementations) {
    for (Method method : {Method::kOriginal, Method::kProposed}) {
      JointEstimate e;
      ASSERT_NO_THROW(e = Estimate(observation, EstimatorOptions::ForMethod(method, impl))) << what;
      for (int j = 0; j < 3; ++j) {
        EXPECT_EQ(e.status[j], JointStatus::kUnmeasurable)
            << what << " " << ToString(method) << " " << ToString(impl);
        EXPECT_TRUE(std::isnan(e.q_deg[j])) << what;
      }
    }
  }
}

// A point in cluster c's paint (links 2, 3 and 5: blue, red, green) at (x, -0.1, 0.3).
pcl::PointXYZRGB PaintedPoint(int c, float x) {
  const std::uint8_t colours[3][3] = {{25, 56, 204}, {204, 25, 25}, {30, 166, 51}};
  pcl::PointXYZRGB p;
  p.x = x;
  p.y = -0.1f;
  p.z = 0.3f;
  p.r = colours[c][0];
  p.g = colours[c][1];
  p.b = colours[c][2];
  return p;
}

View CloudView(std::shared_ptr<CloudXYZRGB> cloud) {
  View v;
  v.camera_name = "c";
  v.cloud = std::move(cloud);
  return v;
}

TEST(Estimator, DegenerateObservationsGiveUnmeasurableJoints) {
  ExpectAllUnmeasurable(Observation{}, "no views");
  Observation empty_cloud;
  empty_cloud.views.push_back(CloudView(std::make_shared<CloudXYZRGB>()));
  ExpectAllUnmeasurable(empty_cloud, "an empty cloud");
  auto nan_cloud = std::make_shared<CloudXYZRGB>(512, 424);
  for (pcl::PointXYZRGB& p : *nan_cloud) p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  Observation all_nan;
  all_nan.views.push_back(CloudView(nan_cloud));
  ExpectAllUnmeasurable(all_nan, "all-NaN clouds");
  auto singles = std::make_shared<CloudXYZRGB>();
  for (int c = 0; c < 3; ++c) singles->push_back(PaintedPoint(c, 0.1f * c));
  Observation one_point_each;
  one_point_each.views.push_back(CloudView(singles));
  ExpectAllUnmeasurable(one_point_each, "one point per cluster");
  // The same few points many times over: a cluster of identical points has no cylinder.
  auto identical = std::make_shared<CloudXYZRGB>();
  for (int i = 0; i < 300; ++i) identical->push_back((*singles)[i % 3]);
  Observation repeated;
  repeated.views.push_back(CloudView(identical));
  ExpectAllUnmeasurable(repeated, "identical points");
}

// Every joint is either unmeasurable (NaN) or measured with a finite angle in (-180, 180].
void ExpectUnmeasurableOrFinite(const JointEstimate& e, const std::string& what) {
  for (int j = 0; j < 3; ++j) {
    if (e.status[j] == JointStatus::kUnmeasurable) {
      EXPECT_TRUE(std::isnan(e.q_deg[j])) << what << " q" << j + 1;
    } else {
      EXPECT_TRUE(std::isfinite(e.q_deg[j]) && std::abs(e.q_deg[j]) <= 180)
          << what << " q" << j + 1;
    }
  }
}

// A blue (link 2's paint) cylinder of n points, radius 6 cm along B's x at z = 0.3: inside
// the workspace crop. Organized as width x (n / width) when `width` > 0.
std::shared_ptr<CloudXYZRGB> BlueCylinder(size_t n, unsigned width) {
  auto cloud = std::make_shared<CloudXYZRGB>();
  cloud->resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double a = 2 * kPi * static_cast<double>(i % 997) / 997;
    pcl::PointXYZRGB& p = (*cloud)[i];
    p.x = static_cast<float>(-0.2 + 0.4 * static_cast<double>(i) / static_cast<double>(n));
    p.y = static_cast<float>(0.06 * std::cos(a));
    p.z = static_cast<float>(0.3 + 0.06 * std::sin(a));
    p.r = 25;
    p.g = 56;
    p.b = 204;
  }
  if (width > 0) {
    cloud->width = width;
    cloud->height = static_cast<unsigned>(n / width);
    cloud->is_dense = false;
  }
  return cloud;
}

// Hostile clouds (issue 7): the estimator never throws or crashes, answers within bounded time
// and memory (clusters are thinned to max_cluster_points), and what it cannot determine is
// unmeasurable. No timing is asserted; a hang would trip ctest's timeout.
TEST(Estimator, HostileCloudsGiveUnmeasurableJointsOrFiniteAngles) {
  // Far away (1e30 m) and infinite points: outside any crop box.
  for (const float value : {1e30f, std::numeric_limits<float>::infinity()}) {
    auto far = BlueCylinder(512 * 424, 512);
    for (pcl::PointXYZRGB& p : *far) p.x = p.y = p.z = value;
    Observation o;
    o.views.push_back(CloudView(far));
    ExpectAllUnmeasurable(o, value > 1e31f ? "infinite points" : "points at 1e30 m");
  }
  // Clusters of two and three points, each colour.
  auto few = std::make_shared<CloudXYZRGB>();
  for (int c = 0; c < 3; ++c) {
    for (int k = 0; k < 2 + (c % 2); ++k) few->push_back(PaintedPoint(c, 0.1f * c + 0.01f * k));
  }
  Observation tiny;
  tiny.views.push_back(CloudView(few));
  ExpectAllUnmeasurable(tiny, "clusters of 2-3 points");
  // One colour only, ten million points, organized (the fast stages, both methods) and not
  // (the reference; one method, as PCL copies ten million points three times over): link 3
  // and the wrist are missing, so q3 cannot be determined.
  for (const unsigned width : {4000u, 0u}) {
    Observation o;
    o.views.push_back(CloudView(BlueCylinder(10000000, width)));
    for (Method method : {Method::kOriginal, Method::kProposed}) {
      if (width == 0 && method == Method::kOriginal) continue;
      JointEstimate e;
      ASSERT_NO_THROW(e = Estimate(o, EstimatorOptions::ForMethod(method)));
      const std::string what = std::string("10 million blue points, ") +
                               (width ? "organized, " : "unorganized, ") + ToString(method);
      ExpectUnmeasurableOrFinite(e, what);
      EXPECT_EQ(e.status[2], JointStatus::kUnmeasurable) << what;
      EXPECT_LE(e.cluster_points[PaperLink::kShoulder], 100000) << what << ": thinned";
    }
  }
}

// Thinning (max_cluster_points) keeps every n-th point; the fast stages then see clusters far
// sparser than their image boxes and sum the normals' windows point by point. On noise-free
// frames thinned to 300 points a cluster the angles must still come out: within 1 degree (the
// unthinned answer is within 0.01; 300 points of a 6 cm cylinder still pin its axis).
TEST(Estimator, ThinnedClustersStillGiveTheAngles) {
  simulator::SensorModel sensor = simulator::KinectV2Sensor();
  sensor.noise = simulator::NoiseOptions::None();
  simulator::Simulator sim(Ur5(), simulator::PaperRig(sensor), simulator::SimulatorOptions{});
  const Eigen::VectorXd q = Posture(30, -70, 40);
  const simulator::RenderedFrame frame = sim.Render(0, q);
  for (Implementation impl : kImplementations) {
    EstimatorOptions o = EstimatorOptions::ForMethod(Method::kProposed, impl);
    o.max_cluster_points = 300;
    const JointEstimate e = Estimate(frame.observation, o);
    for (int j = 0; j < 3; ++j) {
      EXPECT_LE(e.cluster_points[kPaintedLinks[j]], 300) << ToString(impl);
      ASSERT_NE(e.status[j], JointStatus::kUnmeasurable) << ToString(impl) << " q" << j + 1;
      // Noise-free, so the bound of NoiseFreeRandomPosturesAreRecovered holds with 300 points
      // too (measured: at most 0.0005 deg): thinning that kept a biased subset (one side of a
      // link) or too few points to fit would tilt the axes by far more.
      EXPECT_NEAR(WrappedErrorDeg(RadToDeg(q[j]), e.q_deg[j]), 0, 0.01)
          << ToString(impl) << " q" << j + 1;
    }
  }
}

// With the Kinect v2's noise the proposed method must do at least as well as the original.
TEST(Estimator, WithKinectNoiseProposedIsAtLeastAsAccurateAsOriginal) {
  const std::vector<Trial> trials = RunRandomPostures(true, 50, 77);
  double sum[2] = {0, 0};
  int n[2] = {0, 0}, unmeasurable[2] = {0, 0};
  for (const Trial& t : trials) {
    for (int j = 0; j < 3; ++j) {
      const JointEstimate* e[2] = {&t.original, &t.proposed};
      for (int m = 0; m < 2; ++m) {
        if (e[m]->status[j] == JointStatus::kUnmeasurable) {
          ++unmeasurable[m];
          continue;
        }
        ASSERT_TRUE(std::isfinite(e[m]->q_deg[j]));
        sum[m] += std::abs(WrappedErrorDeg(RadToDeg(t.q[j]), e[m]->q_deg[j]));
        ++n[m];
      }
    }
  }
  const double mae_original = sum[0] / n[0], mae_proposed = sum[1] / n[1];
  std::printf(
      "Kinect v2 noise, 50 postures: MAE original %.3f deg (%d joints, %d unmeasurable), "
      "proposed %.3f deg (%d joints, %d unmeasurable)\n",
      mae_original, n[0], unmeasurable[0], mae_proposed, n[1], unmeasurable[1]);
  EXPECT_LE(mae_proposed, mae_original);
  // Both must answer for most joints: an estimator that gives up is not accurate.
  EXPECT_GE(n[1], 140);
}

}  // namespace
}  // namespace cylpose::estimator

namespace cylpose::estimator {
namespace {

// The shipped UR5's dimensions are the presets' defaults, so ForRobot on it changes nothing; a
// larger and a smaller arm get their own (the UR10's reach is 1.5 m beyond joint 2, the UR3's
// 0.7 m; the radii are the generator's, robots/generate_ur.py).
TEST(EstimatorOptions, ForRobotTakesTheDimensionsFromTheDescription) {
  const EstimatorOptions preset = EstimatorOptions::ForMethod(Method::kProposed);
  const EstimatorOptions ur5 =
      EstimatorOptions::ForRobot(Method::kProposed, Implementation::kFast, cylpose::testing::Ur5());
  EXPECT_TRUE(ur5.crop_min_m.isApprox(preset.crop_min_m, 1e-12)) << ur5.crop_min_m.transpose();
  EXPECT_TRUE(ur5.crop_max_m.isApprox(preset.crop_max_m, 1e-12)) << ur5.crop_max_m.transpose();
  EXPECT_DOUBLE_EQ(ur5.shoulder_height_m, preset.shoulder_height_m);
  for (int c = 0; c < 3; ++c)
    EXPECT_DOUBLE_EQ(ur5.expected_radius_m[c], preset.expected_radius_m[c]);

  const robots::KinematicModel ur10(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur10")));
  const EstimatorOptions o =
      EstimatorOptions::ForRobot(Method::kOriginal, Implementation::kFast, ur10);
  EXPECT_FALSE(o.orient_by_centres);            // still the original method's preset
  EXPECT_NEAR(o.crop_max_m.x(), 1.7, 1e-12);    // 0.612 + 0.5723 + 0.1639 + 0.1157 + 0.0922 + 5 cm
  EXPECT_NEAR(o.crop_max_m.z(), 1.8, 1e-12);    // + d1 0.1273
  EXPECT_NEAR(o.crop_min_m.z(), -0.65, 1e-12);  // the pedestal's foot at -0.7, + 5 cm
  EXPECT_DOUBLE_EQ(o.shoulder_height_m, 0.1273);
  // Mesh parts: the wall's vertices lie on the radius, the collars and fillets' a little off
  // it; the median is the wall's to the tessellation's 0.1 mm.
  EXPECT_NEAR(o.expected_radius_m[0], 0.075, 5e-4);
  EXPECT_NEAR(o.expected_radius_m[1], 0.0625, 5e-3);
  EXPECT_GT(o.expected_radius_m[2], 0.043 - 1e-3);
  EXPECT_LT(o.expected_radius_m[2], 0.050 + 0.0125);

  const robots::KinematicModel ur3(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur3")));
  const EstimatorOptions small =
      EstimatorOptions::ForRobot(Method::kProposed, Implementation::kFast, ur3);
  EXPECT_NEAR(small.crop_max_m.x(), 0.8, 1e-12);
  EXPECT_NEAR(small.expected_radius_m[0], 0.045, 5e-4);
}

// The arm geometry proposed checks its fits against is the kinematics' own: at random postures
// the posed links keep the distances ForRobot measured at q = 0 (pure rigid motions: rounding).
TEST(EstimatorOptions, TheArmsGeometryHoldsAtEveryPosture) {
  int axes_checked = 0;
  for (const char* robot : {"ur5", "ur10", "ur5_detailed"}) {
    const robots::KinematicModel model(robots::ParseUrdfFile(robots::ShippedUrdfPath(robot)));
    const EstimatorOptions o =
        EstimatorOptions::ForRobot(Method::kProposed, Implementation::kFast, model);
    const EstimatorOptions::ArmGeometry& arm = o.arm;
    ASSERT_TRUE(arm.known) << robot;
    EXPECT_NEAR(arm.shoulder_m.z(), o.shoulder_height_m, 1e-9) << robot;
    EXPECT_NEAR(arm.shoulder_m.head<2>().norm(), 0, 1e-9) << robot;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> any(-kPi, kPi);
    for (int trial = 0; trial < 20; ++trial) {
      Eigen::VectorXd q(6);
      for (int i = 0; i < 6; ++i) q[i] = any(rng);
      const std::vector<Eigen::Isometry3d> X = model.LinkPoses(q);
      std::vector<Eigen::Vector3d> axis, origin;
      model.JointAxes(X, &axis, &origin);
      // Every corner of links 2 and 3's visuals within their reach of S.
      for (const robots::ModelVisual& mv : model.visuals()) {
        for (const robots::VisualPart& part : robots::PartsOf(mv.visual)) {
          const int c = PaintIndex(part.paper_link);
          if (c < 0) continue;
          for (const Eigen::Vector3d& corner : robots::BoundsCorners(mv.visual)) {
            const Eigen::Vector3d p = X[mv.link] * mv.visual.X_LG * corner;
            EXPECT_LE((p - arm.shoulder_m).norm(), arm.reach_m[c] + 1e-9) << robot << " " << c;
          }
        }
      }
      // Where the painted parts are cylinders (the shipped UR5), their axes posed: link
      // 3's passes its offset from S; the elbow placed from it and z1 lies on the joint-3 axis,
      // link 5's offset from it.
      std::array<Eigen::Vector3d, 3> point, dir;
      std::array<bool, 3> cylinder{};
      for (const robots::ModelVisual& mv : model.visuals()) {
        const int c = PaintIndex(mv.visual.paper_link);
        if (c < 0 || mv.visual.type != robots::ShapeType::kCylinder) continue;
        const Eigen::Isometry3d X_BG = X[mv.link] * mv.visual.X_LG;
        point[c] = X_BG.translation();
        dir[c] = X_BG.linear().col(2);
        cylinder[c] = true;
      }
      if (!cylinder[1] || !cylinder[2]) continue;
      const Eigen::Vector3d& S = arm.shoulder_m;
      const Eigen::Vector3d j3 = axis[2].normalized();
      Eigen::Vector3d d3 = dir[1];
      if (d3.dot(origin[2] - S) < 0) d3 = -d3;
      const Eigen::Vector3d foot3 = point[1] + (S - point[1]).dot(d3) * d3;
      EXPECT_NEAR((S - foot3).norm(), arm.link3_offset_m, 1e-9) << robot;
      Eigen::Vector3d z1 = axis[1].normalized();
      if (z1.dot(foot3 - S) < 0) z1 = -z1;
      const Eigen::Vector3d& e = arm.elbow_in_arm_m;
      const Eigen::Vector3d elbow = foot3 + e.x() * d3 + e.y() * z1 + e.z() * d3.cross(z1);
      EXPECT_NEAR((elbow - origin[2]).cross(j3).norm(), 0, 1e-9) << robot;
      EXPECT_NEAR((elbow - point[2]).cross(dir[2]).norm(), arm.link5_offset_m, 1e-9) << robot;
      ++axes_checked;
    }
  }
  EXPECT_EQ(axes_checked, 20);  // the cylinder UR5 (the UR10 and the detailed UR5 are meshes)
}

// The reach gate passes a link's points up to its reach plus the margin from the shoulder,
// and every point when it is off or the arm unknown.
TEST(EstimatorOptions, TheReachGateEndsAtTheReachPlusTheMargin) {
  EstimatorOptions o = EstimatorOptions::ForRobot(Method::kProposed, Implementation::kFast, Ur5());
  const Eigen::Vector3f S = o.arm.shoulder_m.cast<float>();
  for (int c = 0; c < 3; ++c) {
    const float edge = static_cast<float>(o.arm.reach_m[c] + o.reach_margin_m);
    const ReachGate gate(o);
    EXPECT_TRUE(gate.Within(c, S + Eigen::Vector3f(0, 0, edge - 1e-4f))) << c;
    EXPECT_FALSE(gate.Within(c, S + Eigen::Vector3f(edge + 1e-4f, 0, 0))) << c;
  }
  // Link 2 keeps to its housing; link 5 reaches past the upper arm's length (0.425 m).
  EXPECT_LT(o.arm.reach_m[0], 0.25);
  EXPECT_GT(o.arm.reach_m[2], 0.425 + 0.3);
  const Eigen::Vector3f far = S + Eigen::Vector3f(3, 0, 0);
  o.reach_gate = false;
  EXPECT_TRUE(ReachGate(o).Within(0, far));
  EXPECT_FALSE(EstimatorOptions::ForMethod(Method::kProposed).arm.known);
  EXPECT_TRUE(ReachGate(EstimatorOptions::ForMethod(Method::kProposed)).Within(0, far));
}

// A red cylinder of the upper arm's radius leans 0.4 m from the shoulder, within link 3's reach,
// longer than the arm shows itself: the red cluster's RANSAC takes it. Without the kinematic
// check proposed reports the confuser's axis as q2 and q3; with it, the fit is refused (its axis
// does not pass link 3's offset from the shoulder) and q2 and q3 are unmeasurable, or the arm's
// own tube is fitted and they are right: never a guess.
TEST(Estimator, AConfuserWhereTheArmCannotBeIsNoLink) {
  simulator::SimulatorOptions options;
  options.seed = 4;
  simulator::Simulator sim(Ur5(), simulator::PaperRig(), options);
  simulator::Occluder confuser;
  confuser.shape = simulator::OccluderShape::kCylinder;
  confuser.radius_m = 0.055;
  confuser.length_m = 0.6;
  confuser.X_BO.translation() = Eigen::Vector3d(0.3, -0.25, 0.1);
  // Leaning 40 degrees in the arm's plane (x z at q1 = 0): a fit of it is no q2 of -90.
  confuser.X_BO.linear() =
      Eigen::AngleAxisd(DegToRad(40), Eigen::Vector3d::UnitY()).toRotationMatrix();
  confuser.rgb = Eigen::Vector3d(0.8, 0.1, 0.1);  // the upper arm's paint
  const double truth_deg[3] = {0, -90, 0};
  const simulator::RenderedFrame frame = sim.Render(0, Posture(0, -90, 0), {confuser});
  EstimatorOptions o = EstimatorOptions::ForRobot(Method::kProposed, Implementation::kFast, Ur5());
  ASSERT_TRUE(o.arm.known);
  o.kinematic_check = false;
  const JointEstimate unchecked = Estimate(frame.observation, o);
  // The confuser more than doubles the red points the arm shows.
  ASSERT_GT(unchecked.cluster_points[PaperLink::kUpperArm],
            2 * frame.truth.links[PaperLink::kUpperArm].visible_points);
  ASSERT_NE(unchecked.status[1], JointStatus::kUnmeasurable);
  EXPECT_GT(std::abs(WrappedErrorDeg(truth_deg[1], unchecked.q_deg[1])), 5);
  o.kinematic_check = true;
  for (Implementation impl : kImplementations) {
    o.implementation = impl;
    const JointEstimate checked = Estimate(frame.observation, o);
    for (int j = 1; j < 3; ++j) {
      if (checked.status[j] == JointStatus::kUnmeasurable) {
        EXPECT_NE(checked.note.find("link 3: its cylinder is not where the arm's joints can put "
                                    "it"),
                  std::string::npos)
            << checked.note;
      } else {
        EXPECT_LT(std::abs(WrappedErrorDeg(truth_deg[j], checked.q_deg[j])), 1) << j;
      }
    }
  }
}

}  // namespace
}  // namespace cylpose::estimator
