// The dataset reader on good and bad directories.
#include "estimator/dataset.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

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

}  // namespace
}  // namespace cylpose::estimator
