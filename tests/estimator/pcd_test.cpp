// Our PCD reader against PCL's, the reference: clouds PCL writes in each of its three encodings
// read back point for point the same; and what our reader refuses.
#include "estimator/internal/pcd.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>

#include "core/error.h"
#include "tests/support/temp_dir.h"

namespace cylpose::estimator {
namespace {
using ::testing::HasSubstr;

CloudXYZRGB RandomCloud(std::uint32_t width, std::uint32_t height) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> any(-5, 5);
  CloudXYZRGB cloud(width, height);
  for (pcl::PointXYZRGB& p : cloud) {
    const bool hole = rng() % 5 == 0;  // no return: NaN, as the simulator writes them
    p.x = hole ? std::numeric_limits<float>::quiet_NaN() : any(rng);
    p.y = hole ? std::numeric_limits<float>::quiet_NaN() : any(rng);
    p.z = hole ? std::numeric_limits<float>::quiet_NaN() : any(rng);
    p.r = static_cast<std::uint8_t>(rng());
    p.g = static_cast<std::uint8_t>(rng());
    p.b = static_cast<std::uint8_t>(rng());
  }
  cloud.is_dense = false;
  return cloud;
}

bool SameFloat(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

TEST(Pcd, ReadsWhatPclWritesAsPclReadsIt) {
  const auto dir = testing::TestDir();
  const CloudXYZRGB written = RandomCloud(37, 11);
  for (const char* encoding : {"ascii", "binary", "binary_compressed"}) {
    const auto path = dir / (std::string(encoding) + ".pcd");
    pcl::PCDWriter writer;
    const std::string e = encoding;
    if (e == "ascii") writer.writeASCII(path.string(), written, 9);
    if (e == "binary") writer.writeBinary(path.string(), written);
    if (e == "binary_compressed") writer.writeBinaryCompressed(path.string(), written);
    CloudXYZRGB pcl_read, ours;
    ASSERT_EQ(pcl::io::loadPCDFile(path.string(), pcl_read), 0) << encoding;
    const PcdHeader header = ReadPcdHeader(path);
    EXPECT_EQ(header.data, encoding);
    ReadPcdPoints(path, header, &ours);
    ASSERT_EQ(ours.width, pcl_read.width) << encoding;
    ASSERT_EQ(ours.height, pcl_read.height) << encoding;
    for (size_t i = 0; i < ours.size(); ++i) {
      const pcl::PointXYZRGB &a = ours[i], &b = pcl_read[i];
      ASSERT_TRUE(SameFloat(a.x, b.x) && SameFloat(a.y, b.y) && SameFloat(a.z, b.z))
          << encoding << " point " << i;
      ASSERT_TRUE(a.r == b.r && a.g == b.g && a.b == b.b) << encoding << " point " << i;
    }
  }
}

TEST(Pcd, RefusesCutAndInconsistentFiles) {
  const auto dir = testing::TestDir();
  const CloudXYZRGB written = RandomCloud(8, 4);
  const auto good = dir / "good.pcd";
  pcl::PCDWriter().writeBinaryCompressed(good.string(), written);
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto expect_refused = [&](const std::string& contents, const std::string& message) {
    const auto path = dir / "bad.pcd";
    std::ofstream(path, std::ios::binary | std::ios::trunc) << contents;
    try {
      CloudXYZRGB cloud;
      ReadPcdPoints(path, ReadPcdHeader(path), &cloud);
      ADD_FAILURE() << "accepted: " << message;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(message));
    }
  };
  expect_refused(bytes.substr(0, bytes.size() - 7), "DATA: compressed size beyond the end");
  std::string points = bytes;
  points.replace(points.find("POINTS 32"), 9, "POINTS 33");
  expect_refused(points, "POINTS: must be WIDTH x HEIGHT");
  std::string fields = bytes;
  fields.replace(fields.find("FIELDS x y z"), 12, "FIELDS x y w");
  expect_refused(fields, "FIELDS: must include x, y and z");
  std::string size = bytes;
  size.replace(size.find("SIZE 4"), 6, "SIZE 3");
  expect_refused(size, "SIZE: sizes must be 1, 2, 4 or 8");
  std::string garbage = bytes;
  garbage.replace(garbage.find("VERSION"), 7, "VERSwid");
  expect_refused(garbage, "header: unknown line 'VERSwid");
  std::string lzf = bytes;
  const size_t data = lzf.find("DATA binary_compressed\n") + 23;
  for (size_t i = data + 8; i < lzf.size(); ++i) lzf[i] = static_cast<char>(0xe0);
  expect_refused(lzf, "DATA: does not decompress");
}

}  // namespace
}  // namespace cylpose::estimator
