#include "simulator/dataset_writer.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/dataset_paths.h"
#include "core/error.h"
#include "core/files.h"
#include "tests/support/temp_dir.h"
#include "tests/support/ur5.h"

namespace cylpose::simulator {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

RenderedFrame Frame(Simulator& sim, int f) {
  return sim.Render(f, cylpose::testing::Posture(10 * f, -90, 0), {});
}

TEST(DatasetWriter, FramesCsvHasTheContractsColumns) {
  EXPECT_EQ(DatasetWriter::FramesCsvHeader(6),
            "frame,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,link2_visible_points,"
            "link2_visible_fraction,link3_visible_points,link3_visible_fraction,"
            "link5_visible_points,link5_visible_fraction");
  FrameTruth truth;
  truth.frame = 4;
  truth.q_rad = Eigen::VectorXd::Zero(2);
  truth.links[PaperLink::kUpperArm].visible_points = 12;
  EXPECT_EQ(DatasetWriter::FramesCsvRow(truth), "4,0,0,0,0,12,0,0,0");
}

// A new dataset refuses a folder that holds one; resuming keeps the finished frames, removes an
// interrupted frame's leftovers, and refuses another rig.
TEST(DatasetWriter, ResumesOnlyItsOwnDatasetAndDropsUnfinishedWrites) {
  const fs::path dir = cylpose::testing::TestDir() / "data";
  Simulator sim(cylpose::testing::Ur5(), PaperRig(), SimulatorOptions{});
  {
    DatasetWriter writer(dir, sim.nominal_rig(), 6);
    writer.Write(Frame(sim, 0));
    writer.Write(Frame(sim, 1));
  }
  const DatasetPaths paths(dir);
  EXPECT_THROW(DatasetWriter(dir, sim.nominal_rig(), 6), InputError);
  fs::create_directories(paths.frames_dir() / "000002.tmp");  // a write a kill cut short
  {
    DatasetWriter writer(dir, sim.nominal_rig(), 6, DatasetWriter::Mode::kResume);
    EXPECT_TRUE(writer.Finished(0));
    EXPECT_TRUE(writer.Finished(1));
    EXPECT_FALSE(writer.Finished(2));
    EXPECT_EQ(writer.finished_count(), 2);
    EXPECT_FALSE(fs::exists(paths.frames_dir() / "000002.tmp"));
  }
  Rig other = sim.nominal_rig();
  other.cameras[0].X_BC.translation().x() += 0.01;
  try {
    DatasetWriter(dir, other, 6, DatasetWriter::Mode::kResume);
    FAIL() << "resumed into another rig's dataset";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cameras.json"));
  }
}

}  // namespace
}  // namespace cylpose::simulator
