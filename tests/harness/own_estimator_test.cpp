// Your own estimator through the harness (harness/own_estimator.h): scored exactly as a built-in
// method is, its defects named with the frame instead of a crash or a silent row, and the
// relative speed gate (Gate::speedup_vs) that fails on an estimator slowed on purpose.
#include "harness/own_estimator.h"

#include <cmath>
#include <fstream>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "estimator/estimator.h"
#include "harness/evaluate.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"
#include "tests/support/temp_dir.h"

namespace cylpose::harness {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path kSmoke = fs::path(CYLPOSE_SOURCE_DIR) / "scenarios" / "smoke.yaml";

// The smoke scenario's robot, which the built-in methods take their dimensions from.
const robots::KinematicModel& SmokeRobot() {
  static const robots::KinematicModel model(
      robots::ParseUrdfFile(scenarios::LoadScenario(kSmoke).robot_urdf));
  return model;
}

// The built-in proposed method as an own estimator, built as the harness builds it (the robot's
// dimensions, the scenario's stated calibration uncertainty): the paper's three joints, angles
// only.
OwnEstimator ProposedAsOwn(const std::string& name, int repeats = 1) {
  const auto& u = scenarios::LoadScenario(kSmoke).calibration_uncertainty;
  auto proposed = std::make_shared<const estimator::MethodEstimator>(
      estimator::Method::kProposed, estimator::Implementation::kFast, &SmokeRobot(), "test",
      estimator::CameraRefinement{u.refine, u.rotation_deg, 1e3 * u.translation_m});
  OwnEstimator own;
  own.name = name;
  own.identity = "proposed x" + std::to_string(repeats);
  own.estimate = [proposed, repeats](const Observation& o, int) {
    JointEstimate e;
    for (int r = 0; r < repeats; ++r) e = proposed->Estimate(o);  // repeats > 1: slowed on purpose
    return e.q_deg;
  };
  return own;
}

std::string ErrorOf(const scenarios::Scenario& s, const EvaluateOptions& o) {
  try {
    Evaluate(s, o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// The first `frames` smoke frames into a fresh folder: proposed, then the own estimators.
EvaluateOptions BesideProposed(int frames, std::vector<OwnEstimator> own) {
  EvaluateOptions o;
  o.out_dir = testing::TestDir() / "out";
  o.max_frames = frames;
  o.methods = {"proposed"};
  o.own = std::move(own);
  return o;
}

TEST(OwnEstimator, IsScoredExactlyAsTheBuiltInMethodItWraps) {
  const EvaluateOptions o = BesideProposed(4, {ProposedAsOwn("mine")});
  const EvaluateOutcome out = Evaluate(scenarios::LoadScenario(kSmoke), o);
  ASSERT_EQ(out.result.summaries.count("mine"), 1u);
  const reports::MethodSummary &a = out.result.summaries.at("proposed"),
                               &b = out.result.summaries.at("mine");
  // The same angles through the same scoring: equal to the last bit, not approximately.
  for (int j = 0; j < kPaperJoints; ++j) {
    EXPECT_EQ(a.joints[j].mae_deg, b.joints[j].mae_deg) << j;
    EXPECT_EQ(a.joints[j].measured + a.joints[j].compensated, b.joints[j].measured) << j;
  }
  EXPECT_EQ(b.all.unmeasurable, a.all.unmeasurable);
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(o.out_dir / "summary.json"));
  EXPECT_TRUE(j["methods"].contains("mine"));
}

TEST(OwnEstimator, NaNIsUnmeasurableAndDefectsNameTheEstimatorAndTheFrame) {
  const fs::path dir = testing::TestDir();
  const scenarios::Scenario s = scenarios::LoadScenario(kSmoke);
  EvaluateOptions o;
  o.out_dir = dir / "nan";
  o.max_frames = 3;
  o.scenario_methods = false;
  OwnEstimator own;
  own.name = "half";
  own.estimate = [](const Observation&, int frame) {
    JointDeg q = kNoJointDeg;
    if (frame != 1) q[0] = q[1] = q[2] = 0.0;  // frame 1: cannot tell
    return q;
  };
  o.own = {own};
  const EvaluateOutcome out = Evaluate(s, o);
  ASSERT_EQ(out.result.summaries.size(), 1u);  // only the own estimator ran
  EXPECT_EQ(out.result.summaries.at("half").all.unmeasurable, 3);
  EXPECT_EQ(out.result.summaries.at("half").all.measured, 6);

  struct Bad {
    const char* what;
    std::function<JointDeg(const Observation&, int)> estimate;
  };
  const std::vector<Bad> bad = {
      {"frame 2: threw: no model",
       [](const Observation&, int f) -> JointDeg {
         if (f == 2) throw std::runtime_error("no model");
         return {1, 2, 3, kNaN, kNaN, kNaN};
       }},
      {"frame 0: q4 given, but the estimator estimates 3 joints",
       [](const Observation&, int) -> JointDeg { return {1, 2, 3, 4, kNaN, kNaN}; }},
      {"frame 0: q2 is infinite",
       [](const Observation&, int) -> JointDeg { return {1, INFINITY, 3, kNaN, kNaN, kNaN}; }},
  };
  for (const Bad& b : bad) {
    own.estimate = b.estimate;
    o.own = {own};
    o.out_dir = dir / "bad";
    o.threads = 1;
    EXPECT_THAT(ErrorOf(s, o), HasSubstr(std::string("estimator 'half': ") + b.what));
    EXPECT_FALSE(fs::exists(o.out_dir / "summary.json")) << b.what;
  }
  for (const char* name : {"", "proposed", "a b"}) {
    own.name = name;
    o.own = {own};
    EXPECT_THAT(ErrorOf(s, o), HasSubstr("name")) << name;
  }
}

// The relative speed gate: a method timed against another on the same frames of the same run.
// The slowed estimator does sixteen times the work of the one it is compared with: its speedup
// is about 1/16, the copy's about 1 (a little more: it runs after proposed on the same frame, in
// warm caches). Both are timed frame by frame on the same worker, so a load that slows one slows
// the other, but not by the same factor: a frame preempted for a scheduler slice (a few ms, when
// ctest runs a multi-threaded test beside this one on two cores) gains the same milliseconds
// whatever its length, which pulls the ratio towards 1. With four times the work the slowed
// speedup measured 0.22 to 0.35 beside a build, and 0.63 and 0.67 beside the simulator's tests
// (session 35: the gate passed it); with sixteen, 0.048 to 0.135 there (the copy 1.11 to 3.37,
// eight runs): a proposed frame of about 1 ms would need 8 ms more delay than its slowed one's,
// in the median of sixteen frames, to reach 0.6. Only the verdicts are asserted: the ratios
// themselves are timings, reported as test properties (--gtest_output=xml).
TEST(SpeedupGate, FailsOnAnEstimatorSlowedOnPurposeAndPassesOnItsCopy) {
  EvaluateOptions o = BesideProposed(16, {ProposedAsOwn("copy"), ProposedAsOwn("slowed", 16)});
  for (const char* m : {"copy", "slowed"}) {
    o.gates.push_back({std::string(m) + " speed", m, "speedup", ">=", 0.6, "proposed"});
  }
  const EvaluateOutcome out = Evaluate(scenarios::LoadScenario(kSmoke), o);
  std::map<std::string, reports::GateResult> gates;
  for (const reports::GateResult& g : out.result.gates) gates[g.gate.name] = g;
  ASSERT_EQ(gates.count("copy speed"), 1u);
  // In --gtest_output=xml, for the ratios behind the verdicts.
  RecordProperty("copy_speedup", std::to_string(gates["copy speed"].value));
  RecordProperty("slowed_speedup", std::to_string(gates["slowed speed"].value));
  EXPECT_TRUE(gates["copy speed"].passed) << gates["copy speed"].value;
  EXPECT_FALSE(gates["slowed speed"].passed) << gates["slowed speed"].value;
}

}  // namespace
}  // namespace cylpose::harness
