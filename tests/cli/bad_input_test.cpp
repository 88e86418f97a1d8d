// Bad input through the command line, one table across every reader: URDF, scenario YAML,
// cameras.json, frames.csv, PCD and estimates CSV, and calibrate's own refusals. Each case changes
// one file of an otherwise valid setup; the command must exit 2 with exactly one line on stderr
// naming the file and the field (or line), and write nothing.
#include <algorithm>
#include <fstream>
#include <map>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/command.h"
#include "tests/support/temp_dir.h"

namespace cylpose {
namespace {
namespace fs = std::filesystem;
using testing::Cylpose;
using ::testing::HasSubstr;
using testing::TestDir;

// A valid setup: a one-camera 4 x 3 dataset with truth and estimates, and a one-posture
// scenario on a URDF of our own (the shipped UR5 with a few changes possible).
const char* kCameras = R"({"cameras": [{"name": "c", "width_px": 4, "height_px": 3,
  "fx_px": 3, "fy_px": 3, "cx_px": 2, "cy_px": 1.5, "distortion": [0, 0, 0, 0, 0],
  "X_BC": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})";

std::string Pcd(const std::string& width, const std::string& height, const std::string& data) {
  std::string points = "12";
  if (width.find('-') == std::string::npos && height.find('-') == std::string::npos) {
    points = std::to_string(std::stoull(width) * std::stoull(height));
  }
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\n"
         "SIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH " +
         width + "\nHEIGHT " + height + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + points + "\nDATA " +
         data;
}
std::string AsciiPoints(int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += "0.1 0.2 1.5 4278190335\n";
  return s;
}
const std::string kPcd = Pcd("4", "3", "ascii\n" + AsciiPoints(12));
const char* kFramesCsv =
    "frame,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,link2_visible_points,"
    "link2_visible_fraction\n0,10,-90,0,-90,0,0,1200,0.9\n";
const char* kEstimates =
    "frame,q1_est_deg,q2_est_deg,q3_est_deg,q1_status,q2_status,q3_status,ms\n"
    "0,10.5,-90.1,0.2,measured,measured,measured,4.2\n";
const char* kScenario =
    "name: bad\nrobot: robot.urdf\npostures:\n  - list: [[0, -90, 0, -90, 0, 0]]\n";

std::string ShippedUrdf() {
  std::ifstream file(std::string(CYLPOSE_SOURCE_DIR) + "/robots/ur5/ur5.urdf");
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}
// The shipped URDF with the first `from` replaced by `to`.
std::string UrdfWith(const std::string& from, const std::string& to) {
  std::string s = ShippedUrdf();
  const size_t at = s.find(from);
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

struct BadInput {
  std::string name;
  std::string file;      // relative to the setup folder; "" changes nothing
  std::string contents;  // what it becomes ("<delete>" removes it)
  std::string command;   // {dir} is the setup folder, {out} a path that must stay absent
  std::string message;   // what stderr must contain (parts joined by " && ": each, in order)
};

std::ostream& operator<<(std::ostream& os, const BadInput& b) { return os << b.name; }

const std::string kEstimate = "estimate {dir}/data --out {out}";
const std::string kScore = "score {dir}/data {dir}/estimates.csv --out {out}";
const std::string kEvaluate = "evaluate {dir}/s.yaml --out {out}";
const std::string kCalibrate = "calibrate {dir}/data --out {out}";

std::vector<BadInput> Cases() {
  const std::string I = "[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]";
  auto cameras = [&](const std::string& from, const std::string& to) {
    std::string s = kCameras;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  return {
      // cameras.json
      {"cameras_truncated", "data/cameras.json", std::string(kCameras).substr(0, 60), kEstimate,
       "cameras.json: not valid JSON"},
      {"cameras_not_a_list", "data/cameras.json", R"({"cameras": {"name": "c"}})", kEstimate,
       "cameras.json: cameras: must be a non-empty list"},
      {"camera_width_negative", "data/cameras.json", cameras("\"width_px\": 4", "\"width_px\": -4"),
       kEstimate, "cameras.json: cameras[0].width_px: must be 1 to 16384"},
      {"camera_width_huge", "data/cameras.json",
       cameras("\"width_px\": 4", "\"width_px\": 1000000000"), kEstimate,
       "cameras.json: cameras[0].width_px: must be 1 to 16384"},
      {"camera_fx_string", "data/cameras.json", cameras("\"fx_px\": 3", "\"fx_px\": \"NaN\""),
       kEstimate, "cameras.json: cameras[0].fx_px: must be a number"},
      {"camera_fx_missing", "data/cameras.json", cameras("\"fx_px\": 3,", ""), kEstimate,
       "cameras.json: cameras[0].fx_px: missing"},
      {"camera_pose_15_numbers", "data/cameras.json",
       cameras(I, "[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0]"), kEstimate,
       "cameras.json: cameras[0].X_BC: must be 16 numbers"},
      {"camera_pose_not_rigid", "data/cameras.json",
       cameras(I, "[2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]"), kEstimate,
       "cameras.json: cameras[0].X_BC: is not a rigid transform (|R^T R - I| = 3, det R = 2)"},
      {"camera_pose_bad_last_row", "data/cameras.json",
       cameras(I, "[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1]"), kEstimate,
       "cameras.json: cameras[0].X_BC: last row must be 0 0 0 1"},
      {"camera_pose_reflection", "data/cameras.json",
       cameras(I, "[-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]"), kEstimate,
       "cameras.json: cameras[0].X_BC: is not a rigid transform (|R^T R - I| = 0, det R = -1)"},
      {"camera_names_duplicate", "data/cameras.json",
       R"({"cameras": [{"name": "c", "width_px": 4, "height_px": 3, "fx_px": 3, "fy_px": 3,
         "cx_px": 2, "cy_px": 1.5, "X_BC": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]},
         {"name": "c", "width_px": 4, "height_px": 3, "fx_px": 3, "fy_px": 3,
         "cx_px": 2, "cy_px": 1.5, "X_BC": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})",
       kEstimate, "cameras.json: cameras[1].name: duplicate camera name 'c'"},
      {"camera_name_a_path", "data/cameras.json", cameras("\"name\": \"c\"", "\"name\": \"../c\""),
       kEstimate, "cameras.json: cameras[0].name: must not name a path"},
      {"camera_distortion_4", "data/cameras.json", cameras("[0, 0, 0, 0, 0]", "[0, 0, 0, 0]"),
       kEstimate, "cameras.json: cameras[0].distortion: must be 5 numbers"},
      {"cameras_missing", "data/cameras.json", "<delete>", kEstimate,
       "cameras.json: file not found"},
      // PCD
      {"pcd_2gb_claimed", "data/frames/000000/c.pcd", Pcd("2000000000", "1", "ascii\n"), kEstimate,
       "c.pcd: WIDTH/HEIGHT: is 2000000000 x 1"},
      {"pcd_wrong_size", "data/frames/000000/c.pcd", Pcd("3", "4", "ascii\n" + AsciiPoints(12)),
       kEstimate, "c.pcd: WIDTH/HEIGHT: is 3 x 4, camera 'c' is 4 x 3"},
      {"pcd_negative_width", "data/frames/000000/c.pcd", Pcd("-4", "3", "ascii\n"), kEstimate,
       "c.pcd: WIDTH: must be a whole number >= 0"},
      {"pcd_no_data_line", "data/frames/000000/c.pcd",
       "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nWIDTH 4\nHEIGHT 3\n", kEstimate,
       "c.pcd: header: not a PCD header (no DATA line)"},
      {"pcd_truncated_binary", "data/frames/000000/c.pcd", Pcd("4", "3", "binary\n") + "0123456789",
       kEstimate, "c.pcd: DATA: holds 10 bytes, the header needs 192"},
      {"pcd_truncated_ascii", "data/frames/000000/c.pcd", Pcd("4", "3", "ascii\n" + AsciiPoints(5)),
       kEstimate, "c.pcd: DATA: ends after 5 of 12 points"},
      {"frame_camera_missing", "data/frames/000000/c.pcd", "<delete>", kEstimate,
       "frames/000000/c.pcd: file not found"},
      // frames.csv (truth)
      {"truth_column_missing", "data/frames.csv", "frame,q1_deg,q2_deg\n0,1,2\n", kScore,
       "frames.csv:1: q3_deg: column missing"},
      {"truth_angle_not_a_number", "data/frames.csv",
       "frame,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n0,ten,-90,0,-90,0,0\n", kScore,
       "frames.csv:2: q1_deg: 'ten' is not a finite number"},
      {"truth_angle_nan", "data/frames.csv",
       "frame,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n0,nan,-90,0,-90,0,0\n", kScore,
       "frames.csv:2: q1_deg: 'nan' is not a finite number"},
      {"truth_frame_twice", "data/frames.csv",
       "frame,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n0,1,-90,0,-90,0,0\n0,1,-90,0,-90,0,0\n",
       kScore, "frames.csv:3: frame: frame 0 twice"},
      {"truth_row_truncated", "data/frames.csv",
       "frame,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n0,1,-90\n", kScore,
       "frames.csv:2: has 3 fields, the header 7"},
      {"truth_frame_negative", "data/frames.csv",
       "frame,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n-3,1,-90,0,-90,0,0\n", kScore,
       "frames.csv:2: frame: must be a frame number"},
      // estimates CSV
      {"estimates_status_unknown", "estimates.csv",
       "frame,q1_est_deg,q2_est_deg,q3_est_deg,q1_status,q2_status,q3_status,ms\n"
       "0,1,2,3,measured,guessed,measured,1\n",
       kScore,
       "estimates.csv:2: q2_status: 'guessed' is not measured, compensated or unmeasurable"},
      {"estimates_empty_angle_measured", "estimates.csv",
       "frame,q1_est_deg,q2_est_deg,q3_est_deg,q1_status,q2_status,q3_status,ms\n"
       "0,,2,3,measured,measured,measured,1\n",
       kScore, "estimates.csv:2: q1_est_deg: empty, but the status says measured"},
      {"estimates_infinite_angle", "estimates.csv",
       "frame,q1_est_deg,q2_est_deg,q3_est_deg,q1_status,q2_status,q3_status,ms\n"
       "0,inf,2,3,measured,measured,measured,1\n",
       kScore, "estimates.csv:2: q1_est_deg: 'inf' is not a finite number"},
      {"estimates_frame_without_truth", "estimates.csv",
       "frame,q1_est_deg,q2_est_deg,q3_est_deg,q1_status,q2_status,q3_status,ms\n"
       "7,1,2,3,measured,measured,measured,1\n",
       kScore, "estimates.csv: frame: frame 7 has no truth"},
      {"estimates_empty_file", "estimates.csv", "", kScore, "estimates.csv: empty file"},
      // URDF (through a scenario's robot)
      {"urdf_truncated", "robot.urdf", ShippedUrdf().substr(0, 500), kEvaluate,
       "robot.urdf: robot: Could not find the 'robot' element"},
      {"urdf_not_xml", "robot.urdf", "this is not a robot", kEvaluate,
       "robot.urdf: robot: Error document empty"},
      {"urdf_nan_origin", "robot.urdf", UrdfWith("xyz=\"0 0 0.089159\"", "xyz=\"0 0 nan\""),
       kEvaluate, "robot.urdf: robot: && joint [shoulder_lift_joint]"},
      {"urdf_negative_radius", "robot.urdf", UrdfWith("radius=\"", "radius=\"-"), kEvaluate,
       "robot.urdf: link 'base_link' visual 0 'paper_link_1_base': cylinder radius must be a "
       "finite "
       "number > 0, got -0.074"},
      {"urdf_missing_mesh", "robot.urdf",
       UrdfWith("<cylinder ", "<mesh filename=\"nowhere.stl\"/><cylinder "), kEvaluate,
       "robot.urdf: link 'base_link' visual 0 'paper_link_1_base': mesh 'nowhere.stl' not found"},
      // scenario YAML
      {"scenario_truncated", "s.yaml", "name: bad\npostures:\n  - list: [[0, -90, 0, -90",
       kEvaluate, "s.yaml:3: not valid YAML"},
      {"scenario_nan_posture", "s.yaml", "postures:\n  - list: [[.nan, -90, 0, -90, 0, 0]]\n",
       kEvaluate, "s.yaml:2: postures[0].list"},
      {"scenario_negative_count", "s.yaml",
       "postures:\n  - random: {count: -5, seed: 1, min_deg: [0,0,0,0,0,0], max_deg: "
       "[1,1,1,1,1,1]}\n",
       kEvaluate, "s.yaml:2: postures[0].random.count"},
      {"scenario_include_missing", "s.yaml", "include: nowhere.yaml\n", kEvaluate,
       "nowhere.yaml: file not found"},
      // calibrate: frames without truth, a frame list the dataset does not hold, a camera that
      // sees no robot (the setup's twelve points float 1.5 m in front of it)
      {"calibrate_without_truth", "data/frames.csv", "<delete>", kCalibrate,
       "frames.csv: file not found: calibration needs each frame's joint angles"},
      {"calibrate_truth_without_the_wrist", "data/frames.csv",
       "frame,q1_deg,q2_deg,q3_deg\n0,10,-90,0\n", kCalibrate,
       "frames.csv: q4_deg: frame 0: calibration needs every joint's angle"},
      {"calibrate_frame_not_in_dataset", "", "", kCalibrate + " --frames 0,5",
       "data: --frames: frame 5 is not in the dataset"},
      {"calibrate_frames_backwards", "", "", kCalibrate + " --frames 3-1",
       "--frames: range '3-1' runs backwards"},
      {"calibrate_frames_not_numbers", "", "", kCalibrate + " --frames 0,x",
       "--frames: 'x' is not a frame number"},
      {"calibrate_camera_sees_no_robot", "", "", kCalibrate,
       "cameras.json: camera 'c': sees no robot"},
      {"camera_sigma_not_two_numbers", "", "",
       "estimate {dir}/data --method model_fit --camera-sigma 1 --out {out}",
       "--camera-sigma: '1' is not DEG,MM (two numbers > 0)"},
      {"camera_sigma_negative", "", "",
       "estimate {dir}/data --method model_fit --camera-sigma 1,-5 --out {out}",
       "--camera-sigma: '1,-5' is not DEG,MM (two numbers > 0)"},
      {"scenario_uncertainty_negative", "s.yaml",
       std::string(kScenario) + "calibration_uncertainty: {rotation_deg: -1}\n", kEvaluate,
       "s.yaml:5: calibration_uncertainty.rotation_deg: must be in (0, 90]"},
      {"scenario_uncertainty_unknown_key", "s.yaml",
       std::string(kScenario) + "calibration_uncertainty: {sigma: 1}\n", kEvaluate,
       "s.yaml:5: calibration_uncertainty"},
      // Link 2 of the UR5 shows at most about half of itself: found when the frames are planned,
      // before anything is written (evaluate and render alike).
      {"occlusion_band_out_of_reach", "s.yaml",
       std::string(kScenario) + "occlusion: {link: 2, visible_fraction: [0.9, 1]}\n", kEvaluate,
       "s.yaml:5: occlusion.visible_fraction: band [0.9, 1] of link 2 not met in frame 0"},
      {"occlusion_band_out_of_reach_render", "s.yaml",
       std::string(kScenario) + "occlusion: {link: 2, visible_fraction: [0.9, 1]}\n",
       "render {dir}/s.yaml --out {out}",
       "s.yaml:5: occlusion.visible_fraction: band [0.9, 1] of link 2 not met in frame 0"},
      {"threads_zero", "", "", "evaluate {dir}/s.yaml --threads 0 --out {out}",
       "--threads: must be >= 1"},
      {"render_write_unknown_file", "", "", "render {dir}/s.yaml --write pcd,png --out {out}",
       "--write: 'png' is not one of pcd, depth, rgb, label"},
      {"render_pcd_encoding_unknown", "", "",
       "render {dir}/s.yaml --pcd-encoding ascii --out {out}",
       "--pcd-encoding: 'ascii' is not binary_compressed or binary"},
  };
}

class BadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputTest, ExitsTwoWithOneLineNamingItAndWritesNothing) {
  const BadInput& c = GetParam();
  const fs::path dir = TestDir();
  fs::create_directories(dir / "data/frames/000000");
  std::ofstream(dir / "data/cameras.json") << kCameras;
  std::ofstream(dir / "data/frames/000000/c.pcd") << kPcd;
  std::ofstream(dir / "data/frames.csv") << kFramesCsv;
  std::ofstream(dir / "estimates.csv") << kEstimates;
  std::ofstream(dir / "s.yaml") << kScenario;
  std::ofstream(dir / "robot.urdf") << ShippedUrdf();
  if (!c.file.empty()) {
    if (c.contents == "<delete>") {
      fs::remove(dir / c.file);
    } else {
      std::ofstream(dir / c.file, std::ios::trunc) << c.contents;
    }
  }
  std::string command = c.command;
  for (const auto& [key, value] : std::map<std::string, std::string>{
           {"{dir}", dir.string()}, {"{out}", (dir / "out").string()}}) {
    for (size_t at; (at = command.find(key)) != std::string::npos;)
      command.replace(at, key.size(), value);
  }
  const testing::CommandResult r = Cylpose(command, dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  size_t at = 0;
  for (size_t from = 0; from <= c.message.size();) {
    const size_t to = std::min(c.message.find(" && ", from), c.message.size());
    const std::string part = c.message.substr(from, to - from);
    at = r.err.find(part, at);
    EXPECT_NE(at, std::string::npos) << "'" << part << "' not in: " << r.err;
    if (at == std::string::npos) break;
    from = to + 4;
  }
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out")) << "half-written output";
}

INSTANTIATE_TEST_SUITE_P(EveryReader, BadInputTest, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<BadInput>& info) {
                           return info.param.name;
                         });

}  // namespace
}  // namespace cylpose
