#include "scenarios/scenario.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/units.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"
#include "tests/support/temp_dir.h"

namespace cylpose::scenarios {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TestDir;

const fs::path kShipped = fs::path(CYLPOSE_SOURCE_DIR) / "scenarios";

TEST(Scenario, PaperTableOneHasTheThreeSweeps) {
  const Scenario s = LoadScenario(kShipped / "paper_table1.yaml");
  EXPECT_EQ(s.name, "paper_table1");
  ASSERT_EQ(s.num_frames(), 543);
  EXPECT_NEAR(RadToDeg(s.postures_rad[0][0]), -90, 1e-12);
  EXPECT_NEAR(RadToDeg(s.postures_rad[180][0]), 90, 1e-12);
  EXPECT_NEAR(RadToDeg(s.postures_rad[181][1]), -180, 1e-12);
  EXPECT_NEAR(RadToDeg(s.postures_rad[361][1]), 0, 1e-12);
  EXPECT_NEAR(RadToDeg(s.postures_rad[542][2]), 90, 1e-12);
  EXPECT_NEAR(RadToDeg(s.postures_rad[542][1]), -90, 1e-12);  // the rest pose
  ASSERT_EQ(s.rig.cameras.size(), 2u);
  EXPECT_EQ(s.methods, (std::vector<std::string>{"original", "proposed"}));
  EXPECT_TRUE(s.OccludersAt(0).empty());
}

TEST(Scenario, AVariantIncludesAndOverridesInAFewLines) {
  const Scenario v1 = LoadScenario(kShipped / "kinect_v1.yaml");
  EXPECT_EQ(v1.name, "kinect_v1");
  EXPECT_EQ(v1.num_frames(), 543);
  for (const auto& c : v1.rig.cameras) {
    EXPECT_EQ(c.sensor.name, "kinect_v1");
    EXPECT_EQ(c.sensor.intrinsics.width_px, 640);
  }
  // The poses are the paper rig's still.
  EXPECT_EQ(v1.rig.cameras[0].X_BC.matrix(), simulator::PaperRig().cameras[0].X_BC.matrix());
  const Scenario cal = LoadScenario(kShipped / "calibration_error.yaml");
  EXPECT_EQ(cal.calibration_error.rotation_deg, 1.0);
  EXPECT_EQ(cal.calibration_error.translation_m, 0.01);
  EXPECT_EQ(cal.seed, LoadScenario(kShipped / "paper_table1.yaml").seed);
}

TEST(Scenario, SmokeHasAnOperatorWalkingPast) {
  const Scenario s = LoadScenario(kShipped / "smoke.yaml");
  EXPECT_EQ(s.num_frames(), 20);
  EXPECT_EQ(s.gates.size(), 4u);
  const auto first = s.OccludersAt(0), last = s.OccludersAt(19);
  ASSERT_FALSE(first.empty());
  // The torso goes from x = -0.9 to x = 0.9 over the frames.
  EXPECT_NEAR(first[0].X_BO.translation().x(), -0.9, 1e-9);
  EXPECT_NEAR(last[0].X_BO.translation().x(), 0.9, 1e-9);
  for (const Eigen::VectorXd& q : s.postures_rad) {
    EXPECT_GE(RadToDeg(q[1]), -180);
    EXPECT_LE(RadToDeg(q[1]), 0);
  }
}

std::string ErrorOf(const std::string& yaml, const std::string& extra_name = "",
                    const std::string& extra_yaml = "") {
  const fs::path dir = TestDir();
  std::ofstream(dir / "s.yaml") << yaml;
  if (!extra_name.empty()) std::ofstream(dir / extra_name) << extra_yaml;
  try {
    LoadScenario(dir / "s.yaml");
  } catch (const InputError& e) {
    std::string m = e.what();
    const std::string prefix = dir.string() + "/";
    for (size_t at; (at = m.find(prefix)) != std::string::npos;) m.erase(at, prefix.size());
    return m;
  }
  return "no error";
}

const char* kPostures = "postures:\n  - list: [[0, -90, 0, -90, 0, 0]]\n";

TEST(Scenario, EveryMistakeIsNamedWithFileLineAndField) {
  struct Case {
    std::string yaml, message;
  };
  const std::vector<Case> cases = {
      {std::string(kPostures) + "colour: red\n", "s.yaml:3: colour: unknown key"},
      {"name: [1\n", "s.yaml:2: not valid YAML"},
      {"name: x\n", "s.yaml: postures: no postures given"},
      {"postures:\n  - list: [[0, -90, 0]]\n",
       "s.yaml:2: postures[0].list[0]: must be a list of 6 numbers"},
      {"postures:\n  - sweep: {joint: 7, from_deg: 0, to_deg: 1, step_deg: 1}\n",
       "s.yaml:2: postures[0].sweep.joint: must be 1 to 6"},
      {"postures:\n  - sweep: {joint: 1, from_deg: 0, to_deg: 1, step_deg: 0}\n",
       "s.yaml:2: postures[0].sweep.step_deg: must be > 0"},
      {"postures:\n  - sweep: {joint: 1, from_deg: abc, to_deg: 1, step_deg: 1}\n",
       "postures[0].sweep.from_deg: must be a number, got 'abc'"},
      {"postures:\n  - random: {count: 5, min_deg: [0,0,0,0,0,0], max_deg: [1,1,-1,1,1,1]}\n",
       "postures[0].random.max_deg: must be >= min_deg on every joint"},
      {std::string(kPostures) + "rig:\n  cameras:\n    - {name: a, position_m: [0, -1, 0.5], "
                                "look_at_m: [0, 0, 0.3], fx_px: -5}\n",
       "s.yaml:5: rig.cameras[0].fx_px: must be > 0"},
      {std::string(kPostures) +
           "rig:\n  cameras:\n    - {name: a, position_m: [0, -1, 0.5], look_at_m: [0, 0, 0.3]}\n"
           "    - {name: a, position_m: [1, -1, 0.5], look_at_m: [0, 0, 0.3]}\n",
       "s.yaml: cameras[1].name: duplicate camera name 'a'"},
      {std::string(kPostures) +
           "rig:\n  cameras:\n    - {name: a, X_BC: [1,0,0,0, 0,1,0,0, 0,0,2,0, 0,0,0,1]}\n",
       "rig.cameras[0].X_BC: is not a rigid transform"},
      {std::string(kPostures) + "rig: {sensor: realsense}\n",
       "s.yaml:3: rig.sensor: unknown sensor model 'realsense'"},
      {std::string(kPostures) + "rig: {noise: {axial: kinect_v3}}\n",
       "rig.noise.axial: unknown noise model 'kinect_v3'"},
      {std::string(kPostures) + "rig: {noise: {flying_probability: 2}}\n",
       "s.yaml:3: rig.noise.flying_probability: must be in [0"},
      {std::string(kPostures) + "rig: {preset: lab}\n", "rig.preset: unknown preset"},
      {std::string(kPostures) + "methods: [original, magic]\n",
       "s.yaml:3: methods[1]: unknown method 'magic'"},
      {std::string(kPostures) +
           "gates: [{name: g, method: proposed, metric: q1.mae_deg, op: '=', threshold: 1}]\n",
       "gates[0].op: must be <=, <, >= or >"},
      {std::string(kPostures) + "methods: [original]\ngates: [{name: g, method: proposed, metric: "
                                "q1.mae_deg, op: '<', threshold: 1}]\n",
       "gate 'g' names method 'proposed', which the scenario does not run"},
      {std::string(kPostures) + "scene: {operator: {height_m: 1.8}}\n",
       "scene.operator.path: needs a list"},
      {std::string(kPostures) + "calibration_error: {rotation_deg: -1}\n",
       "calibration_error.rotation_deg: must be in [0, 90]"},
      {std::string(kPostures) + "robot: missing.urdf\n", "s.yaml:3: robot: file not found"},
      {std::string(kPostures) + "include: nowhere.yaml\n", "nowhere.yaml: file not found"},
  };
  for (const Case& c : cases) EXPECT_THAT(ErrorOf(c.yaml), HasSubstr(c.message)) << c.yaml;
  // An error inside an included file names that file.
  EXPECT_THAT(ErrorOf("include: base.yaml\n", "base.yaml", std::string(kPostures) + "seed: -3\n"),
              HasSubstr("base.yaml:3: seed: must be 0 to"));
  // Including oneself is a cycle, not a hang.
  EXPECT_THAT(ErrorOf("include: s.yaml\n"), HasSubstr("include: nested too deeply"));
}

// The truth of the occlusion-heavy set: at least 40 % of its frames leave link 2 under 500
// visible points (the compensation threshold). All 200 frames are rendered, truth only.
TEST(Scenario, OcclusionHeavyHidesLinkTwoInAtLeastFortyPercentOfFrames) {
  const Scenario s = LoadScenario(kShipped / "occlusion_heavy.yaml");
  ASSERT_EQ(s.num_frames(), 200);
  const robots::KinematicModel robot(robots::ParseUrdfFile(s.robot_urdf));
  simulator::SimulatorOptions options;
  options.seed = s.seed;
  options.threads = 2;
  simulator::Simulator sim(robot, s.rig, options);
  simulator::RenderedFrame frame;
  int hidden = 0;
  for (int f = 0; f < s.num_frames(); ++f) {
    sim.Render(f, s.postures_rad[f], s.OccludersAt(f), &frame);
    hidden += frame.truth.links[2].visible_points < 500;
  }
  std::printf("occlusion_heavy: %d of %d frames with link 2 under 500 points\n", hidden,
              s.num_frames());
  EXPECT_GE(hidden, 0.4 * s.num_frames());
}

}  // namespace
}  // namespace cylpose::scenarios
