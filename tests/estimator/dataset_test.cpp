// The dataset reader on good and bad directories.
#include "estimator/dataset.h"

#include <cstring>
#include <fstream>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <pcl/common/io.h>

#include "core/error.h"
#include "tests/support/temp_dir.h"

namespace cylpose::estimator {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TestDir;

const char* kCamera = R"({"name": "c1", "width_px": 4, "height_px": 3, "fx_px": 365.5,
  "fy_px": 365.5, "cx_px": 1.5, "cy_px": 1.0, "distortion": [0, 0, 0, 0, 0],
  "X_BC": [1,0,0,0.5, 0,1,0,0, 0,0,1,0, 0,0,0,1]})";

std::string ErrorOpening(const std::string& cameras_json) {
  const fs::path dir = TestDir();
  std::ofstream(dir / "cameras.json") << cameras_json;
  try {
    OpenDataset(dir);
  } catch (const InputError& e) {
    const std::string message = e.what();
    return message.substr(message.find("cameras.json"));
  }
  return "no error";
}

std::string WithCameraField(const std::string& key, const std::string& value) {
  std::string camera = kCamera;
  const size_t at = camera.find("\"" + key + "\"");
  const size_t colon = camera.find(':', at), end = camera.find_first_of(",}", colon);
  size_t stop = end;
  if (camera[colon + 2] == '[') stop = camera.find(']', colon) + 1;
  camera.replace(colon + 1, stop - colon - 1, " " + value);
  return R"({"cameras": [)" + camera + "]}";
}

TEST(OpenDataset, BadCameraFilesNameTheFieldAndTheProblem) {
  struct Case {
    std::string json, message;
  };
  const std::vector<Case> cases = {
      {"{", "cameras.json: not valid JSON"},
      {"{}", "cameras.json: cameras: missing"},
      {R"({"cameras": []})", "cameras.json: cameras: must be a non-empty list"},
      {R"({"cameras": [{}]})", "cameras.json: cameras[0].name: missing"},
      {WithCameraField("name", "7"), "cameras[0].name: must be a non-empty string"},
      {WithCameraField("name", "\"../x\""), "cameras[0].name: must not name a path"},
      {WithCameraField("width_px", "\"512\""), "cameras[0].width_px: must be an integer"},
      {WithCameraField("width_px", "-4"), "cameras[0].width_px: must be 1 to 16384"},
      {WithCameraField("height_px", "0"), "cameras[0].height_px: must be 1 to 16384"},
      {WithCameraField("fx_px", "0"), "cameras[0]: fx_px: must be > 0, got 0"},
      {WithCameraField("fy_px", "\"NaN\""), "cameras[0].fy_px: must be a number"},
      {WithCameraField("cx_px", "1e999"), "cameras.json: not valid JSON"},
      {WithCameraField("distortion", "[0, 0]"), "cameras[0].distortion: must be 5 numbers"},
      {WithCameraField("X_BC", "[1, 0, 0]"), "cameras[0].X_BC: must be 16 numbers"},
      {WithCameraField("X_BC", "[2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]"),
       "cameras[0].X_BC: is not a rigid transform"},
      {WithCameraField("X_BC", "[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1]"),
       "cameras[0].X_BC: last row must be 0 0 0 1"},
      {R"({"cameras": [)" + std::string(kCamera) + "," + kCamera + "]}",
       "cameras[1].name: duplicate camera name 'c1'"},
  };
  for (const Case& c : cases) EXPECT_THAT(ErrorOpening(c.json), HasSubstr(c.message)) << c.json;
}

TEST(OpenDataset, AcceptsABareListAndListsOnlyFrameFolders) {
  const fs::path dir = TestDir();
  std::ofstream(dir / "cameras.json") << "[" << kCamera << "]";
  for (const char* name : {"000002", "000010", "000003.tmp", "notes"}) {
    fs::create_directories(dir / "frames" / name);
  }
  const Dataset d = OpenDataset(dir);
  ASSERT_EQ(d.cameras.size(), 1u);
  EXPECT_EQ(d.cameras[0].X_BC.translation().x(), 0.5);
  EXPECT_EQ(d.frames, (std::vector<int>{2, 10}));
  EXPECT_THROW(OpenDataset(dir / "nope"), InputError);
}

TEST(ReadFrame, ChecksTheCloudsAgainstTheCameras) {
  const fs::path dir = TestDir();
  std::ofstream(dir / "cameras.json") << "[" << kCamera << "]";
  fs::create_directories(dir / "frames/000000");
  fs::create_directories(dir / "frames/000001");
  fs::create_directories(dir / "frames/000002");
  pcl::PointCloud<pcl::PointXYZRGB> organized(4, 3), wrong(5, 3), loose;
  for (int i = 0; i < 7; ++i) loose.push_back(pcl::PointXYZRGB());
  pcl::io::savePCDFileBinaryCompressed((dir / "frames/000000/c1.pcd").string(), organized);
  pcl::io::savePCDFileBinaryCompressed((dir / "frames/000001/c1.pcd").string(), wrong);
  pcl::io::savePCDFileBinary((dir / "frames/000002/c1.pcd").string(), loose);
  const Dataset d = OpenDataset(dir);
  EXPECT_EQ(ReadFrame(d, 0).views.at(0).cloud->size(), 12u);
  EXPECT_EQ(ReadFrame(d, 2).views.at(0).cloud->size(), 7u);  // unorganized, from another tool
  try {
    ReadFrame(d, 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("000001/c1.pcd: WIDTH/HEIGHT: is 5 x 3, camera 'c1' is 4 x 3"));
  }
  EXPECT_THROW(ReadFrame(d, 3), InputError);  // no such frame: file not found
  // A header that claims two billion points is refused before anything is allocated.
  std::ofstream(dir / "frames/000000/c1.pcd", std::ios::trunc)
      << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
         "WIDTH 2000000000\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2000000000\nDATA binary\n";
  try {
    ReadFrame(d, 0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("2000000000 points claimed"));
  }
}

// Point i's x, y, z, w and rgba, as bits (NaN equal to itself).
std::vector<std::uint32_t> Bits(const CloudXYZRGB& cloud) {
  std::vector<std::uint32_t> bits;
  for (const pcl::PointXYZRGB& p : cloud) {
    std::uint32_t b[5];
    std::memcpy(b, p.data, 16);
    b[4] = p.rgba;
    bits.insert(bits.end(), b, b + 5);
  }
  return bits;
}

// Frame after frame into one observation, in every encoding, with and without colour: each
// read is what a fresh ReadFrame gives, bit for bit (a reused cloud keeps nothing of the frame
// before it: NaN where that one had a point, black where it had colour); a cloud someone still
// holds is left as it was, and a covariance a tracker set is gone.
TEST(FrameReader, ReadsEachFrameIntoTheSameObservationAsAFreshRead) {
  const fs::path dir = TestDir();
  std::ofstream(dir / "cameras.json") << "[" << kCamera << "]";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int f = 0; f < 4; ++f) {
    pcl::PointCloud<pcl::PointXYZRGB> cloud(4, 3);
    for (int i = 0; i < 12; ++i) {
      pcl::PointXYZRGB& p = cloud[i];
      const bool hole = (i + f) % 3 == 0;
      p.x = hole ? nan : 0.25f * i + f;
      p.y = hole ? nan : -0.5f * i;
      p.z = hole ? nan : 1.0f + f;
      p.r = static_cast<std::uint8_t>(20 * i + f);
      p.g = static_cast<std::uint8_t>(7 * i);
      p.b = static_cast<std::uint8_t>(255 - i);
    }
    const std::string path = (dir / "frames" / ("00000" + std::to_string(f)) / "c1.pcd").string();
    fs::create_directories(fs::path(path).parent_path());
    if (f == 0) pcl::io::savePCDFileBinaryCompressed(path, cloud);
    if (f == 1) pcl::io::savePCDFileBinary(path, cloud);
    if (f == 2) pcl::io::savePCDFileASCII(path, cloud);
    if (f == 3) {  // no colour field: black
      pcl::PointCloud<pcl::PointXYZ> xyz;
      pcl::copyPointCloud(cloud, xyz);
      pcl::io::savePCDFileBinary(path, xyz);
    }
  }
  const Dataset d = OpenDataset(dir);
  FrameReader reader(d);
  Observation observation;
  std::shared_ptr<CloudXYZRGB> held;
  std::vector<std::uint32_t> held_bits;
  for (int f : {0, 1, 2, 3, 0, 3, 1}) {
    reader.Read(f, &observation);
    ASSERT_EQ(observation.views.size(), 1u);
    const View& view = observation.views[0];
    const Observation fresh = ReadFrame(d, f);
    EXPECT_EQ(view.camera_name, "c1");
    EXPECT_TRUE(view.X_BC.isApprox(fresh.views[0].X_BC));
    EXPECT_TRUE(view.X_BC_covariance.isZero()) << "frame " << f;
    EXPECT_EQ(view.cloud->width, 4u);
    EXPECT_EQ(view.cloud->height, 3u);
    EXPECT_EQ(Bits(*view.cloud), Bits(*fresh.views[0].cloud)) << "frame " << f;
    if (held) {
      EXPECT_EQ(Bits(*held), held_bits) << "a held cloud was overwritten";
    }
    if (f == 1) {  // hold this one; the next reads must not write into it
      held = view.cloud;
      held_bits = Bits(*held);
    }
    observation.views[0].X_BC_covariance.setIdentity();  // as a tracker would
  }
}

}  // namespace
}  // namespace cylpose::estimator
