// Our PNG writer against OpenCV's cv::imencode / cv::imwrite with no parameters, the reference:
// the same bytes for the dataset's three images (16-bit depth with holes, RGB colour, 8-bit
// labels) and the overlay's BGR image, and a path it cannot write named.
#include "core/internal/png.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/files.h"
#include "tests/support/temp_dir.h"

namespace cylpose {
namespace {

// Smooth with noise and runs of zeros, as a depth image is (and as a deflate stream sees it).
cv::Mat Image(int type, int width, int height, std::uint32_t seed) {
  std::mt19937 rng(seed);
  cv::Mat m(height, width, type);
  const int channels = m.channels();
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width * channels; ++x) {
      const bool hole = (x / 37 + y / 23) % 5 == 0;
      const double value = hole ? 0 : 400 + 3 * x + 2 * y + static_cast<int>(rng() % 7);
      if (m.depth() == CV_16U) {
        m.ptr<std::uint16_t>(y)[x] = static_cast<std::uint16_t>(value);
      } else {
        m.ptr<std::uint8_t>(y)[x] = static_cast<std::uint8_t>(static_cast<int>(value) % 256);
      }
    }
  }
  return m;
}

std::vector<std::uint8_t> OpenCv(const cv::Mat& m) {
  std::vector<std::uint8_t> png;
  EXPECT_TRUE(cv::imencode(".png", m, png));
  return png;
}

TEST(Png, EncodesTheBytesOpenCvEncodes) {
  const cv::Mat depth = Image(CV_16UC1, 512, 424, 1);
  EXPECT_EQ(EncodePng({depth.data, depth.cols, depth.rows, 1, 16}), OpenCv(depth));
  const cv::Mat label = Image(CV_8UC1, 97, 31, 2);
  EXPECT_EQ(EncodePng({label.data, label.cols, label.rows, 1, 8}), OpenCv(label));
  // The dataset's colour is RGB; OpenCV is handed it as BGR, as cv::imwrite needs.
  const cv::Mat rgb = Image(CV_8UC3, 512, 424, 3);
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  EXPECT_EQ(EncodePng({rgb.data, rgb.cols, rgb.rows, 3, 8}), OpenCv(bgr));
  // The overlay draws in BGR.
  EXPECT_EQ(EncodePng({bgr.data, bgr.cols, bgr.rows, 3, 8, /*bgr=*/true}), OpenCv(bgr));
}

TEST(Png, WritesTheFileOpenCvWrites) {
  const auto dir = testing::TestDir();
  const cv::Mat depth = Image(CV_16UC1, 64, 48, 4);
  ASSERT_TRUE(cv::imwrite((dir / "opencv.png").string(), depth));
  WritePng(dir / "ours.png", {depth.data, depth.cols, depth.rows, 1, 16});
  EXPECT_TRUE(ReadFileBytes(dir / "ours.png") == ReadFileBytes(dir / "opencv.png"));
  const auto missing = dir / "no_such_folder" / "x.png";
  try {
    WritePng(missing, {depth.data, depth.cols, depth.rows, 1, 16});
    FAIL() << "wrote into a folder that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": cannot write");
  }
  EXPECT_THROW(EncodePng({depth.data, depth.cols, depth.rows, 2, 16}), std::invalid_argument);
}

}  // namespace
}  // namespace cylpose
