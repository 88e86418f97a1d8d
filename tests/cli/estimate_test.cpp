// `cylpose estimate` end to end: a rendered dataset on disk, the real binary, its CSV.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/files.h"
#include "core/units.h"
#include "estimator/dataset.h"
#include "estimator/estimator.h"
#include "estimator/model_fit.h"
#include "robots/urdf.h"
#include "simulator/dataset_writer.h"
#include "simulator/simulator.h"
#include "tests/support/command.h"
#include "tests/support/temp_dir.h"

namespace cylpose {
namespace {
namespace fs = std::filesystem;
using testing::CommandResult;
using testing::Cylpose;
using ::testing::HasSubstr;
using testing::ReadCsv;
using testing::TestDir;

// Renders 5 frames to `dir` and returns the in-memory estimates of the same frames, by the
// estimator `cylpose estimate` builds without --robot: the method on the shipped UR5 with the
// default stated calibration uncertainty.
std::vector<JointEstimate> RenderFive(const fs::path& dir, estimator::Method method) {
  static const robots::KinematicModel robot(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  simulator::SimulatorOptions options;
  options.seed = 5;
  simulator::Simulator sim(robot, simulator::PaperRig(), options);
  simulator::DatasetWriter writer(dir, sim.nominal_rig(), 6);
  std::vector<JointEstimate> estimates;
  for (int f = 0; f < 5; ++f) {
    Eigen::VectorXd q(6);
    q << DegToRad(-60 + 30 * f), DegToRad(-150 + 25 * f), DegToRad(-40 + 20 * f), DegToRad(-90), 0,
        0;
    const simulator::RenderedFrame frame = sim.Render(f, q);
    writer.Write(frame);
    estimates.push_back(estimator::MethodEstimator(method, estimator::Implementation::kFast, &robot)
                            .Estimate(frame.observation));
  }
  return estimates;
}

TEST(CliEstimate, AgreesWithTheInMemoryEstimateOfTheSameFrames) {
  const fs::path dir = TestDir();
  const std::vector<JointEstimate> expected =
      RenderFive(dir / "data", estimator::Method::kProposed);
  const CommandResult run =
      Cylpose("estimate " + (dir / "data").string() + " --method proposed --out " +
                  (dir / "estimates.csv").string(),
              dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto rows = ReadCsv(dir / "estimates.csv");
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[0][0], "frame");
  EXPECT_THAT(rows[0],
              ::testing::ElementsAre("frame", "q1_est_deg", "q2_est_deg", "q3_est_deg", "q1_status",
                                     "q2_status", "q3_status", "ms", "link2_points", "link3_points",
                                     "link5_points", "note"));
  for (int f = 0; f < 5; ++f) {
    const auto& row = rows[f + 1];
    EXPECT_EQ(row[0], std::to_string(f));
    for (int j = 0; j < 3; ++j) {
      EXPECT_EQ(row[4 + j], ToString(expected[f].status[j])) << "frame " << f;
      if (expected[f].status[j] == JointStatus::kUnmeasurable) {
        EXPECT_EQ(row[1 + j], "");
      } else {
        // The PCD round trip is exact and the CSV keeps 6 decimals.
        EXPECT_NEAR(std::stod(row[1 + j]), expected[f].q_deg[j], 1e-6) << "frame " << f;
      }
    }
  }
}

// model_fit through the command line: its six joints and sigmas in estimates.csv, the same as in
// memory, and `score` reading them back into q4..q6 and "wrist".
TEST(CliEstimate, ModelFitWritesSixJointsAndScoreReadsThem) {
  const fs::path dir = TestDir();
  RenderFive(dir / "data", estimator::Method::kProposed);
  CommandResult run = Cylpose("estimate " + (dir / "data").string() + " --method model_fit --out " +
                                  (dir / "estimates.csv").string(),
                              dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto rows = ReadCsv(dir / "estimates.csv");
  ASSERT_EQ(rows.size(), 6u);
  const std::vector<std::string> tail(rows[0].begin() + 11, rows[0].end());
  EXPECT_THAT(tail, ::testing::ElementsAre("q4_est_deg", "q5_est_deg", "q6_est_deg", "q4_status",
                                           "q5_status", "q6_status", "q1_sigma_deg", "q2_sigma_deg",
                                           "q3_sigma_deg", "q4_sigma_deg", "q5_sigma_deg",
                                           "q6_sigma_deg", "camera_rotation_deg",
                                           "camera_translation_mm", "camera_chi2", "note"));
  // The in-memory fit of the frames as read back from the dataset.
  static const robots::KinematicModel robot(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  const estimator::MethodEstimator fit(estimator::Method::kModelFit,
                                       estimator::Implementation::kFast, &robot);
  const estimator::Dataset dataset = estimator::OpenDataset(dir / "data");
  for (int f = 0; f < 5; ++f) {
    const JointEstimate e = fit.Estimate(estimator::ReadFrame(dataset, f));
    const auto& row = rows[f + 1];
    for (int j = 0; j < 6; ++j) {
      const int q_column = j < 3 ? 1 + j : 11 + (j - 3),
                status_column = j < 3 ? 4 + j : 14 + (j - 3);
      EXPECT_EQ(row[status_column], ToString(e.status[j])) << "frame " << f << " q" << j + 1;
      if (e.status[j] == JointStatus::kUnmeasurable) {
        EXPECT_EQ(row[q_column], "");
        EXPECT_EQ(row[17 + j], "");
      } else {
        EXPECT_NEAR(std::stod(row[q_column]), e.q_deg[j], 1e-6);  // same input, 6 decimals
        EXPECT_NEAR(std::stod(row[17 + j]), e.sigma_deg[j], 1e-6);
      }
    }
    EXPECT_EQ(row[16], "unmeasurable");  // q6: the wrist-3 cylinder turns about its own axis
    // The note says why, as the fit did (its commas written as semicolons).
    std::string note = e.note;
    std::replace(note.begin(), note.end(), ',', ';');
    EXPECT_EQ(row[26], note) << "frame " << f;
    EXPECT_NE(row[26].find("q6"), std::string::npos) << row[26];
    // A calibrated rig: whatever correction the refinement applies is within a frame's noise
    // (0.05 deg and 1-2 mm typical on robustness_base.yaml's perfect rig; usually none, the
    // Wald test finding it insignificant), and the statistic it judged by is written.
    EXPECT_LT(std::stod(row[23]), 0.3) << "frame " << f;
    EXPECT_LT(std::stod(row[24]), 3.0) << "frame " << f;
    EXPECT_NEAR(std::stod(row[25]), e.camera_chi2, 0.05);
  }
  run = Cylpose("score " + (dir / "data").string() + " " + (dir / "estimates.csv").string() +
                    " --method model_fit --out " + (dir / "score").string(),
                dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  std::ifstream file(dir / "score/summary.json");
  const nlohmann::json j = nlohmann::json::parse(file);
  const auto& m = j["methods"]["model_fit"];
  ASSERT_TRUE(m["joints"].contains("q5"));
  EXPECT_EQ(m["joints"]["q6"]["unmeasurable"].get<int>(), 5);
  EXPECT_TRUE(m.contains("wrist"));
  // Kinect v2 noise on five frames: the fit is within a few tenths of a degree on q1-q3 (its
  // paper_table1 MAE is 0.02-0.04); 0.5 allows for a bad frame without hiding a broken fit.
  EXPECT_LT(m["all"]["mae_deg"].get<double>(), 0.5);
}

// --robot is the model model_fit fits: the shipped UR5 from another file gives the same
// estimates as the default; a UR5 whose upper arm is 5 cm longer (the elbow's origin moved)
// gives others (a flag that did not reach model_fit would give the same); a missing file is
// refused naming it.
TEST(CliEstimate, RobotOptionIsTheModelModelFitFits) {
  const fs::path dir = TestDir();
  RenderFive(dir / "data", estimator::Method::kProposed);
  const std::string urdf = ReadFileBytes(robots::ShippedUrdfPath("ur5"));
  std::ofstream(dir / "same.urdf") << urdf;
  std::string longer = urdf;
  const std::string elbow = "<origin xyz=\"-0.425 0 0\" rpy=\"0 0 0\"/>";
  ASSERT_NE(longer.find(elbow), std::string::npos);
  longer.replace(longer.find(elbow), elbow.size(), "<origin xyz=\"-0.475 0 0\" rpy=\"0 0 0\"/>");
  std::ofstream(dir / "longer.urdf") << longer;
  std::map<std::string, std::vector<std::vector<std::string>>> out;
  for (const char* robot : {"", "same.urdf", "longer.urdf"}) {
    const std::string r = robot;
    const fs::path csv = dir / ("e_" + (r.empty() ? "default" : r) + ".csv");
    const CommandResult run =
        Cylpose("estimate " + (dir / "data").string() + " --method model_fit" +
                    (r.empty() ? "" : " --robot " + (dir / r).string()) + " --out " + csv.string(),
                dir);
    ASSERT_EQ(run.exit_code, 0) << run.err;
    out[r] = testing::WithoutMs(ReadCsv(csv));
  }
  EXPECT_EQ(out[""], out["same.urdf"]);
  EXPECT_NE(out[""], out["longer.urdf"]);
  const CommandResult missing =
      Cylpose("estimate " + (dir / "data").string() + " --method model_fit --robot " +
                  (dir / "none.urdf").string(),
              dir);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("none.urdf: file not found"));
}

TEST(CliScore, ScoresAnEstimatesFileAgainstTheDatasetsTruth) {
  const fs::path dir = TestDir();
  const std::vector<JointEstimate> expected =
      RenderFive(dir / "data", estimator::Method::kProposed);
  ASSERT_EQ(
      Cylpose("estimate " + (dir / "data").string() + " --out " + (dir / "e.csv").string(), dir)
          .exit_code,
      0);
  CommandResult run = Cylpose("score " + (dir / "data").string() + " " + (dir / "e.csv").string() +
                                  " --method proposed --out " + (dir / "score").string(),
                              dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  std::ifstream file(dir / "score/summary.json");
  const nlohmann::json j = nlohmann::json::parse(file);
  int scored = 0, unmeasurable = 0;
  for (const JointEstimate& e : expected) {
    for (int k = 0; k < e.num_joints; ++k) {
      (e.status[k] == JointStatus::kUnmeasurable ? unmeasurable : scored) += 1;
    }
  }
  const auto& all = j["methods"]["proposed"]["all"];
  EXPECT_EQ(all["measured"].get<int>() + all["compensated"].get<int>(), scored);
  EXPECT_EQ(all["unmeasurable"].get<int>(), unmeasurable);
  // The MAE recomputed here from the in-memory estimates and RenderFive's postures (a second
  // implementation of the scoring): e.csv keeps 6 decimals, so they agree to 1e-6 deg.
  double sum = 0;
  for (int f = 0; f < 5; ++f) {
    const double truth[3] = {-60.0 + 30 * f, -150.0 + 25 * f, -40.0 + 20 * f};
    for (int k = 0; k < 3; ++k) {
      if (expected[f].status[k] == JointStatus::kUnmeasurable) continue;
      sum += std::abs(std::remainder(expected[f].q_deg[k] - truth[k], 360.0));
    }
  }
  ASSERT_GT(scored, 0);
  EXPECT_NEAR(all["mae_deg"].get<double>(), sum / scored, 1e-6);
  // A malformed estimates file: one line naming file, line and column; exit 2.
  std::ofstream(dir / "bad.csv")
      << "frame,q1_est_deg,q2_est_deg,q3_est_deg,q1_status,q2_status,q3_status,ms\n"
      << "0,1,2,3,measured,measured,guessed,5\n";
  run = Cylpose("score " + (dir / "data").string() + " " + (dir / "bad.csv").string(), dir);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(
      run.err,
      HasSubstr("bad.csv:2: q3_status: 'guessed' is not measured, compensated or unmeasurable"));
  std::ofstream(dir / "bad2.csv")
      << "frame,q1_est_deg,q2_est_deg,q3_est_deg,q1_status,q2_status,q3_status,ms\n"
      << "0,,2,3,measured,measured,measured,5\n";
  run = Cylpose("score " + (dir / "data").string() + " " + (dir / "bad2.csv").string(), dir);
  EXPECT_THAT(run.err, HasSubstr("bad2.csv:2: q1_est_deg: empty, but the status says measured"));
}

TEST(CliEstimate, AFrameWithAMissingCloudFailsOrIsSkippedWhenAsked) {
  const fs::path dir = TestDir();
  RenderFive(dir / "data", estimator::Method::kOriginal);
  fs::remove(dir / "data/frames/000002/camera2.pcd");
  CommandResult run = Cylpose("estimate " + (dir / "data").string() + " --method original --out " +
                                  (dir / "e.csv").string(),
                              dir);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("frames/000002/camera2.pcd: file not found"));
  EXPECT_FALSE(fs::exists(dir / "e.csv"));
  run = Cylpose("estimate " + (dir / "data").string() +
                    " --method original --skip-bad-frames --out " + (dir / "e.csv").string(),
                dir);
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_THAT(run.err, HasSubstr("frames/000002/camera2.pcd: file not found (frame 2 skipped)"));
  EXPECT_EQ(ReadCsv(dir / "e.csv").size(), 5u);  // header and frames 0, 1, 3, 4
}

TEST(CliEstimate, BadInputExitsWithCodeTwoAndOneLine) {
  const fs::path dir = TestDir();
  fs::create_directories(dir / "data");
  std::ofstream(dir / "data/cameras.json") << R"({"cameras": [{"name": "c", "width_px": 512,
      "height_px": 424, "fx_px": -1, "fy_px": 365, "cx_px": 255, "cy_px": 205,
      "X_BC": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})";
  CommandResult run =
      Cylpose("estimate " + (dir / "data").string() + " --out " + (dir / "e.csv").string(), dir);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("cameras.json: cameras[0]: fx_px: must be > 0, got -1"));
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_FALSE(fs::exists(dir / "e.csv"));  // nothing half-written
  run = Cylpose("estimate " + (dir / "data").string() + " --method magic", dir);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("--method: unknown method 'magic'"));
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  // No dataset: CLI11 names the missing argument (its usage hint follows on later lines, so
  // only the first line is the error).
  run = Cylpose("estimate", dir);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err.substr(0, run.err.find('\n')), HasSubstr("DATASET"));
}

TEST(CliRender, WritesTheScenariosFramesAndRejectsABadScenario) {
  const fs::path dir = TestDir();
  const std::string smoke = std::string(CYLPOSE_SOURCE_DIR) + "/scenarios/smoke.yaml";
  CommandResult run = Cylpose("render " + smoke + " --out " + (dir / "data").string() +
                                  " --frames 3 > " + (dir / "out.txt").string(),
                              dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(run.err.empty()) << run.err;  // no progress bar when stderr is not a terminal
  EXPECT_EQ(ReadCsv(dir / "data/frames.csv").size(), 4u);
  EXPECT_TRUE(fs::exists(dir / "data/frames/000002/camera2_depth.png"));
  EXPECT_FALSE(fs::exists(dir / "data/frames/000003"));
  // The bytes a frame it reports are those of the frame folders on disk (to the printed 1e-3 MB).
  std::uintmax_t bytes = 0;
  for (const auto& f : fs::recursive_directory_iterator(dir / "data/frames")) {
    if (f.is_regular_file()) bytes += f.file_size();
  }
  std::ifstream out(dir / "out.txt");
  std::string line;
  std::getline(out, line);
  double mb = 0;
  ASSERT_EQ(
      std::sscanf(line.c_str(), "rendered 3 frames in %*f s (%*f frames/s), %lf MB a frame", &mb),
      1)
      << line;
  EXPECT_NEAR(mb, 1e-6 * static_cast<double>(bytes) / 3, 0.0005 + 1e-9);
  // --write: the files named, no others.
  run = Cylpose(
      "render " + smoke + " --out " + (dir / "depth_only").string() + " --frames 1 --write depth",
      dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  std::vector<std::string> files;
  for (const auto& f : fs::directory_iterator(dir / "depth_only/frames/000000")) {
    files.push_back(f.path().filename().string());
  }
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"camera1_depth.png", "camera2_depth.png"}));
  std::ofstream(dir / "bad.yaml")
      << "postures:\n  - list: [[0, -90, 0, -90, 0, 0]]\nrig: {sensor: lidar}\n";
  run = Cylpose("render " + (dir / "bad.yaml").string() + " --out " + (dir / "x").string(), dir);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("bad.yaml:3: rig.sensor: unknown sensor model 'lidar'"));
  EXPECT_FALSE(fs::exists(dir / "x"));
}

// --pcd-encoding binary: the clouds' DATA binary, every other file the same bytes, and the
// estimates from its clouds the same as from the compressed ones (both hold the same floats).
TEST(CliRender, BinaryCloudsEstimateAsTheCompressedOnesDo) {
  const fs::path dir = TestDir();
  const std::string smoke = std::string(CYLPOSE_SOURCE_DIR) + "/scenarios/smoke.yaml";
  std::map<std::string, std::vector<std::vector<std::string>>> estimates;
  for (const std::string encoding : {"binary_compressed", "binary"}) {
    const fs::path data = dir / encoding;
    CommandResult run = Cylpose(
        "render " + smoke + " --out " + data.string() + " --frames 2 --pcd-encoding " + encoding,
        dir);
    ASSERT_EQ(run.exit_code, 0) << run.err;
    const std::string pcd = ReadFileBytes(data / "frames/000001/camera1.pcd");
    EXPECT_THAT(pcd, HasSubstr("\nDATA " + encoding + "\n"));
    const fs::path csv = dir / (encoding + ".csv");
    run = Cylpose("estimate " + data.string() + " --method proposed --out " + csv.string(), dir);
    ASSERT_EQ(run.exit_code, 0) << run.err;
    estimates[encoding] = testing::WithoutMs(ReadCsv(csv));
  }
  EXPECT_EQ(estimates["binary"], estimates["binary_compressed"]);
  for (const char* file : {"frames.csv", "cameras.json", "frames/000001/camera2_depth.png",
                           "frames/000001/camera2_rgb.png", "frames/000001/camera2_label.png"}) {
    EXPECT_EQ(ReadFileBytes(dir / "binary" / file), ReadFileBytes(dir / "binary_compressed" / file))
        << file;
  }
}

TEST(CliEvaluate, WritesASummaryWithFiniteNumbersAndExitsOneWhenAGateFails) {
  const fs::path dir = TestDir();
  std::ofstream(dir / "s.yaml") << "include: " << CYLPOSE_SOURCE_DIR << "/scenarios/smoke.yaml\n"
                                << "gates:\n  - {name: impossible, method: proposed, metric: "
                                   "all.max_abs_deg, op: '<', threshold: 0}\n";
  const CommandResult run = Cylpose(
      "evaluate " + (dir / "s.yaml").string() + " --frames 4 --out " + (dir / "out").string(), dir);
  EXPECT_EQ(run.exit_code, 1) << run.err;
  std::ifstream file(dir / "out/summary.json");
  const nlohmann::json j = nlohmann::json::parse(file);
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["passed"], false);
  for (const char* m : {"original", "proposed"}) {
    for (const char* q : {"q1", "q2", "q3"}) {
      const auto& stats = j["methods"][m]["joints"][q];
      EXPECT_EQ(stats["measured"].get<int>() + stats["compensated"].get<int>() +
                    stats["unmeasurable"].get<int>(),
                4);
      // Plausible: a few degrees at most for the proposed method on four smoke frames.
      EXPECT_TRUE(std::isfinite(stats["mae_deg"].get<double>()));
    }
    EXPECT_GT(j["methods"][m]["frames_per_second"].get<double>(), 0);
  }
  // summary.json against the same statistics recomputed here from errors.csv (a second
  // implementation): the summary is computed from the rows as written, so to rounding.
  const auto rows = ReadCsv(dir / "out/errors.csv");
  ASSERT_EQ(rows.size(), 1u + 4 * 3);  // original, proposed, model_fit
  auto column = [&](const std::string& name) {
    return std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin();
  };
  for (const char* m : {"original", "proposed"}) {
    double sum = 0, worst = 0;
    int n = 0;
    for (size_t r = 1; r < rows.size(); ++r) {
      if (rows[r][column("method")] != m) continue;
      for (const char* q : {"q1", "q2", "q3"}) {
        const std::string q_s = q;
        if (rows[r][column(q_s + "_status")] == "unmeasurable") continue;
        const double e = std::abs(std::remainder(std::stod(rows[r][column(q_s + "_est_deg")]) -
                                                     std::stod(rows[r][column(q_s + "_true_deg")]),
                                                 360.0));
        sum += e;
        worst = std::max(worst, e);
        ++n;
      }
    }
    const auto& all = j["methods"][m]["all"];
    ASSERT_GT(n, 0) << m;
    EXPECT_EQ(all["measured"].get<int>() + all["compensated"].get<int>(), n) << m;
    EXPECT_NEAR(all["mae_deg"].get<double>(), sum / n, 1e-9) << m;
    EXPECT_NEAR(all["max_abs_deg"].get<double>(), worst, 1e-9) << m;
  }
}

}  // namespace
}  // namespace cylpose
