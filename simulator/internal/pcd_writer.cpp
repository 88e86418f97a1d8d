#include "simulator/internal/pcd_writer.h"

#include <cstdint>
#include <cstring>
#include <limits>
#include <locale>
#include <sstream>
#include <stdexcept>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/files.h"
#include "core/internal/lzf.h"

namespace cylpose::simulator {
namespace {

constexpr size_t kPointBytes = 16;  // x, y, z, rgb: 4 bytes each

// PCDWriter::generateHeader for pcl::PointXYZRGB, then the DATA line: the same stream
// formatting (classic locale, default precision) gives the same text for any viewpoint.
std::string Header(const CloudXYZRGB& cloud, PcdEncoding encoding) {
  std::ostringstream oss;
  oss.imbue(std::locale::classic());
  oss << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb"
      << "\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1";
  oss << "\nWIDTH " << cloud.width << "\nHEIGHT " << cloud.height << "\n";
  oss << "VIEWPOINT " << cloud.sensor_origin_[0] << " " << cloud.sensor_origin_[1] << " "
      << cloud.sensor_origin_[2] << " " << cloud.sensor_orientation_.w() << " "
      << cloud.sensor_orientation_.x() << " " << cloud.sensor_orientation_.y() << " "
      << cloud.sensor_orientation_.z() << "\n";
  oss << "POINTS " << cloud.size() << "\n";
  oss << "DATA " << ToString(encoding) << "\n";
  return oss.str();
}

// writeBinary's data: each point's fields, padding left out.
void EncodeBinary(const CloudXYZRGB& cloud, PcdScratch* scratch) {
  const std::string header = Header(cloud, PcdEncoding::kBinary);
  const size_t n = cloud.size();
  scratch->file.resize(header.size() + n * kPointBytes);
  char* out = scratch->file.data();
  std::memcpy(out, header.data(), header.size());
  out += header.size();
  for (size_t i = 0; i < n; ++i) {
    const pcl::PointXYZRGB& p = cloud.points[i];
    const float xyz[3] = {p.x, p.y, p.z};
    std::memcpy(out + i * kPointBytes, xyz, 12);
    std::memcpy(out + i * kPointBytes + 12, &p.rgba, 4);
  }
}

void EncodeBinaryCompressed(const CloudXYZRGB& cloud, PcdScratch* scratch) {
  const std::string header = Header(cloud, PcdEncoding::kBinaryCompressed);
  const size_t n = cloud.size();
  const size_t data_size = n * kPointBytes;
  if (data_size * 3 / 2 > std::numeric_limits<std::uint32_t>::max()) {
    throw std::runtime_error("a cloud of " + std::to_string(n) +
                             " points exceeds what a binary_compressed PCD can hold");
  }
  // Planes x, y, z, rgb (PCL's "XXYYZZRGBRGB", which compresses better than the points).
  scratch->planes.resize(data_size);
  float* x = reinterpret_cast<float*>(scratch->planes.data());
  float *y = x + n, *z = y + n;
  std::uint32_t* rgb = reinterpret_cast<std::uint32_t*>(z + n);
  for (size_t i = 0; i < n; ++i) {
    const pcl::PointXYZRGB& p = cloud.points[i];
    x[i] = p.x;
    y[i] = p.y;
    z[i] = p.z;
    rgb[i] = p.rgba;
  }
  // The file: header, compressed size, uncompressed size, the LZF stream.
  const size_t bound = static_cast<size_t>(static_cast<float>(data_size) * 1.5f);
  scratch->file.resize(header.size() + 8 + bound);
  char* out = scratch->file.data();
  std::memcpy(out, header.data(), header.size());
  std::uint32_t sizes[2] = {0, 0};
  if (data_size != 0) {
    sizes[0] = static_cast<std::uint32_t>(cylpose::internal::LzfCompress(
        scratch->planes.data(), data_size, out + header.size() + 8, bound));
    if (sizes[0] == 0) throw std::runtime_error("the cloud's data does not compress");
    sizes[1] = static_cast<std::uint32_t>(data_size);
  }
  std::memcpy(out + header.size(), sizes, 8);
  scratch->file.resize(header.size() + 8 + sizes[0]);
}

}  // namespace

void EncodePcd(const CloudXYZRGB& cloud, PcdEncoding encoding, PcdScratch* scratch) {
  if (encoding == PcdEncoding::kBinary) {
    EncodeBinary(cloud, scratch);
  } else {
    EncodeBinaryCompressed(cloud, scratch);
  }
}

void WritePcd(const std::filesystem::path& path, const CloudXYZRGB& cloud, PcdEncoding encoding,
              PcdScratch* scratch) {
  try {
    EncodePcd(cloud, encoding, scratch);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
  WriteFileBytes(path, scratch->file.data(), scratch->file.size());
}

}  // namespace cylpose::simulator
