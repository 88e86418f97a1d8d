// Our PNG writer against OpenCV's PNG codec (libpng and zlib), the reference: every image,
// of every kind and size the encoder's paths divide by, decodes by cv::imdecode to the pixels it
// was made from; on images like the dataset's, the file is about the size of cv::imencode's
// (the same parse); the Huffman code lengths are complete, limited and of minimum redundancy;
// and a path it cannot write is named.
#include "core/internal/png.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <queue>
#include <random>
#include <utility>

#include <gtest/gtest.h>
#include <zlib.h>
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

// Every sample drawn by `draw(x, y, channel)`.
cv::Mat Drawn(int type, int width, int height, const std::function<int(int, int, int)>& draw) {
  cv::Mat m(height, width, type);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int c = 0; c < m.channels(); ++c) {
        const int v = draw(x, y, c);
        if (m.depth() == CV_16U) {
          m.ptr<std::uint16_t>(y)[x * m.channels() + c] = static_cast<std::uint16_t>(v);
        } else {
          m.ptr<std::uint8_t>(y)[x * m.channels() + c] = static_cast<std::uint8_t>(v);
        }
      }
    }
  }
  return m;
}

PngImage Of(const cv::Mat& m, bool bgr = false) {
  return {m.data, m.cols, m.rows, m.channels(), m.depth() == CV_16U ? 16 : 8, bgr};
}

// What OpenCV decodes our file of `m` (RGB order unless bgr) to, in m's own channel order.
cv::Mat RoundTrip(const cv::Mat& m, bool bgr = false) {
  const std::vector<std::uint8_t> png = EncodePng(Of(m, bgr));
  cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  if (!decoded.empty() && m.channels() == 3 && !bgr)
    cv::cvtColor(decoded, decoded, cv::COLOR_BGR2RGB);
  return decoded;
}

void ExpectSamePixels(const cv::Mat& want, const cv::Mat& got, const std::string& what) {
  ASSERT_FALSE(got.empty()) << what << ": OpenCV cannot decode the file";
  ASSERT_EQ(got.type(), want.type()) << what;
  ASSERT_EQ(got.size(), want.size()) << what;
  EXPECT_EQ(cv::norm(got, want, cv::NORM_INF), 0) << what;
}

TEST(Png, OpenCvDecodesEveryKindOfImageToItsPixels) {
  std::mt19937 rng(7);
  const auto noise = [&](int, int, int) { return static_cast<int>(rng() & 0xFFFF); };
  ExpectSamePixels(Image(CV_16UC1, 512, 424, 1), RoundTrip(Image(CV_16UC1, 512, 424, 1)), "depth");
  ExpectSamePixels(Image(CV_8UC1, 97, 31, 2), RoundTrip(Image(CV_8UC1, 97, 31, 2)), "label");
  const cv::Mat rgb = Image(CV_8UC3, 512, 424, 3);
  ExpectSamePixels(rgb, RoundTrip(rgb), "rgb");
  ExpectSamePixels(rgb, RoundTrip(rgb, /*bgr=*/true), "bgr");
  // Incompressible: every literal, 256 of them, no run; and 16-bit noise.
  const cv::Mat grey_noise = Drawn(CV_8UC1, 640, 480, noise);
  ExpectSamePixels(grey_noise, RoundTrip(grey_noise), "8-bit noise");
  const cv::Mat depth_noise = Drawn(CV_16UC1, 333, 77, noise);
  ExpectSamePixels(depth_noise, RoundTrip(depth_noise), "16-bit noise");
  // One value: after the first row's bytes, runs of 258 across rows, one literal symbol.
  const cv::Mat flat = Drawn(CV_8UC3, 1000, 700, [](int, int, int) { return 200; });
  ExpectSamePixels(flat, RoundTrip(flat), "flat");
  const cv::Mat zeros = Drawn(CV_16UC1, 700, 300, [](int, int, int) { return 0; });
  ExpectSamePixels(zeros, RoundTrip(zeros), "zeros");
  // Runs of every length 1..300 between noise, so each length symbol and the scalar and
  // 16-byte paths meet at every offset.
  int run = 0, left = 0, value = 0;
  const cv::Mat runs = Drawn(CV_8UC1, 4099, 13, [&](int, int, int) {
    if (left == 0) {
      run = run % 300 + 1;
      left = run;
      value = static_cast<int>(rng() % 256);
    }
    --left;
    return value;
  });
  ExpectSamePixels(runs, RoundTrip(runs), "runs");
  // The smallest images, below the 32 bytes of the 16-byte path.
  for (int w = 1; w <= 12; ++w) {
    for (int h = 1; h <= 3; ++h) {
      for (int type : {CV_8UC1, CV_8UC3, CV_16UC1, CV_16UC3}) {
        const cv::Mat tiny = Drawn(type, w, h, noise);
        const std::string what = "tiny " + std::to_string(w) + "x" + std::to_string(h);
        ExpectSamePixels(tiny, RoundTrip(tiny), what);
        // B, G, R order (grey images have none to swap: the flag leaves them as they are).
        ExpectSamePixels(tiny, RoundTrip(tiny, /*bgr=*/true), what + ", bgr");
      }
    }
  }
}

TEST(Png, OpenCvDecodesRandomImagesToTheirPixels) {
  // 300 images of random size, kind and texture (noise of a random amplitude over a ramp, with
  // holes of zeros), so that block ends, runs and the 16-byte scan meet in many arrangements.
  std::mt19937 rng(11);
  for (int k = 0; k < 300; ++k) {
    const int w = 1 + static_cast<int>(rng() % 300), h = 1 + static_cast<int>(rng() % 60);
    const int type = std::array<int, 4>{CV_8UC1, CV_8UC3, CV_16UC1, CV_16UC3}[rng() % 4];
    const int amplitude = 1 + static_cast<int>(rng() % 64);
    const int hole_every = 2 + static_cast<int>(rng() % 50);
    const cv::Mat m = Drawn(type, w, h, [&](int x, int y, int c) {
      if ((x / hole_every + y) % 3 == 0) return 0;
      return 1000 + 5 * x + 3 * y + c + static_cast<int>(rng() % amplitude);
    });
    const bool bgr = m.channels() == 3 && rng() % 2 == 0;
    ExpectSamePixels(m, RoundTrip(m, bgr), "random image " + std::to_string(k));
    if (HasFailure()) return;
  }
}

TEST(Png, IsNoLargerThanOpenCvsFile) {
  // The same parse as zlib's Z_RLE at level 1 (OpenCV's default) and blocks of about as many
  // symbols, each with its own optimal code: the two files can differ only by where blocks end,
  // by how each limits its codes to 15 bits, and by libpng's IDAT chunks of 8 KiB (12 bytes
  // each). Seen: 2.3 % smaller on the colour image, 0.1 % on the depth. Not larger by 1 %
  // holds that with room; a parse that missed runs or a poorer code would be larger by more
  // (zlib's Huffman-only strategy is 2.2x larger on the depth image,
  // bench/dataset_writer_bench.cpp). Smaller is no defect: the other tests decode every file.
  const cv::Mat depth = Image(CV_16UC1, 512, 424, 1);
  const cv::Mat rgb = Image(CV_8UC3, 512, 424, 3);
  for (const cv::Mat* m : {&depth, &rgb}) {
    std::vector<std::uint8_t> reference;
    ASSERT_TRUE(cv::imencode(".png", *m, reference));
    const double ours = static_cast<double>(EncodePng(Of(*m)).size());
    EXPECT_LE(ours / static_cast<double>(reference.size()), 1.01)
        << ours << " bytes against OpenCV's " << reference.size();
  }
}

// Minimum redundancy: the cost (sum of frequency x length) of Huffman's own construction.
std::uint64_t HuffmanCost(const std::vector<std::uint32_t>& freq) {
  std::priority_queue<std::uint64_t, std::vector<std::uint64_t>, std::greater<>> q;
  for (std::uint32_t f : freq) {
    if (f > 0) q.push(f);
  }
  std::uint64_t cost = 0;
  while (q.size() > 1) {
    const std::uint64_t a = q.top();
    q.pop();
    const std::uint64_t b = q.top();
    q.pop();
    cost += a + b;
    q.push(a + b);
  }
  return cost;
}

TEST(Png, HuffmanCodesAreCompleteLimitedAndOfMinimumRedundancy) {
  std::mt19937 rng(5);
  for (int k = 0; k < 500; ++k) {
    const int n = k % 2 == 0 ? 286 : 19;
    const int max_bits = n == 19 ? 7 : 15;
    std::vector<std::uint32_t> freq(static_cast<size_t>(n), 0);
    const int used = 1 + static_cast<int>(rng() % n);
    if (k % 5 == 0) {
      // Fibonacci frequencies: an unlimited code would be as deep as the symbols are many.
      std::uint32_t a = 1, b = 1;
      for (int s = 0; s < used; ++s) {
        freq[static_cast<size_t>(s)] = a;
        b = std::exchange(a, a + b);
        if (a > (1u << 20)) a = b = 1;
      }
    } else {
      for (int s = 0; s < used; ++s) {
        freq[rng() % n] += 1 + (rng() % 3 == 0 ? rng() % 10000 : rng() % 4);
      }
    }
    std::vector<std::uint8_t> lengths(static_cast<size_t>(n));
    internal::HuffmanCodeLengths(freq.data(), n, max_bits, lengths.data());
    double kraft = 0;
    int coded = 0, deepest = 0;
    std::uint64_t cost = 0;
    for (int s = 0; s < n; ++s) {
      if (freq[s] > 0) {
        EXPECT_GT(lengths[s], 0) << "a used symbol has no code";
      }
      if (lengths[s] == 0) continue;
      ++coded;
      deepest = std::max<int>(deepest, lengths[s]);
      kraft += std::ldexp(1.0, -lengths[s]);
      cost += static_cast<std::uint64_t>(freq[s]) * lengths[s];
    }
    EXPECT_GE(coded, 2);
    EXPECT_EQ(kraft, 1.0) << "case " << k;  // exact: a sum of at most 286 powers of two
    EXPECT_LE(deepest, max_bits);
    // Unlimited (the optimal code's depth is at most the symbols used - 1, so these cannot
    // need the limit): exactly Huffman's cost. A single used symbol costs its frequency.
    std::vector<std::uint32_t> used_freq;
    for (std::uint32_t f : freq) {
      if (f > 0) used_freq.push_back(f);
    }
    if (used_freq.size() >= 2 && static_cast<int>(used_freq.size()) - 1 <= max_bits) {
      EXPECT_EQ(cost, HuffmanCost(freq)) << "case " << k;
    }
    if (HasFailure()) return;
  }
}

TEST(Png, Adler32IsZlibs) {
  // Every length to 1,100 (the 16-byte steps, their tails) and a few past zlib's 5,552-byte
  // reduction, over bytes of 255 (the sums' largest) and random ones.
  std::mt19937 rng(3);
  std::vector<std::uint8_t> bytes(200'000);
  for (std::uint8_t& b : bytes) b = static_cast<std::uint8_t>(rng());
  const std::vector<std::uint8_t> full(20'000, 255);
  for (const std::vector<std::uint8_t>* data :
       std::vector<const std::vector<std::uint8_t>*>{&bytes, &full}) {
    std::vector<size_t> lengths(1101);
    std::iota(lengths.begin(), lengths.end(), size_t{0});
    for (size_t n : {5551, 5552, 5553, 5568, 11104, 11120, 19999, 20000}) lengths.push_back(n);
    if (data == &bytes) lengths.push_back(bytes.size());
    for (size_t n : lengths) {
      const auto want =
          static_cast<std::uint32_t>(adler32_z(adler32_z(0, nullptr, 0), data->data(), n));
      ASSERT_EQ(internal::Adler32(data->data(), n), want) << n << " bytes";
    }
  }
}

TEST(Png, WritesTheFileItEncodes) {
  const auto dir = testing::TestDir();
  const cv::Mat depth = Image(CV_16UC1, 64, 48, 4);
  PngScratch scratch;
  WritePng(dir / "ours.png", Of(depth), &scratch);
  const std::vector<std::uint8_t> bytes = EncodePng(Of(depth));
  EXPECT_EQ(ReadFileBytes(dir / "ours.png"), std::string(bytes.begin(), bytes.end()));
  ExpectSamePixels(depth, cv::imread((dir / "ours.png").string(), cv::IMREAD_UNCHANGED), "file");
  const auto missing = dir / "no_such_folder" / "x.png";
  try {
    WritePng(missing, Of(depth));
    FAIL() << "wrote into a folder that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": cannot write");
  }
  EXPECT_THROW(EncodePng({depth.data, depth.cols, depth.rows, 2, 16}), std::invalid_argument);
}

}  // namespace
}  // namespace cylpose
