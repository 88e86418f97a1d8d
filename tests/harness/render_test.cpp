#include "harness/render.h"

#include <fstream>

#include <gtest/gtest.h>

#include "core/dataset_paths.h"
#include "core/error.h"
#include "core/files.h"
#include "harness/scenario_frames.h"
#include "simulator/dataset_writer.h"
#include "simulator/rig.h"
#include "tests/support/temp_dir.h"

namespace cylpose::harness {
namespace {
namespace fs = std::filesystem;

scenarios::Scenario Smoke() {
  return scenarios::LoadScenario(std::string(CYLPOSE_SOURCE_DIR) + "/scenarios/smoke.yaml");
}

TEST(RenderDataset, WritesTheFirstFramesAndRefusesToOverwriteWithoutResume) {
  const fs::path dir = testing::TestDir() / "data";
  RenderOptions o;
  o.out_dir = dir;
  o.max_frames = 2;
  o.threads = 1;
  const RunStatus status = RenderDataset(Smoke(), o);
  EXPECT_EQ(status.interrupted_by, 0);
  EXPECT_EQ(status.total, 2);
  EXPECT_EQ(status.done, 2);
  const DatasetPaths paths(dir);
  EXPECT_TRUE(fs::exists(paths.cameras_json()));
  EXPECT_TRUE(fs::exists(paths.cloud(1, "camera2")));
  EXPECT_FALSE(fs::exists(paths.frame_dir(2)));
  EXPECT_THROW(RenderDataset(Smoke(), o), InputError);
  // Resumed with a larger limit: the two frames are kept (their files untouched), one added.
  const auto written = fs::last_write_time(paths.cloud(0, "camera1"));
  o.resume = true;
  o.max_frames = 3;
  EXPECT_EQ(RenderDataset(Smoke(), o).done, 3);
  EXPECT_EQ(fs::last_write_time(paths.cloud(0, "camera1")), written);
  EXPECT_TRUE(fs::exists(paths.cloud(2, "camera1")));
}

// cameras.json is the nominal rig (what the calibration claims), cameras_true.json the one that
// rendered: the nominal perturbed by the scenario's error and seed. Without error, no second file.
TEST(RenderDataset, WritesTheTrueRigBesideTheNominalWhenCalibrationErrorIsInjected) {
  scenarios::Scenario s = Smoke();
  RenderOptions o;
  o.max_frames = 1;
  o.threads = 1;
  o.out_dir = testing::TestDir() / "exact";
  RenderDataset(s, o);
  EXPECT_TRUE(fs::exists(DatasetPaths(o.out_dir).cameras_json()));
  EXPECT_FALSE(fs::exists(DatasetPaths(o.out_dir).true_cameras_json()));

  s.calibration_error = {1.0, 0.01};
  o.out_dir = testing::TestDir() / "perturbed";
  RenderDataset(s, o);
  const DatasetPaths paths(o.out_dir);
  const simulator::Rig truth =
      simulator::PerturbRig(s.rig, s.calibration_error, SimulatorOptionsFor(s, 1).seed);
  EXPECT_EQ(ReadFileBytes(paths.cameras_json()), simulator::CamerasJson(s.rig));
  EXPECT_EQ(ReadFileBytes(paths.true_cameras_json()), simulator::CamerasJson(truth));
  EXPECT_NE(simulator::CamerasJson(truth), simulator::CamerasJson(s.rig));
  // Resuming checks the true rig too: another error is another dataset.
  o.resume = true;
  s.calibration_error = {2.0, 0.01};
  EXPECT_THROW(RenderDataset(s, o), InputError);
}

// A dataset that is not every frame of its scenario yet says what rendered it
// (.resume/run.json): a resume with another seed or posture would put frames of another
// experiment beside the finished ones, and is refused before anything is written, naming the
// file and the first key that differs; the same run resumes. Once every frame is there, nothing
// is left to resume and the folder goes.
TEST(RenderDataset, ResumesOnlyTheRunThatStartedTheDataset) {
  const fs::path dir = testing::TestDir() / "resumed";
  scenarios::Scenario s = Smoke();
  ASSERT_GT(s.num_frames(), 3);
  RenderOptions o;
  o.out_dir = dir;
  o.max_frames = 2;
  o.threads = 1;
  RenderDataset(s, o);
  const fs::path run_json = dir / ".resume" / "run.json";
  ASSERT_TRUE(fs::exists(run_json));
  const DatasetPaths paths(dir);
  const std::string frames_csv = ReadFileBytes(paths.frames_csv());
  o.resume = true;
  o.max_frames = 3;
  // Refused by the run's description, naming it and `key`, before any folder is read.
  const auto expect_refused = [&](const scenarios::Scenario& scenario, const RenderOptions& options,
                                  const std::string& key) {
    try {
      RenderDataset(scenario, options);
      ADD_FAILURE() << "another " << key << " resumed";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(run_json.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  scenarios::Scenario other_seed = s;
  other_seed.seed += 1;
  expect_refused(other_seed, o, "seed");
  scenarios::Scenario other_posture = s;
  other_posture.postures_rad[s.num_frames() - 1][0] += 0.01;  // a frame not rendered yet
  EXPECT_THROW(RenderDataset(other_posture, o), InputError);
  // Other files than the finished frames hold (one frame would check only the first folder).
  RenderOptions other_files = o;
  other_files.write = "pcd,label";
  expect_refused(s, other_files, "write");
  // The clouds in another encoding: the dataset would hold both.
  RenderOptions other_encoding = o;
  other_encoding.pcd_encoding = "binary";
  expect_refused(s, other_encoding, "pcd_encoding");
  EXPECT_FALSE(fs::exists(paths.frame_dir(2)));
  EXPECT_EQ(ReadFileBytes(paths.frames_csv()), frames_csv);
  EXPECT_EQ(RenderDataset(s, o).done, 3);
  EXPECT_TRUE(fs::exists(run_json));
  o.max_frames = 0;  // all of them
  EXPECT_EQ(RenderDataset(s, o).done, s.num_frames());
  EXPECT_FALSE(fs::exists(dir / ".resume"));
}

}  // namespace
}  // namespace cylpose::harness
