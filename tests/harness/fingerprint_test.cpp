#include "harness/fingerprint.h"

#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/files.h"
#include "reports/run_identity.h"
#include "robots/urdf.h"
#include "tests/support/temp_dir.h"

namespace cylpose::harness {
namespace {
namespace fs = std::filesystem;

// Two scenarios that differ in one key, and the path of the description where they must differ.
struct KeyChange {
  std::string key;   // as the scenario's "unknown key" message lists it, e.g. "rig.noise.lateral"
  std::string a, b;  // scenario text after "include: base.yaml"
  std::string differs;
};

const char* kBase = R"(name: fp
seed: 1
postures:
  - list: [[0, -90, 0, -90, 0, 0], [10, -80, 5, -90, 0, 0]]
methods: [original, proposed]
)";

const char* kCamera = "{name: c, position_m: [1.5, 0, 0.5], look_at_m: [0, 0, 0.3]";

std::vector<KeyChange> KeyChanges() {
  const std::string cam = kCamera;
  auto camera = [&](const std::string& extra) { return "rig: {cameras: [" + cam + extra + "}]}"; };
  auto noise = [](const std::string& kv) { return "rig: {noise: {" + kv + "}}"; };
  auto colour = [](const std::string& kv) { return "rig: {colour: {" + kv + "}}"; };
  return {
      {"name", "name: a", "name: b", "scenario"},
      {"robot", "", "robot: changed.urdf", "robot"},
      {"seed", "seed: 1", "seed: 2", "seed"},
      {"postures", "", "postures: [{sweep: {joint: 2, from_deg: 0, to_deg: 1, step_deg: 1}}]",
       "postures_fnv1a"},
      {"methods", "methods: [original, proposed]", "methods: [proposed, original]", "methods"},
      {"rig.sensor", "rig: {sensor: kinect_v2}", "rig: {sensor: kinect_v1}", "rig.cameras[0]"},
      {"rig.preset", camera(""), "rig: {preset: paper}", "rig.cameras[0]"},
      {"rig.cameras", "rig: {preset: paper}", camera(""), "rig.cameras[0]"},
      {"rig.cameras[0].name", camera(""), "rig: {cameras: [{name: d" + cam.substr(8) + "}]}",
       "rig.cameras[0].name"},
      {"rig.cameras[0].position_m", camera(""),
       "rig: {cameras: [{name: c, position_m: [1.5, 0, 0.6], look_at_m: [0, 0, 0.3]}]}",
       "rig.cameras[0].X_BC"},
      {"rig.cameras[0].look_at_m", camera(""),
       "rig: {cameras: [{name: c, position_m: [1.5, 0, 0.5], look_at_m: [0, 0, 0.2]}]}",
       "rig.cameras[0].X_BC"},
      {"rig.cameras[0].X_BC", camera(""),
       "rig: {cameras: [{name: c, X_BC: [1,0,0,0, 0,1,0,0, 0,0,1,-2, 0,0,0,1]}]}",
       "rig.cameras[0].X_BC"},
      {"rig.cameras[0].fx_px", camera(""), camera(", fx_px: 366"), "rig.cameras[0].sensor"},
      {"rig.cameras[0].fy_px", camera(""), camera(", fy_px: 366"), "rig.cameras[0].sensor"},
      {"rig.cameras[0].cx_px", camera(""), camera(", cx_px: 250"), "rig.cameras[0].sensor"},
      {"rig.cameras[0].cy_px", camera(""), camera(", cy_px: 200"), "rig.cameras[0].sensor"},
      {"rig.cameras[0].width_px", camera(""), camera(", width_px: 500"), "rig.cameras[0].sensor"},
      {"rig.cameras[0].height_px", camera(""), camera(", height_px: 400"), "rig.cameras[0].sensor"},
      {"rig.noise.axial", noise("axial: kinect_v2"), noise("axial: kinect_v1"),
       "rig.cameras[0].sensor.noise.axial"},
      {"rig.noise.axial_scale", "", noise("axial_scale: 1.5"),
       "rig.cameras[0].sensor.noise.axial_scale"},
      {"rig.noise.lateral", "", noise("lateral: false"), "rig.cameras[0].sensor.noise.lateral"},
      {"rig.noise.flying_pixels", "", noise("flying_pixels: false"),
       "rig.cameras[0].sensor.noise.flying_pixels"},
      {"rig.noise.flying_edge_m", "", noise("flying_edge_m: 0.04"),
       "rig.cameras[0].sensor.noise.flying_edge_m"},
      {"rig.noise.flying_probability", "", noise("flying_probability: 0.4"),
       "rig.cameras[0].sensor.noise.flying_probability"},
      {"rig.noise.dropouts", "", noise("dropouts: false"), "rig.cameras[0].sensor.noise.dropouts"},
      {"rig.noise.amplitude_threshold", "", noise("amplitude_threshold: 0.03"),
       "rig.cameras[0].sensor.noise.amplitude_threshold"},
      {"rig.noise.amplitude_noise", "", noise("amplitude_noise: 0.3"),
       "rig.cameras[0].sensor.noise.amplitude_noise"},
      {"rig.noise.colour_sigma", "", noise("colour_sigma: 2"),
       "rig.cameras[0].sensor.noise.colour_sigma"},
      {"rig.noise.quantise", "", noise("quantise: false"), "rig.cameras[0].sensor.noise.quantise"},
      {"rig.noise.multipath", "", noise("multipath: true"),
       "rig.cameras[0].sensor.noise.multipath"},
      {"rig.noise.multipath_scale", noise("multipath: true"),
       noise("multipath: true, multipath_scale: 2"), "rig.cameras[0].sensor.noise.multipath_scale"},
      {"rig.colour.registration", "", colour("registration: true"), "rig.cameras[0].sensor.colour"},
      {"rig.colour.specular", "", colour("specular: true"), "rig.cameras[0].sensor.colour"},
      {"rig.colour.shadows", "", colour("shadows: true"), "rig.cameras[0].sensor.colour"},
      {"rig.colour.exposure", "", colour("exposure: true"), "rig.cameras[0].sensor.colour"},
      {"rig.colour.paint_variation", "", colour("paint_variation: true"),
       "rig.cameras[0].sensor.colour"},
      {"rig.colour.baseline_m", colour("registration: true"),
       colour("registration: true, baseline_m: 0.06"), "rig.cameras[0].sensor.colour.baseline_m"},
      {"rig.colour.registration_error_px", colour("registration: true"),
       colour("registration: true, registration_error_px: 2"),
       "rig.cameras[0].sensor.colour.registration_error_px"},
      {"rig.colour.specular_reflectance", colour("specular: true"),
       colour("specular: true, specular_reflectance: 0.05"),
       "rig.cameras[0].sensor.colour.specular_reflectance"},
      {"rig.colour.shininess", colour("specular: true"), colour("specular: true, shininess: 50"),
       "rig.cameras[0].sensor.colour.shininess"},
      {"rig.colour.exposure_sigma", colour("exposure: true"),
       colour("exposure: true, exposure_sigma: 0.2"),
       "rig.cameras[0].sensor.colour.exposure_sigma"},
      {"rig.colour.white_balance_sigma", colour("exposure: true"),
       colour("exposure: true, white_balance_sigma: 0.05"),
       "rig.cameras[0].sensor.colour.white_balance_sigma"},
      {"rig.colour.paint_sigma", colour("paint_variation: true"),
       colour("paint_variation: true, paint_sigma: 0.2"),
       "rig.cameras[0].sensor.colour.paint_sigma"},
      {"rig.colour.paint_scale_m", colour("paint_variation: true"),
       colour("paint_variation: true, paint_scale_m: 0.05"),
       "rig.cameras[0].sensor.colour.paint_scale_m"},
      {"scene.floor", "", "scene: {floor: false}", "scene.floor"},
      {"scene.floor_z_m", "", "scene: {floor_z_m: -0.8}", "scene.floor_z_m"},
      {"scene.operator", "", "scene: {operator: {path: [[1, 1, 0]]}}", "scene.operator"},
      {"scene.occluders", "",
       "scene: {occluders: [{kind: box, size_m: [0.2, 0.2, 1], position_m: [1, 1, -0.7]}]}",
       "scene.occluders"},
      {"occlusion", "", "occlusion: {link: 3, visible_fraction: [0.2, 0.6]}", "occlusion"},
      {"occlusion.link", "occlusion: {link: 3, visible_fraction: [0.2, 0.6]}",
       "occlusion: {link: 5, visible_fraction: [0.2, 0.6]}", "occlusion[0].link"},
      {"occlusion.visible_fraction", "occlusion: {link: 3, visible_fraction: [0.2, 0.6]}",
       "occlusion: {link: 3, visible_fraction: [0.2, 0.7]}", "occlusion[0].visible_fraction"},
      {"occlusion.occluded_fraction", "occlusion: {link: 3, visible_fraction: [0.2, 0.6]}",
       "occlusion: {link: 3, occluded_fraction: [0.2, 0.6]}", "occlusion[0]"},
      {"occlusion.occluders", "occlusion: {link: 3, visible_fraction: [0.2, 0.6]}",
       "occlusion: {link: 3, visible_fraction: [0.2, 0.6], occluders: [box]}",
       "occlusion[0].occluders"},
      {"occlusion.confusers", "occlusion: {link: 3, visible_fraction: [0.2, 0.6]}",
       "occlusion: {link: 3, visible_fraction: [0.2, 0.6], confusers: 0.5}",
       "occlusion[0].confusers"},
      {"occlusion.seed", "occlusion: {link: 3, visible_fraction: [0.2, 0.6], seed: 1}",
       "occlusion: {link: 3, visible_fraction: [0.2, 0.6], seed: 2}", "occlusion[0].seed"},
      {"occlusion.max_tries", "occlusion: {link: 3, visible_fraction: [0.2, 0.6]}",
       "occlusion: {link: 3, visible_fraction: [0.2, 0.6], max_tries: 10}",
       "occlusion[0].max_tries"},
      {"occlusion.unreachable", "occlusion: {link: 3, visible_fraction: [0.2, 0.6]}",
       "occlusion: {link: 3, visible_fraction: [0.2, 0.6], unreachable: next}",
       "occlusion[0].unreachable"},
      {"scene.operator.height_m", "scene: {operator: {path: [[1, 1, 0]]}}",
       "scene: {operator: {height_m: 1.6, path: [[1, 1, 0]]}}", "scene.operator.height_m"},
      {"scene.operator.path", "scene: {operator: {path: [[1, 1, 0]]}}",
       "scene: {operator: {path: [[1, 1, 10]]}}", "scene.operator.path"},
      {"calibration_error.rotation_deg", "", "calibration_error: {rotation_deg: 0.5}",
       "calibration_error.rotation_deg"},
      {"calibration_error.translation_m", "", "calibration_error: {translation_m: 0.005}",
       "calibration_error.translation_m"},
      {"calibration_uncertainty.rotation_deg", "", "calibration_uncertainty: {rotation_deg: 2}",
       "calibration_uncertainty.rotation_deg"},
      {"calibration_uncertainty.translation_m", "",
       "calibration_uncertainty: {translation_m: 0.02}", "calibration_uncertainty.translation_m"},
      {"calibration_uncertainty.refine", "", "calibration_uncertainty: {refine: false}",
       "calibration_uncertainty.refine"},
  };
}

// Keys that change no errors.csv row: how a file is put together, and the gates (judged on the
// rows after the run, so changing one and resuming is correct).
const std::set<std::string> kNotInTheRun{"include",
                                         "gates",
                                         "rig",
                                         "scene",
                                         "rig.noise",
                                         "rig.colour",
                                         "calibration_error",
                                         "calibration_uncertainty"};

class RunDescriptionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TestDir();
    std::ofstream(dir_ / "base.yaml") << kBase;
    // The same robot with one byte more: only its content differs.
    std::ofstream(dir_ / "changed.urdf")
        << ReadFileBytes(robots::ShippedUrdfPath("ur5")) << "<!-- changed -->\n";
    fs::copy_file(robots::ShippedUrdfPath("ur5"), dir_ / "same.urdf");
  }

  std::string Describe(const std::string& text, const std::string& file) {
    std::ofstream(dir_ / file) << "include: base.yaml\n" << text << "\n";
    const scenarios::Scenario s = scenarios::LoadScenario(dir_ / file);
    const robots::RobotDescription robot = robots::ParseUrdfFile(s.robot_urdf);
    return RunDescription(s, robot, s.num_frames(), s.methods, "fast");
  }

  // The keys a scenario map allows, read from the loader's own "unknown key" message, so that a
  // key added to the loader without a row here fails this test.
  std::set<std::string> AllowedKeys(const std::string& map_yaml, const std::string& prefix) {
    std::ofstream(dir_ / "probe.yaml") << map_yaml;
    try {
      scenarios::LoadScenario(dir_ / "probe.yaml");
    } catch (const InputError& e) {
      // (Not std::regex: GCC 12's -Wmaybe-uninitialized trips inside it in the asan build.)
      const std::string what = e.what(), marker = "expected one of: ";
      const size_t from = what.find(marker), to = what.find(')', from);
      if (from != std::string::npos && to != std::string::npos) {
        std::set<std::string> keys;
        std::stringstream list(what.substr(from + marker.size(), to - from - marker.size()));
        for (std::string k; std::getline(list, k, ',');) {
          keys.insert(prefix + k.substr(k.find_first_not_of(' ')));
        }
        return keys;
      }
      ADD_FAILURE() << "no key list in: " << what;
    }
    return {};
  }

  fs::path dir_;
};

TEST_F(RunDescriptionTest, EveryScenarioKeyThatChangesARowChangesTheDescriptionWhereItSays) {
  for (const KeyChange& c : KeyChanges()) {
    const std::string a = Describe(c.a, "a.yaml"), b = Describe(c.b, "b.yaml");
    const reports::JsonDifference d = reports::FirstJsonDifference(a, b);
    // A description that left the key out would give no difference; one that put it in the
    // wrong place, another path.
    EXPECT_TRUE(d.differs) << c.key;
    EXPECT_EQ(d.path.rfind(c.differs, 0), 0u) << c.key << ": " << d.Describe();
  }
}

TEST_F(RunDescriptionTest, ListsEveryKeyTheLoaderAccepts) {
  std::set<std::string> allowed = AllowedKeys("bogus: 1\n", "");
  for (const auto& [yaml, prefix] : std::vector<std::pair<std::string, std::string>>{
           {"rig: {bogus: 1}\n", "rig."},
           {"rig: {noise: {bogus: 1}}\n", "rig.noise."},
           {"rig: {colour: {bogus: 1}}\n", "rig.colour."},
           {"rig: {cameras: [{bogus: 1}]}\n", "rig.cameras[0]."},
           {"scene: {bogus: 1}\n", "scene."},
           {"scene: {operator: {bogus: 1}}\n", "scene.operator."},
           {"occlusion: {bogus: 1}\n", "occlusion."},
           {"calibration_error: {bogus: 1}\n", "calibration_error."},
           {"calibration_uncertainty: {bogus: 1}\n", "calibration_uncertainty."}}) {
    const std::set<std::string> keys = AllowedKeys(yaml, prefix);
    EXPECT_FALSE(keys.empty()) << yaml;
    allowed.insert(keys.begin(), keys.end());
  }
  std::set<std::string> covered = kNotInTheRun;
  for (const KeyChange& c : KeyChanges()) covered.insert(c.key);
  for (const std::string& key : allowed) {
    EXPECT_TRUE(covered.count(key)) << key << " is a scenario key without a KeyChange row";
  }
}

TEST_F(RunDescriptionTest, IsAFunctionOfWhatTheRunEvaluatesOnly) {
  const std::string base = Describe("", "a.yaml");
  EXPECT_EQ(base, Describe("", "b.yaml"));  // another file of the same content
  // The same robot's bytes in another file (another checkout): the same run.
  EXPECT_EQ(base, Describe("robot: same.urdf", "c.yaml"));
  // Gates do not change a row.
  EXPECT_EQ(base, Describe("gates: [{name: g, method: proposed, metric: q1.mae_deg, op: \"<\", "
                           "threshold: 1}]",
                           "d.yaml"));
  const scenarios::Scenario s = scenarios::LoadScenario(dir_ / "a.yaml");
  const robots::RobotDescription robot = robots::ParseUrdfFile(s.robot_urdf);
  const std::vector<std::string> methods{"original", "proposed"};
  EXPECT_EQ(reports::FirstJsonDifference(base, RunDescription(s, robot, 1, methods, "fast")).path,
            "frames");
  EXPECT_EQ(reports::FirstJsonDifference(base, RunDescription(s, robot, 2, methods, "pcl")).path,
            "implementation");
}

TEST(RunFingerprint, AddsTheShardToTheDescription) {
  const std::string d = R"({"a":1})";
  EXPECT_EQ(RunFingerprint(d, {}), R"({"a":1,"shard":"0/1"})");
  EXPECT_EQ(
      reports::FirstJsonDifference(RunFingerprint(d, {}), RunFingerprint(d, {1, 2})).Describe(),
      R"(shard is "0/1", not "1/2")");
}

TEST(BuildId, IsTheSameWithinAProcessAndHexadecimal) {
  const std::string id = BuildId();
  EXPECT_EQ(id, BuildId());
  EXPECT_EQ(id.size(), 16u);
  EXPECT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos) << id;
  // FNV-1a's offset basis is what no build id at all would give.
  EXPECT_NE(id, "cbf29ce484222325");
}

}  // namespace
}  // namespace cylpose::harness
