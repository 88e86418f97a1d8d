#include "simulator/dataset_writer.h"

#include <algorithm>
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

// The contract's columns first, in its order; then every other paper link merged, then each
// camera's: per link 1-8 its points and fraction, the camera's name a suffix.
TEST(DatasetWriter, FramesCsvHasTheContractsColumnsThenEveryLinkPerCamera) {
  const std::string header = DatasetWriter::FramesCsvHeader(6, {"left", "right"});
  EXPECT_EQ(header.substr(0, header.find(",link1_")),
            "frame,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,link2_visible_points,"
            "link2_visible_fraction,link3_visible_points,link3_visible_fraction,"
            "link5_visible_points,link5_visible_fraction");
  EXPECT_THAT(header, HasSubstr(",link5_visible_fraction,link1_visible_points,"
                                "link1_visible_fraction,link4_visible_points,"));
  EXPECT_THAT(header, HasSubstr(",link8_visible_fraction,link1_visible_points_left,"
                                "link1_visible_fraction_left,link2_visible_points_left,"));
  EXPECT_THAT(header, HasSubstr("link8_visible_fraction_left,link1_visible_points_right,"));
  const size_t columns = std::count(header.begin(), header.end(), ',') + 1;
  EXPECT_EQ(columns, 1 + 6 + 2 * 8 + 2 * 2 * 8);

  FrameTruth truth;
  truth.frame = 4;
  truth.q_rad = Eigen::VectorXd::Zero(2);
  truth.links[PaperLink::kUpperArm].visible_points = 12;
  truth.links[PaperLink::kWrist3].visible_points = 3;
  truth.views.resize(1);
  truth.views[0][PaperLink::kBase].visible_points = 7;
  truth.views[0][PaperLink::kBase].visible_fraction = 0.5;
  // Merged 2, 3, 5, then 1, 4, 6, 7, 8; camera 0's links 1-8; camera 1 absent: zeros.
  EXPECT_EQ(DatasetWriter::FramesCsvRow(truth, 2),
            "4,0,0,0,0,12,0,0,0,0,0,0,0,0,0,0,0,3,0"
            ",7,0.5,0,0,0,0,0,0,0,0,0,0,0,0,0,0"
            ",0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0");
}

// Rendered truth per camera adds up to the merged truth, and a fraction is the view's own
// visible pixels over its alone pixels.
TEST(DatasetWriter, EachCamerasTruthSumsToTheMergedTruth) {
  Simulator sim(cylpose::testing::Ur5(), PaperRig(), SimulatorOptions{});
  const RenderedFrame frame = Frame(sim, 3);
  ASSERT_EQ(frame.truth.views.size(), sim.nominal_rig().cameras.size());
  int seen_in_both = 0;
  for (PaperLink link : kAllPaperLinks) {
    LinkTruth sum;
    for (const auto& view : frame.truth.views) {
      const LinkTruth& t = view[link];
      sum.visible_points += t.visible_points;
      sum.visible_pixels += t.visible_pixels;
      sum.alone_pixels += t.alone_pixels;
      EXPECT_GE(t.visible_fraction, 0);
      EXPECT_LE(t.visible_fraction, 1);
      if (t.alone_pixels > 0) {
        EXPECT_DOUBLE_EQ(t.visible_fraction,
                         static_cast<double>(t.visible_pixels) / t.alone_pixels);
      }
    }
    EXPECT_EQ(sum.visible_points, frame.truth.links[link].visible_points) << Number(link);
    EXPECT_EQ(sum.visible_pixels, frame.truth.links[link].visible_pixels) << Number(link);
    EXPECT_EQ(sum.alone_pixels, frame.truth.links[link].alone_pixels) << Number(link);
    seen_in_both += frame.truth.views[0][link].visible_points > 0 &&
                    frame.truth.views[1][link].visible_points > 0;
  }
  EXPECT_GE(seen_in_both, 3);  // the paper's cameras both see the painted links at least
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

// --write: only the named files, in every frame; a resume must name the same ones.
TEST(DatasetWriter, WritesOnlyTheFilesNamedAndResumesOnlyWithThem) {
  const fs::path dir = cylpose::testing::TestDir() / "data";
  Simulator sim(cylpose::testing::Ur5(), PaperRig(), SimulatorOptions{});
  const DatasetFiles depth_and_labels = ParseDatasetFiles("depth,label", "--write");
  {
    DatasetWriter writer(dir, sim.nominal_rig(), 6, DatasetWriter::Mode::kNew, nullptr,
                         depth_and_labels);
    writer.Write(Frame(sim, 0));
  }
  std::vector<std::string> held;
  for (const auto& entry : fs::directory_iterator(DatasetPaths(dir).frame_dir(0))) {
    held.push_back(entry.path().filename().string());
  }
  std::sort(held.begin(), held.end());
  EXPECT_EQ(held, (std::vector<std::string>{"camera1_depth.png", "camera1_label.png",
                                            "camera2_depth.png", "camera2_label.png"}));
  EXPECT_NO_THROW(DatasetWriter(dir, sim.nominal_rig(), 6, DatasetWriter::Mode::kResume, nullptr,
                                depth_and_labels));
  try {
    DatasetWriter(dir, sim.nominal_rig(), 6, DatasetWriter::Mode::kResume);
    FAIL() << "resumed with other files than the dataset holds";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--write"));
    EXPECT_THAT(e.what(), HasSubstr("000000"));
  }
}

TEST(DatasetWriter, WriteListsReadBackAndBadOnesAreNamed) {
  EXPECT_EQ(ToString(DatasetFiles{}), "pcd,depth,rgb,label");
  EXPECT_EQ(ParseDatasetFiles("label,pcd", "--write"), (DatasetFiles{true, false, false, true}));
  for (const std::string bad : {"", "pcd,", "pcd,pcd", "png", ",depth"}) {
    try {
      ParseDatasetFiles(bad, "--write");
      FAIL() << "'" << bad << "' accepted";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("--write")) << bad;
    }
  }
}

// frames.csv is rewritten at most once a second, so frames written within it are in the file
// only after Flush (or the writer's end); then it holds every row, sorted, as a reader sees it.
TEST(DatasetWriter, FramesCsvHoldsEveryFinishedFrameOnceFlushed) {
  const fs::path dir = cylpose::testing::TestDir() / "data";
  Simulator sim(cylpose::testing::Ur5(), PaperRig(), SimulatorOptions{});
  const DatasetPaths paths(dir);
  std::vector<RenderedFrame> frames;
  for (int f : {2, 0, 1}) frames.push_back(Frame(sim, f));
  auto rows = [&] {
    std::ifstream csv(paths.frames_csv());
    std::vector<std::string> lines;
    for (std::string line; std::getline(csv, line);) lines.push_back(line);
    return lines;
  };
  {
    DatasetWriter writer(dir, sim.nominal_rig(), 6);
    for (const RenderedFrame& f : frames) writer.Write(f);
    writer.Flush();
    const std::vector<std::string> lines = rows();
    ASSERT_EQ(lines.size(), 4u);
    EXPECT_EQ(lines[0], DatasetWriter::FramesCsvHeader(6, {"camera1", "camera2"}));
    for (int f = 0; f < 3; ++f) {
      EXPECT_EQ(lines[1 + f], DatasetWriter::FramesCsvRow(frames[(f + 1) % 3].truth, 2));
    }
  }
  {
    DatasetWriter writer(dir, sim.nominal_rig(), 6, DatasetWriter::Mode::kResume);
    writer.Write(Frame(sim, 3));
  }  // the writer's end flushes
  EXPECT_EQ(rows().size(), 5u);
}

}  // namespace
}  // namespace cylpose::simulator
