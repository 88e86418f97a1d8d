#pragma once
// Our own PCD reader (x y z and colour, the fields the estimator uses) for the dataset's clouds:
// PCL's PCDReader crashes on some malformed headers (found by fuzz/fuzz_dataset) and allocates
// whatever a header claims. This one checks every header field and every size against the file
// before it reads, and reads DATA ascii, binary and binary_compressed (LZF: core/internal/lzf.h) as
// PCL writes them; PCL's reader stays the reference in the tests. Internal to estimator/.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/observation.h"

namespace cylpose::estimator {

struct PcdField {
  std::string name;
  int size{4};     // bytes per element: 1, 2, 4 or 8
  char type{'F'};  // F float, U unsigned, I signed
  int count{1};
};

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width{0}, height{0}, points{0};
  std::string data;              // ascii, binary or binary_compressed
  std::uint64_t data_offset{0};  // where the data starts in the file
};

// The header; InputError(path, the field, the problem) when it is malformed or inconsistent
// (POINTS != WIDTH x HEIGHT, no x, y or z float field, a size that is not 1, 2, 4 or 8, ...).
PcdHeader ReadPcdHeader(const std::filesystem::path& path);

// The file's bytes, kept by a reader from file to file (binary: the points; binary_compressed:
// the stream, then the planes it decompresses to).
struct PcdBuffers {
  std::vector<char> raw, packed;
};

// The points the header describes, organized as WIDTH x HEIGHT, into *cloud (a cloud of that
// many points is overwritten, not reallocated); colour from an rgb or rgba field (black without
// one), alpha 255. InputError when the data is cut short or does not decode. `buffers`: reused
// when given.
void ReadPcdPoints(const std::filesystem::path& path, const PcdHeader& header, CloudXYZRGB* cloud,
                   PcdBuffers* buffers = nullptr);

}  // namespace cylpose::estimator
