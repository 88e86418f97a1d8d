#pragma once
// The dataset's clouds written as PCL's PCDWriter::writeBinaryCompressed (the header, the
// fields transposed into planes x, y, z, rgb, LZF as PCL's: core/internal/lzf.h) or writeBinary
// (the header, each point's x, y, z, rgb) writes them, byte for byte, in a fraction of its time:
// PCL copies field by field through memcpy calls of 4 bytes, allocates its buffers per call and
// takes a file lock; this copies with plain loads, reuses its buffers and writes the file in one
// call. PCL's writers stay the reference in the tests. Internal to simulator/.

#include <filesystem>
#include <string>
#include <vector>

#include "core/internal/byte_buffer.h"
#include "core/observation.h"
#include "simulator/dataset_writer.h"

namespace cylpose::simulator {

// Buffers one writer reuses from cloud to cloud (one per thread that writes).
struct PcdScratch {
  UninitializedVector<char> planes;  // the cloud's fields, plane after plane
  UninitializedVector<char> file;    // header, sizes and compressed data
};

// Writes `cloud` to `path` as DATA binary_compressed or binary; std::runtime_error naming the
// path when the file cannot be written or compressed data does not fit PCL's bound (1.5 x its
// size).
void WritePcd(const std::filesystem::path& path, const CloudXYZRGB& cloud, PcdEncoding encoding,
              PcdScratch* scratch);

// The bytes that call writes, in scratch->file (for tests and benchmarks: no file).
void EncodePcd(const CloudXYZRGB& cloud, PcdEncoding encoding, PcdScratch* scratch);

}  // namespace cylpose::simulator
