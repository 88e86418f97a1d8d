// Frames: truth counts, occlusion by an operator, the dataset writer and determinism.
#include "simulator/simulator.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <opencv2/imgcodecs.hpp>

#include "core/units.h"
#include "robots/urdf.h"
#include "simulator/dataset_writer.h"
#include "tests/support/temp_dir.h"
#include "tests/support/ur5.h"

namespace cylpose::simulator {
namespace {
namespace fs = std::filesystem;

using cylpose::testing::Posture;
using cylpose::testing::Ur5;

using cylpose::testing::TestDir;

std::string Slurp(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

TEST(Simulator, AnOperatorInFrontOfLinkTwoLowersItsVisibleFractionAndCountsMatchTheLabels) {
  SimulatorOptions options;
  options.seed = 9;
  Simulator sim(Ur5(), PaperRig(), options);
  // q1 = 60 turns link 2's housing side-on to camera 1 (at q1 = 0 it shows its lid).
  const Eigen::VectorXd q = Posture(60, -90, 0);
  const RenderedFrame free = sim.Render(0, q);
  // An operator 0.85 m in front of the base, between the arm and camera 1 (at y = -1.55).
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  X_BF.translation() = Eigen::Vector3d(0.1, -0.7, -0.7);
  const RenderedFrame occluded = sim.Render(0, q, HumanOperator(X_BF));
  const LinkTruth& before = free.truth.links[PaperLink::kShoulder];
  const LinkTruth& after = occluded.truth.links[PaperLink::kShoulder];
  std::printf("link 2: visible fraction %.3f -> %.3f, points %d -> %d\n", before.visible_fraction,
              after.visible_fraction, before.visible_points, after.visible_points);
  // Alone, the housing's inner half (inside the pan housing) would show too: about half of it
  // is visible unoccluded.
  EXPECT_GT(before.visible_fraction, 0.4);
  EXPECT_LT(after.visible_fraction, before.visible_fraction - 0.2);
  // What it would cover alone barely changes: the same jittered rays, except the few that are
  // re-cast with a grazing-incidence sigma, which depends on what the ray hit first.
  EXPECT_NEAR(after.alone_pixels, before.alone_pixels, 0.02 * before.alone_pixels);
  for (PaperLink link : kAllPaperLinks) {
    EXPECT_LE(free.truth.links[link].visible_pixels, free.truth.links[link].alone_pixels);
  }
  // Recount from the label images and clouds.
  for (const RenderedFrame* frame : {&free, &occluded}) {
    for (PaperLink link : kAllPaperLinks) {
      int points = 0, pixels = 0;
      for (size_t v = 0; v < frame->labels.size(); ++v) {
        const auto& cloud = *frame->observation.views[v].cloud;
        for (size_t i = 0; i < frame->labels[v].size(); ++i) {
          if (frame->labels[v][i] != Number(link)) continue;
          ++pixels;
          points += std::isfinite(cloud[i].z);
        }
      }
      EXPECT_EQ(points, frame->truth.links[link].visible_points) << "link " << Number(link);
      EXPECT_EQ(pixels, frame->truth.links[link].visible_pixels) << "link " << Number(link);
    }
  }
}

TEST(Simulator, ObservationCarriesTheNominalRigWhileRenderingUsesThePerturbedOne) {
  SimulatorOptions options;
  options.calibration_error = {1.0, 0.01};
  options.seed = 4;
  Simulator sim(Ur5(), PaperRig(), options);
  const RenderedFrame frame = sim.Render(0, Posture(10, -80, 20));
  ASSERT_EQ(frame.observation.views.size(), 2u);
  // The same frame rendered, without calibration error, from the perturbed rig as if it were the
  // nominal one: the same seed gives the same noise, so the images must be identical, and they
  // must differ from the nominal rig's. A simulator that rendered from the nominal rig (or
  // perturbed it again) fails the first; one that ignored the error, the second.
  SimulatorOptions exact = options;
  exact.calibration_error = {};
  Simulator from_true(Ur5(), sim.true_rig(), exact);
  Simulator from_nominal(Ur5(), PaperRig(), exact);
  const RenderedFrame truth = from_true.Render(0, Posture(10, -80, 20));
  const RenderedFrame nominal = from_nominal.Render(0, Posture(10, -80, 20));
  for (size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(frame.observation.views[c].X_BC.matrix(), PaperRig().cameras[c].X_BC.matrix());
    EXPECT_NE(sim.true_rig().cameras[c].X_BC.matrix(), PaperRig().cameras[c].X_BC.matrix());
    EXPECT_TRUE(frame.observation.views[c].depth_mm == truth.observation.views[c].depth_mm) << c;
    EXPECT_FALSE(frame.observation.views[c].depth_mm == nominal.observation.views[c].depth_mm) << c;
  }
}

// Rendering into a frame that held another one must give exactly what a fresh render gives:
// every pixel of every reused buffer is rewritten.
TEST(Simulator, ReusedBuffersGiveTheSameFrameAsFreshOnes) {
  SimulatorOptions options;
  options.seed = 77;
  options.threads = 2;
  Simulator sim(Ur5(), PaperRig(), options);
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  X_BF.translation() = Eigen::Vector3d(0.1, -0.7, -0.7);
  RenderedFrame reused;
  sim.Render(0, Posture(-60, -120, 70), HumanOperator(X_BF), &reused);  // different content
  sim.Render(1, Posture(30, -70, -20), {}, &reused);
  const RenderedFrame fresh = sim.Render(1, Posture(30, -70, -20));
  ASSERT_EQ(reused.observation.views.size(), fresh.observation.views.size());
  for (size_t v = 0; v < fresh.observation.views.size(); ++v) {
    const View& a = reused.observation.views[v];
    const View& b = fresh.observation.views[v];
    EXPECT_EQ(a.depth_mm, b.depth_mm);
    EXPECT_EQ(a.rgb, b.rgb);
    EXPECT_EQ(reused.labels[v], fresh.labels[v]);
    ASSERT_EQ(a.cloud->size(), b.cloud->size());
    int differing = 0;
    for (size_t i = 0; i < b.cloud->size(); ++i) {
      const pcl::PointXYZRGB &p = (*a.cloud)[i], &q = (*b.cloud)[i];
      const bool same_xyz = std::memcmp(p.data, q.data, sizeof(p.data)) == 0;
      const bool same_rgba = p.rgba == q.rgba;
      if (!(same_xyz && same_rgba) && differing++ < 3) {
        ADD_FAILURE() << "view " << v << " point " << i << ": " << p << " vs " << q;
      }
    }
    EXPECT_EQ(differing, 0);
  }
  for (PaperLink link : kAllPaperLinks) {
    EXPECT_EQ(reused.truth.links[link].visible_points, fresh.truth.links[link].visible_points);
    EXPECT_EQ(reused.truth.links[link].alone_pixels, fresh.truth.links[link].alone_pixels);
  }
}

// Renders `frames` frames into `dir` with `threads` threads (the two views in parallel, each on
// threads / 2 of them: 4 splits each view's rows in two) (and the lab's sensor:
// every ColourOptions artefact, which casts shadow rays and registers colour across rows, and
// multipath, which sums over the whole view's blocks).
void RenderDataset(const fs::path& dir, int threads, int frames, bool lab = false) {
  SimulatorOptions options;
  options.seed = 123;
  options.threads = threads;
  options.calibration_error = {0.5, 0.005};
  Rig rig = PaperRig();
  if (lab) {
    for (RigCamera& c : rig.cameras) {
      c.sensor.colour = ColourOptions::All();
      c.sensor.noise.multipath = true;
    }
  }
  Simulator sim(Ur5(), rig, options);
  DatasetWriter writer(dir, sim.nominal_rig(), 6);
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  for (int f = 0; f < frames; ++f) {
    X_BF.translation() = Eigen::Vector3d(-0.6 + 0.4 * f, -0.8, -0.7);
    writer.Write(sim.Render(f, Posture(-40 + 30 * f, -100 + 10 * f, 15 * f), HumanOperator(X_BF)));
  }
}

TEST(Simulator, SameSeedGivesTheSameBytesWhateverTheThreadCount) {
  for (const bool lab : {false, true}) {
    const fs::path dir = TestDir() / (lab ? "lab" : "ideal");
    RenderDataset(dir / "one_thread", 1, 3, lab);
    RenderDataset(dir / "two_threads", 2, 3, lab);
    RenderDataset(dir / "four_threads", 4, 3, lab);
    for (const char* other : {"two_threads", "four_threads"}) {
      int files = 0;
      for (const auto& entry : fs::recursive_directory_iterator(dir / "one_thread")) {
        if (!entry.is_regular_file()) continue;
        const fs::path relative = fs::relative(entry.path(), dir / "one_thread");
        ASSERT_TRUE(fs::exists(dir / other / relative)) << other << " " << relative;
        EXPECT_EQ(Slurp(entry.path()), Slurp(dir / other / relative)) << other << " " << relative;
        ++files;
      }
      EXPECT_EQ(files, 2 + 3 * 2 * 4);  // cameras.json, frames.csv; per frame and camera 4 files
    }
  }
}

TEST(Simulator, DatasetFilesAreWhatTheirReadersExpect) {
  const fs::path dir = TestDir();
  RenderDataset(dir, 1, 2);
  // No temporary leftovers.
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
  }
  // PCL reads the cloud back organized, with NaN where there is no return.
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  ASSERT_EQ(pcl::io::loadPCDFile(dir / "frames/000001/camera1.pcd", cloud), 0);
  EXPECT_EQ(cloud.width, 512u);
  EXPECT_EQ(cloud.height, 424u);
  EXPECT_FALSE(cloud.is_dense);
  const std::string header = Slurp(dir / "frames/000001/camera1.pcd").substr(0, 400);
  EXPECT_NE(header.find("DATA binary_compressed"), std::string::npos);
  // The depth PNG is 16-bit millimetres and agrees with the cloud's z.
  const cv::Mat depth =
      cv::imread((dir / "frames/000001/camera1_depth.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_16UC1);
  int valid = 0;
  for (int i = 0; i < depth.rows * depth.cols; ++i) {
    const std::uint16_t mm = depth.at<std::uint16_t>(i / depth.cols, i % depth.cols);
    if (mm == 0) {
      EXPECT_FALSE(std::isfinite(cloud[i].z));
      continue;
    }
    ++valid;
    EXPECT_NEAR(cloud[i].z, mm / 1000.0, 1e-6);  // float storage of a millimetre value
  }
  EXPECT_GT(valid, 10000);
  const cv::Mat rgb =
      cv::imread((dir / "frames/000001/camera1_rgb.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(rgb.type(), CV_8UC3);
  // frames.csv: the contract's columns first (more follow: every link, per camera) and one row
  // per frame.
  std::istringstream csv(Slurp(dir / "frames.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.substr(0, line.find(",link1_")),
            "frame,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,link2_visible_points,"
            "link2_visible_fraction,link3_visible_points,link3_visible_fraction,"
            "link5_visible_points,link5_visible_fraction");
  EXPECT_NE(line.find(",link8_visible_fraction_camera2"), std::string::npos);
  std::getline(csv, line);
  EXPECT_EQ(line.substr(0, 6), "0,-40,");
  std::getline(csv, line);
  EXPECT_EQ(line.substr(0, 6), "1,-10,");
  EXPECT_NE(Slurp(dir / "cameras.json").find("\"X_BC\""), std::string::npos);
}

}  // namespace
}  // namespace cylpose::simulator
