#include "scenarios/scenario.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/units.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"
#include "tests/support/bad_scenarios.h"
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
  EXPECT_EQ(s.methods, (std::vector<std::string>{"original", "proposed", "model_fit"}));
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

// The sweep's fifteen bands, links 2, 3 and 5 by five, in order; fixed occluders and the
// operator are absent, so every occluder of a frame comes from its target.
TEST(Scenario, TheOcclusionSweepStratifiesThreeLinksIntoFiveBands) {
  const Scenario s = LoadScenario(kShipped / "occlusion_sweep.yaml");
  EXPECT_EQ(s.num_frames(), 1000);
  ASSERT_EQ(s.occlusion.size(), 15u);
  const double edges[] = {0.0, 0.2, 0.4, 0.6, 0.8, 0.95};
  const int links[] = {2, 3, 5};
  for (int k = 0; k < 15; ++k) {
    const simulator::OcclusionTarget& t = s.occlusion[k].target;
    EXPECT_EQ(Number(t.link), links[k / 5]);
    EXPECT_EQ(t.measure, simulator::OcclusionTarget::Measure::kOccludedFraction);
    EXPECT_EQ(t.lo, edges[k % 5]);
    EXPECT_EQ(t.hi, edges[k % 5 + 1]);
    EXPECT_EQ(t.kinds.size(), 5u);  // every kind
    EXPECT_GT(t.confusers, 0);
    EXPECT_TRUE(t.next_when_unreachable);
    EXPECT_EQ(s.occlusion[k].field, "occlusion[" + std::to_string(k) + "]");
  }
  EXPECT_EQ(s.OcclusionAt(16), 1);
  EXPECT_TRUE(s.OccludersAt(0).empty());
}

// Fixed occluders stand where they are put: a box's base on position_m, a table's top at its
// height, in every frame.
TEST(Scenario, FixedOccludersStandOnTheirPosition) {
  const fs::path file = TestDir() / "s.yaml";
  std::ofstream(file)
      << testing::kOnePosture
      << "scene:\n  occluders:\n"
         "    - {kind: box, size_m: [0.2, 0.4, 1.0], position_m: [0.5, -0.6, -0.7], "
         "yaw_deg: 90, rgb: [0.1, 0.2, 0.9]}\n"
         "    - {kind: table, size_m: [1.0, 0.6], height_m: 0.75, "
         "position_m: [-0.5, -0.8, -0.7]}\n";
  const Scenario s = LoadScenario(file);
  // OccludersAt returns by value: hold the vector, not a reference into a temporary.
  const std::vector<simulator::Occluder> occluders = s.OccludersAt(0);
  ASSERT_EQ(occluders.size(), 1u + 5u);  // the box, the table's top and four legs
  const simulator::Occluder& box = occluders[0];
  EXPECT_TRUE(box.X_BO.translation().isApprox(Eigen::Vector3d(0.5, -0.6, -0.2)));
  EXPECT_NEAR(box.X_BO.linear()(1, 0), 1.0, 1e-12);  // yawed 90 degrees
  EXPECT_EQ(box.rgb, Eigen::Vector3d(0.1, 0.2, 0.9));
  const simulator::Occluder& top = occluders[1];
  EXPECT_NEAR(top.X_BO.translation().z() + top.box_size_m.z() / 2, -0.7 + 0.75, 1e-12);
}

TEST(Scenario, SmokeHasAnOperatorWalkingPast) {
  const Scenario s = LoadScenario(kShipped / "smoke.yaml");
  EXPECT_EQ(s.num_frames(), 20);
  // Accuracy and coverage of each method: four on proposed, two on original, four on model_fit.
  EXPECT_EQ(s.gates.size(), 10u);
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

TEST(Scenario, TheLabsColourIsReadForEveryCamera) {
  const fs::path dir = TestDir();
  std::ofstream(dir / "lab.yaml") << testing::kOnePosture
                                  << "rig:\n  preset: paper\n  colour: {registration: true, "
                                     "registration_error_px: 0.5, shadows: true, shininess: 50}\n";
  const Scenario lab = LoadScenario(dir / "lab.yaml");
  ASSERT_EQ(lab.rig.cameras.size(), 2u);
  for (const auto& c : lab.rig.cameras) {
    EXPECT_TRUE(c.sensor.colour.registration);
    EXPECT_EQ(c.sensor.colour.registration_error_px, 0.5);
    EXPECT_TRUE(c.sensor.colour.shadows);
    EXPECT_EQ(c.sensor.colour.shininess, 50);
    EXPECT_FALSE(c.sensor.colour.specular);  // what is not given stays off
    EXPECT_EQ(c.sensor.colour.baseline_m, 0.052);
  }
  // The shipped scenarios are the ideal world: no artefact on.
  for (const char* name : {"paper_table1.yaml", "occlusion_heavy_detailed.yaml", "ur10.yaml"}) {
    for (const auto& c : LoadScenario(kShipped / name).rig.cameras) {
      EXPECT_FALSE(c.sensor.colour.Any()) << name;
    }
  }
}

TEST(Scenario, ThePaperLabIsThePaperSweepWithEveryArtefactAtItsDefaultLevel) {
  const Scenario lab = LoadScenario(kShipped / "paper_lab.yaml");
  const Scenario ideal = LoadScenario(kShipped / "paper_table1.yaml");
  EXPECT_EQ(lab.num_frames(), ideal.num_frames());
  EXPECT_EQ(lab.seed, ideal.seed);
  EXPECT_EQ(lab.robot_urdf.filename(), "ur5_detailed.urdf");
  const simulator::ColourOptions all = simulator::ColourOptions::All();
  ASSERT_EQ(lab.rig.cameras.size(), 2u);
  for (const auto& c : lab.rig.cameras) {
    const simulator::ColourOptions& got = c.sensor.colour;
    EXPECT_TRUE(got.registration && got.specular && got.shadows && got.exposure &&
                got.paint_variation);
    // Levels as the header's sources give them, not tuned in the scenario.
    EXPECT_EQ(got.baseline_m, all.baseline_m);
    EXPECT_EQ(got.registration_error_px, all.registration_error_px);
    EXPECT_EQ(got.shininess, all.shininess);
    EXPECT_EQ(got.exposure_sigma, all.exposure_sigma);
    EXPECT_EQ(got.paint_sigma, all.paint_sigma);
    EXPECT_TRUE(c.sensor.noise.multipath);
    EXPECT_EQ(c.sensor.noise.multipath_scale, 1.0);
    EXPECT_EQ(c.sensor.noise.axial, simulator::AxialNoise::kKinectV2);
  }
  EXPECT_EQ(lab.calibration_error.rotation_deg, 0.046);
  EXPECT_EQ(lab.calibration_error.translation_m, 0.0016);
}

TEST(Scenario, EveryMistakeIsNamedWithFileLineAndField) {
  for (const testing::BadScenario& c : testing::BadScenarios()) {
    EXPECT_THAT(ErrorOf(c.yaml), HasSubstr(c.message)) << c.yaml;
  }
  // An error inside an included file names that file.
  EXPECT_THAT(ErrorOf("include: base.yaml\n", "base.yaml",
                      std::string(testing::kOnePosture) + "seed: -3\n"),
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
    hidden += frame.truth.links[PaperLink::kShoulder].visible_points < 500;
  }
  std::printf("occlusion_heavy: %d of %d frames with link 2 under 500 points\n", hidden,
              s.num_frames());
  EXPECT_GE(hidden, 0.4 * s.num_frames());
}

}  // namespace
}  // namespace cylpose::scenarios
