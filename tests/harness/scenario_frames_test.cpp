#include "harness/scenario_frames.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"

namespace cylpose::harness {
namespace {

scenarios::Scenario Smoke() {
  return scenarios::LoadScenario(std::string(CYLPOSE_SOURCE_DIR) + "/scenarios/smoke.yaml");
}

TEST(SimulatorOptionsFor, CarriesTheScenariosSeedAndSceneAndRefusesNoThreads) {
  const scenarios::Scenario s = Smoke();
  const simulator::SimulatorOptions o = SimulatorOptionsFor(s, 3);
  EXPECT_EQ(o.seed, s.seed);
  EXPECT_EQ(o.threads, 3);
  EXPECT_EQ(o.scene.floor, s.scene.floor);
  EXPECT_THROW(SimulatorOptionsFor(s, 0), InputError);
}

TEST(FramesToRun, IsTheLimitWhenItIsSmaller) {
  const scenarios::Scenario s = Smoke();  // 20 frames
  EXPECT_EQ(FramesToRun(s, 0), 20);
  EXPECT_EQ(FramesToRun(s, 5), 5);
  EXPECT_EQ(FramesToRun(s, 500), 20);
}

TEST(TruthDeg, ConvertsTheRobotsJointsAndLeavesTheRestNaN) {
  simulator::RenderedFrame frame;
  frame.truth.q_rad = Eigen::VectorXd::Constant(2, M_PI / 2);
  const JointDeg q = TruthDeg(frame);
  EXPECT_DOUBLE_EQ(q[0], 90);
  EXPECT_DOUBLE_EQ(q[1], 90);
  for (int j = 2; j < kMaxJoints; ++j) EXPECT_TRUE(std::isnan(q[j])) << j;
}

}  // namespace
}  // namespace cylpose::harness
