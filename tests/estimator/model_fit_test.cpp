// model_fit: its Jacobian, and the fit on simulated frames against ground truth.
#include "estimator/model_fit.h"

#include <sys/resource.h>

#include <cmath>
#include <random>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/units.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"
#include "tests/support/paper_rig.h"
#include "tests/support/ur5.h"

namespace cylpose::estimator {
namespace {

using cylpose::testing::Ur5;
using cylpose::testing::WrappedErrorDeg;

Eigen::VectorXd RandomPosture(std::mt19937_64& rng) {
  // q2 keeps the upper arm above the pedestal's top, q3 keeps the forearm off the upper arm.
  std::uniform_real_distribution<double> q1(-180, 180), q2(-170, -10), q3(-150, 150),
      wrist(-180, 180);
  Eigen::VectorXd q(6);
  q << DegToRad(q1(rng)), DegToRad(q2(rng)), DegToRad(q3(rng)), DegToRad(wrist(rng)),
      DegToRad(wrist(rng)), DegToRad(wrist(rng));
  return q;
}

// Points near the lateral surfaces of the arm's cylinders, off their rims, where the distance is
// smooth: analytic and central-difference derivatives must agree to the differences' error
// (h^2 times the third derivative, about 1e-12 m / rad at h = 1e-6), far inside 1e-6.
TEST(ModelFit, JacobianMatchesFiniteDifferences) {
  const ModelFit fit(Ur5());
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomPosture(rng);
    const std::vector<robots::PosedVisual> posed = Ur5().PosedVisuals(q);
    std::vector<Eigen::Vector3d> p_B;
    std::vector<int> visual;
    for (size_t v = 0; v < posed.size(); ++v) {
      const robots::Visual& shape = posed[v].visual();
      if (shape.type != robots::ShapeType::kCylinder) continue;
      for (int k = 0; k < 10; ++k) {
        const double a = 2 * kPi * unit(rng), z = (unit(rng) - 0.5) * 0.8 * shape.length_m;
        const double r = shape.radius_m + 0.02 * (unit(rng) - 0.3);
        p_B.push_back(posed[v].X_BG * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z));
        visual.push_back(static_cast<int>(v));
      }
    }
    Eigen::VectorXd d;
    Eigen::MatrixXd J;
    fit.Distances(p_B, visual, q, &d, &J);
    const double h = 1e-6;
    for (int j = 0; j < 6; ++j) {
      Eigen::VectorXd plus = q, minus = q, d_plus, d_minus;
      plus[j] += h;
      minus[j] -= h;
      fit.Distances(p_B, visual, plus, &d_plus, nullptr);
      fit.Distances(p_B, visual, minus, &d_minus, nullptr);
      const Eigen::VectorXd numeric = (d_plus - d_minus) / (2 * h);
      EXPECT_LT((numeric - J.col(j)).cwiseAbs().maxCoeff(), 1e-6) << "joint " << j + 1;
    }
  }
}

struct Rendered {
  Eigen::VectorXd q;
  Observation observation;
};

std::vector<Rendered> RenderRandom(int count, std::uint64_t seed, bool noise) {
  simulator::Simulator sim = cylpose::testing::PaperRigSimulator(noise, seed);
  std::mt19937_64 rng(seed);
  std::vector<Rendered> out;
  for (int f = 0; f < count; ++f) {
    Rendered r;
    r.q = RandomPosture(rng);
    r.observation = sim.Render(f, r.q, {}).observation;
    out.push_back(std::move(r));
  }
  return out;
}

// Noise-free renders (exact depth at pixel centres, clean colour): the fit's only errors are the
// renders' (polygonal cylinders: 32 facets leave the surface up to 0.2 mm inside a 40 mm
// radius; depth to 1 mm) and those are far below the 0.1 degrees asked for. The wrist counts
// when it is measured; q6 turns the wrist-3 cylinder about its own axis and must never be.
TEST(ModelFit, NoiseFreeRandomPosturesWithinATenthOfADegree) {
  const ModelFit fit(Ur5());
  int wrist_measured = 0;
  const std::vector<Rendered> frames = RenderRandom(50, 3, false);
  for (size_t f = 0; f < frames.size(); ++f) {
    const Rendered& r = frames[f];
    const JointEstimate e = fit.Estimate(r.observation);
    ASSERT_EQ(e.num_joints, 6);
    for (int j = 0; j < 5; ++j) {
      if (e.status[j] == JointStatus::kUnmeasurable) continue;
      EXPECT_LT(std::abs(WrappedErrorDeg(RadToDeg(r.q[j]), e.q_deg[j])), 0.1)
          << "frame " << f << " q" << j + 1;
      EXPECT_GT(e.sigma_deg[j], 0);
    }
    for (int j = 0; j < 3; ++j) {
      EXPECT_NE(e.status[j], JointStatus::kUnmeasurable) << "frame " << f << ": " << e.note;
    }
    wrist_measured +=
        e.status[3] == JointStatus::kMeasured && e.status[4] == JointStatus::kMeasured;
    EXPECT_EQ(e.status[5], JointStatus::kUnmeasurable);
    EXPECT_TRUE(std::isnan(e.q_deg[5]));
  }
  // Without dropouts the black wrist returns points from most viewpoints; 49 of these 50 when
  // this test was written. Fewer than 40 would mean the wrist search or its checks broke.
  EXPECT_GE(wrist_measured, 40);
}

// The detailed UR5 (meshes: the fit pairs points with distance fields), with Kinect v2's full
// noise and dropouts: q1-q3 measured in every frame and within 0.5 deg (measured: 0.14 deg at
// most over the paper sweep, `cylpose evaluate scenarios/paper_table1_detailed.yaml`), the wrist,
// where measured, within 5 deg (the "never a joint off by more than 5 deg"; measured 1.8).
TEST(ModelFit, FitsAMeshRobotThroughKinectNoise) {
  const robots::KinematicModel detailed(
      robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5_detailed")));
  const MethodEstimator fit(Method::kModelFit, Implementation::kFast, &detailed);
  simulator::SimulatorOptions options;
  options.seed = 9;
  options.threads = 2;
  simulator::Simulator sim(detailed, simulator::PaperRig(simulator::KinectV2Sensor()), options);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> q1(-90, 90), q2(-170, -10), q3(-90, 90);
  int wrist = 0;
  for (int f = 0; f < 12; ++f) {
    Eigen::VectorXd q(6);
    q << DegToRad(q1(rng)), DegToRad(q2(rng)), DegToRad(q3(rng)), DegToRad(-90), 0, 0;
    const JointEstimate e = fit.Estimate(sim.Render(f, q, {}).observation);
    for (int j = 0; j < 5; ++j) {
      if (j < 3) {
        ASSERT_NE(e.status[j], JointStatus::kUnmeasurable) << "frame " << f << ": " << e.note;
      }
      if (e.status[j] == JointStatus::kUnmeasurable) continue;
      EXPECT_LT(std::abs(WrappedErrorDeg(RadToDeg(q[j]), e.q_deg[j])), j < 3 ? 0.5 : 5.0)
          << "frame " << f << " q" << j + 1;
      wrist += j >= 3;
    }
  }
  EXPECT_GT(wrist, 0);  // the wrist is measured at all on meshes
}

// From 10 degrees off on every joint, the fit alone finds the truth again (noise-free), or says
// it has not: a start this far off sometimes ends in a minimum that trades the joints for the
// cameras, which the fit refuses as corrections beyond the calibration's uncertainty (over 60
// frames each of seeds 5 and 6: 8 of 120 refused with tessellated cylinders, 10 of 120 with the
// exact ones; here 1 of these 10). Every answer within 0.1 deg; at least 8 of 10 answered (at
// the refusal rate measured, about 8 %, 3 or more in 10 is a 4 % event). Not held here: past
// these 10 frames (12 and 13 of seed 5) the wrist can end 46-71 deg off and be called measured,
// before the exact shapes as after (reports/performance.md, session 33).
TEST(ModelFit, ConvergesFromTenDegreesOff) {
  const ModelFit fit(Ur5());
  const std::vector<Rendered> frames = RenderRandom(10, 5, false);
  int answered = 0;
  for (size_t f = 0; f < frames.size(); ++f) {
    const Rendered& r = frames[f];
    Eigen::VectorXd start = r.q;
    for (int j = 0; j < 6; ++j) start[j] += DegToRad((j + f) % 2 ? 10.0 : -10.0);
    const JointEstimate e = fit.FitFrom(r.observation, start);
    bool all = true;
    for (int j = 0; j < 5; ++j) {
      if (e.status[j] == JointStatus::kUnmeasurable) {
        if (j < 3) {
          EXPECT_FALSE(e.note.empty()) << "frame " << f << ": a refusal says why";
        }
        all = all && j >= 3;
        continue;
      }
      EXPECT_LT(std::abs(WrappedErrorDeg(RadToDeg(r.q[j]), e.q_deg[j])), 0.1)
          << "frame " << f << " q" << j + 1;
    }
    answered += all;
  }
  EXPECT_GE(answered, 8);
}

// A UR5 whose q1 may turn only within [-20, 20] degrees, started at q1 = 60 (outside): with the
// truth within the limits the fit comes back inside them to the truth; with the truth beyond
// them the model cannot explain the points and the fit says so rather than report the limit.
TEST(ModelFit, StaysWithinTheJointLimits) {
  robots::RobotDescription description = robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5"));
  for (robots::Joint& joint : description.joints) {
    if (joint.name == "shoulder_pan_joint") {
      joint.lower_rad = DegToRad(-20);
      joint.upper_rad = DegToRad(20);
    }
  }
  const robots::KinematicModel narrow(description);
  const ModelFit fit(narrow);
  simulator::Simulator sim =
      cylpose::testing::PaperRigSimulator(false, simulator::SimulatorOptions{}.seed);
  for (const double truth_deg : {10.0, 35.0}) {
    Eigen::VectorXd q(6);
    q << DegToRad(truth_deg), DegToRad(-90), DegToRad(30), DegToRad(-90), 0, 0;
    const Observation observation = sim.Render(0, q, {}).observation;
    Eigen::VectorXd start = q;
    start[0] = DegToRad(60);  // the arm cannot take this
    const JointEstimate e = fit.FitFrom(observation, start);
    if (truth_deg > 20) {
      for (int j = 0; j < 6; ++j) EXPECT_EQ(e.status[j], JointStatus::kUnmeasurable);
      EXPECT_THAT(e.note, ::testing::HasSubstr("points with their link"));
      continue;
    }
    ASSERT_EQ(e.status[0], JointStatus::kMeasured) << e.note;
    EXPECT_LE(e.q_deg[0], 20 + 1e-9);
    EXPECT_NEAR(e.q_deg[0], truth_deg, 0.1);
  }
}

TEST(ModelFit, AnEmptyObservationMeasuresNothingAndSaysWhy) {
  const ModelFit fit(Ur5());
  const JointEstimate e = fit.Estimate(Observation{});
  EXPECT_EQ(e.num_joints, 6);
  for (int j = 0; j < 6; ++j) {
    EXPECT_EQ(e.status[j], JointStatus::kUnmeasurable);
    EXPECT_TRUE(std::isnan(e.q_deg[j]));
  }
  EXPECT_THAT(e.note, ::testing::HasSubstr("no start"));
}

// Ten million blue points in the workspace (one colour: links 3 and 5 are missing), fitted from
// the rest posture: no throw, bounded memory (the points are decimated as they are collected),
// and nothing it cannot determine comes back measured: q3 needs link 5 or the wrist.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif

// The process's peak resident set so far (getrusage's high-water mark).
long PeakRssKb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

TEST(ModelFit, AHostileCloudIsFittedInBoundedMemory) {
  auto cloud = std::make_shared<CloudXYZRGB>();
  cloud->resize(10000000);
  for (size_t i = 0; i < cloud->size(); ++i) {
    const double a = 2 * kPi * static_cast<double>(i % 997) / 997;
    pcl::PointXYZRGB& p = (*cloud)[i];
    p.x = static_cast<float>(-0.2 + 0.4 * static_cast<double>(i) / 1e7);
    p.y = static_cast<float>(0.06 * std::cos(a));
    p.z = static_cast<float>(0.3 + 0.06 * std::sin(a));
    p.r = 25;
    p.g = 56;
    p.b = 204;
  }
  Observation o;
  View view;
  view.cloud = cloud;
  o.views.push_back(view);
  const ModelFit fit(Ur5());
  JointEstimate e;
  // The cloud itself is 320 MB (10 M points of 32 bytes), all touched above, so the high-water
  // mark already holds it; what the fit adds is its own. It keeps at most 4,000 points per paint
  // and 1,500 unpainted (ModelFitOptions), about 0.1 MB of fit points; measured growth 28.9 MB
  // (run alone, 5 runs within 0.2 MB): about 3 bytes of per-point bookkeeping; Collect also
  // keeps the painted returns in the box for the start, up to fast::Crop::kMaxReturns (2.5 MB)
  // before it gives up on them. 64 MB bounds that; a fit that gathered every painted point before
  // thinning (10 M x 40-odd bytes) would add 400 MB and fail, as would a crop without its bound
  // (290 MB measured).
  const long before_kb = PeakRssKb();
  ASSERT_NO_THROW(e = fit.FitFrom(o, cylpose::testing::Posture(0, -90, 0)));
  const long grown_kb = PeakRssKb() - before_kb;
  std::printf("peak RSS grew by %ld kB during the fit\n", grown_kb);
  // Under AddressSanitizer freed memory stays resident in its quarantine (256 MB by default),
  // so the high-water mark measures the allocator, not the fit: the release build checks it.
  if (!kAddressSanitizer) {
    EXPECT_LT(grown_kb, 64 * 1024);
  }
  for (int j = 0; j < 6; ++j) {
    if (e.status[j] == JointStatus::kUnmeasurable) {
      EXPECT_TRUE(std::isnan(e.q_deg[j]));
    } else {
      EXPECT_TRUE(std::isfinite(e.q_deg[j]));
    }
  }
  EXPECT_EQ(e.status[2], JointStatus::kUnmeasurable) << e.note;
}

TEST(ModelFit, RefusesAModelWithoutSixJointsAndBadOptions) {
  robots::RobotDescription description = robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5"));
  for (robots::Joint& joint : description.joints) {
    if (joint.name == "wrist_3_joint") joint.type = robots::JointType::kFixed;
  }
  const robots::KinematicModel five(description);
  EXPECT_THROW(ModelFit{five}, InputError);
  ModelFitOptions bad;
  bad.gates_m = {};
  EXPECT_THROW((ModelFit{Ur5(), bad}), InputError);
  EXPECT_THROW(MethodEstimator(Method::kModelFit, Implementation::kFast, nullptr), InputError);
}

}  // namespace
}  // namespace cylpose::estimator
