#include "core/internal/png.h"

#include <csetjmp>
#include <stdexcept>
#include <string>

#include <png.h>
#include <zlib.h>

#include "core/files.h"

namespace cylpose {
namespace {

void Append(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}

void Flush(png_structp) {}

[[noreturn]] void Error(png_structp png, png_const_charp message) {
  *static_cast<std::string*>(png_get_error_ptr(png)) = message;
  png_longjmp(png, 1);
}

void Warning(png_structp, png_const_charp) {}

// Encodes into `out`; false with `error` set when libpng fails. No C++ object with a destructor
// lives across the setjmp.
bool Encode(const PngImage& image, std::vector<std::uint8_t>* out, std::string* error) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, error, &Error, &Warning);
  if (png == nullptr) {
    *error = "cannot create libpng's writer";
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png)) != 0) {
    if (error->empty()) *error = "libpng failed";
    png_destroy_write_struct(&png, info ? &info : nullptr);
    return false;
  }
  png_set_write_fn(png, out, &Append, &Flush);
  // OpenCV's settings for a call without parameters ("tune parameters for speed").
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_set_compression_level(png, Z_BEST_SPEED);
  png_set_compression_strategy(png, Z_RLE);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), image.bit_depth,
               image.channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (image.bgr) png_set_bgr(png);
  if (image.bit_depth == 16) png_set_swap(png);  // PNG is big-endian; this machine is not
  const size_t row_bytes =
      static_cast<size_t>(image.width) * image.channels * (image.bit_depth / 8);
  const auto* pixels = static_cast<const std::uint8_t*>(image.pixels);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png, const_cast<png_bytep>(pixels + y * row_bytes));
  }
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

std::vector<std::uint8_t> EncodePng(const PngImage& image) {
  if (image.pixels == nullptr || image.width <= 0 || image.height <= 0 ||
      (image.channels != 1 && image.channels != 3) ||
      (image.bit_depth != 8 && image.bit_depth != 16)) {
    throw std::invalid_argument("EncodePng: not an 8- or 16-bit grey or colour image");
  }
  std::vector<std::uint8_t> out;
  out.reserve(static_cast<size_t>(image.width) * image.height * image.channels / 2 + 1024);
  std::string error;
  if (!Encode(image, &out, &error)) throw std::runtime_error("PNG: " + error);
  return out;
}

void WritePng(const std::filesystem::path& path, const PngImage& image) {
  const std::vector<std::uint8_t> bytes = EncodePng(image);
  WriteFileBytes(path, bytes.data(), bytes.size());
}

}  // namespace cylpose
