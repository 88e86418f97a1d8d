#pragma once
// PNG files as OpenCV 4.6's cv::imwrite / cv::imencode write them with no parameters, byte for
// byte (libpng: the SUB filter, zlib level 1, the RLE strategy, 16-bit samples swapped from this
// machine's little-endian order), through libpng itself: OpenCV's imgcodecs brings 139 shared
// libraries (GDAL, DICOM, video codecs), and loading them doubled every cylpose process's
// start-up (0.32 s against 0.16 s with libpng alone, farm-bench). OpenCV stays the reference in
// the tests (tests/core/png_test.cpp). Internal to cylpose's libraries.

#include <cstdint>
#include <filesystem>
#include <vector>

namespace cylpose {

struct PngImage {
  const void* pixels{nullptr};  // row-major, rows `width * channels` samples apart
  int width{0}, height{0};
  int channels{1};   // 1 grey, 3 colour
  int bit_depth{8};  // 8 or 16 (16: native uint16_t samples)
  bool bgr{false};   // colour samples in B, G, R order (OpenCV's), written as RGB
};

// The file's bytes; std::runtime_error when libpng fails.
std::vector<std::uint8_t> EncodePng(const PngImage& image);

// Writes the file; std::runtime_error naming the path when it cannot.
void WritePng(const std::filesystem::path& path, const PngImage& image);

}  // namespace cylpose
