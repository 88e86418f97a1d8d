#pragma once
// The dataset's clouds written as PCL's PCDWriter::writeBinaryCompressed writes them, byte for
// byte (the header, the fields transposed into planes x, y, z, rgb, PCL's LZF), in a fraction
// of its time: PCL copies field by field through memcpy calls of 4 bytes, allocates its buffers
// per call and takes a file lock; this transposes with plain loads, reuses its buffers and
// writes the file in one call. PCL's writer stays the reference in the tests. Internal to
// simulator/.

#include <filesystem>
#include <string>
#include <vector>

#include "core/observation.h"

namespace cylpose::simulator {

// Buffers one writer reuses from cloud to cloud (one per thread that writes).
struct PcdScratch {
  std::vector<char> planes;  // the cloud's fields, plane after plane
  std::vector<char> file;    // header, sizes and compressed data
};

// Writes `cloud` to `path` as DATA binary_compressed; std::runtime_error naming the path when
// the file cannot be written or the data does not compress into PCL's bound (1.5 x its size).
void WritePcdBinaryCompressed(const std::filesystem::path& path, const CloudXYZRGB& cloud,
                              PcdScratch* scratch);

// The bytes that call writes (for tests and benchmarks: no file).
void EncodePcdBinaryCompressed(const CloudXYZRGB& cloud, PcdScratch* scratch);

}  // namespace cylpose::simulator
