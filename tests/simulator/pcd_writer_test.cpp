// Our PCD writer against PCL's, the reference, in both encodings (binary_compressed against
// savePCDFileBinaryCompressed, binary against savePCDFileBinary): the same bytes, file for file,
// for clouds with holes, an odd size, a viewpoint, no points, and a rendered Kinect v2 view.
#include "simulator/internal/pcd_writer.h"

#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>

#include "core/files.h"
#include "simulator/simulator.h"
#include "tests/support/temp_dir.h"
#include "tests/support/ur5.h"

namespace cylpose::simulator {
namespace {
namespace fs = std::filesystem;

CloudXYZRGB RandomCloud(std::uint32_t width, std::uint32_t height, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> any(-5, 5);
  CloudXYZRGB cloud(width, height);
  for (pcl::PointXYZRGB& p : cloud) {
    const bool hole = rng() % 5 == 0;  // no return: NaN, as the simulator writes them
    const float nan = std::numeric_limits<float>::quiet_NaN();
    p.x = hole ? nan : any(rng);
    p.y = hole ? nan : any(rng);
    p.z = hole ? nan : any(rng);
    p.r = static_cast<std::uint8_t>(rng());
    p.g = static_cast<std::uint8_t>(rng());
    p.b = static_cast<std::uint8_t>(rng());
  }
  cloud.is_dense = false;
  return cloud;
}

// PCL's file of `cloud` in `encoding` (its writer for that DATA), into `path`.
void SavePcl(const fs::path& path, const CloudXYZRGB& cloud, PcdEncoding encoding) {
  const int result = encoding == PcdEncoding::kBinary
                         ? pcl::io::savePCDFileBinary(path.string(), cloud)
                         : pcl::io::savePCDFileBinaryCompressed(path.string(), cloud);
  ASSERT_EQ(result, 0) << path;
}

constexpr PcdEncoding kEncodings[] = {PcdEncoding::kBinaryCompressed, PcdEncoding::kBinary};

// PCL's file and ours for the same cloud, as bytes, in both encodings.
void ExpectSameBytesAsPcl(const CloudXYZRGB& cloud, const std::string& name) {
  const fs::path dir = cylpose::testing::TestDir();
  for (const PcdEncoding encoding : kEncodings) {
    const std::string tag = name + "_" + ToString(encoding);
    const fs::path pcl_file = dir / (tag + "_pcl.pcd"), ours = dir / (tag + "_ours.pcd");
    SavePcl(pcl_file, cloud, encoding);
    PcdScratch scratch;
    WritePcd(ours, cloud, encoding, &scratch);
    const std::string expected = ReadFileBytes(pcl_file), got = ReadFileBytes(ours);
    EXPECT_EQ(got.size(), expected.size()) << tag;
    EXPECT_TRUE(got == expected) << tag;
  }
}

TEST(PcdWriter, WritesTheBytesPclWrites) {
  ExpectSameBytesAsPcl(RandomCloud(37, 11, 1), "random");
  ExpectSameBytesAsPcl(RandomCloud(1, 1, 2), "one_point");
  CloudXYZRGB moved = RandomCloud(64, 3, 3);
  moved.sensor_origin_ = Eigen::Vector4f(0.125f, -1.5f, 2.0f / 3.0f, 0);
  moved.sensor_orientation_ = Eigen::Quaternionf(0.5f, -0.5f, 0.5f, 0.5f);
  ExpectSameBytesAsPcl(moved, "viewpoint");
  ExpectSameBytesAsPcl(CloudXYZRGB(), "empty");
}

// What the datasets hold: a rendered view (floor, robot, NaN background), twice through the same
// scratch buffers (the second cloud smaller, so a stale tail would show), in each encoding, the
// encodings taking turns in one scratch.
TEST(PcdWriter, WritesARenderedViewAsPclDoesWithReusedBuffers) {
  Simulator sim(cylpose::testing::Ur5(), PaperRig(), SimulatorOptions{});
  const RenderedFrame frame = sim.Render(0, cylpose::testing::Posture(30, -90, 0), {});
  const fs::path dir = cylpose::testing::TestDir();
  PcdScratch scratch;
  for (const CloudXYZRGB& cloud : {*frame.observation.views[0].cloud, RandomCloud(5, 7, 4)}) {
    for (const PcdEncoding encoding : kEncodings) {
      const fs::path pcl_file = dir / "pcl.pcd", ours = dir / "ours.pcd";
      SavePcl(pcl_file, cloud, encoding);
      WritePcd(ours, cloud, encoding, &scratch);
      EXPECT_TRUE(ReadFileBytes(ours) == ReadFileBytes(pcl_file))
          << cloud.size() << " points, " << ToString(encoding);
    }
  }
}

TEST(PcdWriter, NamesThePathItCannotWrite) {
  PcdScratch scratch;
  const fs::path missing = cylpose::testing::TestDir() / "no_such_folder" / "c.pcd";
  try {
    WritePcd(missing, RandomCloud(2, 2, 5), PcdEncoding::kBinaryCompressed, &scratch);
    FAIL() << "wrote into a folder that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": cannot write");
  }
}

}  // namespace
}  // namespace cylpose::simulator
