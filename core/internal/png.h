#pragma once
// PNG files of 8- or 16-bit grey or colour images, encoded here: the SUB filter (as OpenCV 4.6's
// cv::imwrite without parameters), then deflate with zlib's run-length parse (Z_RLE: a copy only
// of the byte before, 3 to 258 long) and a dynamic Huffman code per block of 16,384 symbols, as
// zlib's level 1 blocks. The same parse as the OpenCV/libpng file, so no larger (the tests hold it
// to 1 % over), in a fifth of the time (BM_Write/png/ours: a paper-rig view's three images 0.88
// against 4.91 ms): zlib's general deflate and libpng were 25 % of `cylpose render`'s cycles
// (reports/performance.md, session 32). zlib gives the chunks' crc32; adler32 is ours (zlib's,
// 16 bytes a step: 0.064 against zlib 1.2.13's 0.353 ms over a view's 1.3 MB, session 32). OpenCV's
// decoder is the reference in the tests (tests/core/png_test.cpp: every image decoded by it to the
// same pixels). Internal to cylpose's libraries.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/internal/byte_buffer.h"

namespace cylpose {

struct PngImage {
  const void* pixels{nullptr};  // row-major, rows `width * channels` samples apart
  int width{0}, height{0};
  int channels{1};   // 1 grey, 3 colour
  int bit_depth{8};  // 8 or 16 (16: native uint16_t samples)
  bool bgr{false};   // colour samples in B, G, R order (OpenCV's), written as RGB
};

// Buffers an encoder reuses from image to image (a caller encoding many images keeps one per
// thread; their sizes settle at the largest image's).
struct PngScratch {
  UninitializedVector<std::uint8_t>
      filtered;  // the zlib stream's input: rows, each a filter byte first
  UninitializedVector<std::uint16_t>
      symbols;                             // a block's parse: literal bytes, or 256 + length - 3
  UninitializedVector<std::uint8_t> file;  // the file's bytes
};

// The file's bytes; std::invalid_argument when the image is not one of the kinds above.
std::vector<std::uint8_t> EncodePng(const PngImage& image);
// The same bytes into scratch->file.
void EncodePng(const PngImage& image, PngScratch* scratch);

// Writes the file; std::runtime_error naming the path when it cannot.
void WritePng(const std::filesystem::path& path, const PngImage& image,
              PngScratch* scratch = nullptr);

namespace internal {
// Huffman code lengths of at most max_bits (<= 15) for the n (<= 286) frequencies: a complete
// code (Kraft's sum exactly 1) over the symbols used, at least two (one unused added if need
// be), of minimum redundancy when no length needs limiting. The encoder's; declared for its
// tests.
void HuffmanCodeLengths(const std::uint32_t* freq, int n, int max_bits, std::uint8_t* lengths);
// zlib's adler32 of p[0, n), as zlib computes it (the tests' reference).
std::uint32_t Adler32(const std::uint8_t* p, std::size_t n);
}  // namespace internal

}  // namespace cylpose
