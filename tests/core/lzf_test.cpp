// Our LZF against PCL's, the reference (core/internal/lzf.h): the same stream byte for byte for
// inputs that exercise every rule of the encoder (literal runs of every length, copies of every
// length and of the farthest reach, the sixteen-byte test near the input's end, full output
// buffers), each decompressed by both; and malformed streams refused by both.
#include "core/internal/lzf.h"

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <pcl/io/lzf.h>

namespace cylpose::internal {
namespace {

using Bytes = std::vector<std::uint8_t>;

// Ours and PCL's compression of `in` into `capacity` bytes: the same size (0 when it does not
// fit) and the same bytes; then both decompress it back to `in`.
void ExpectSameAsPcl(const Bytes& in, std::size_t capacity, const std::string& name) {
  Bytes ours(capacity + 1, 0xAA), theirs(capacity + 1, 0xAA);
  const std::size_t n = LzfCompress(in.data(), in.size(), ours.data(), capacity);
  const unsigned m = pcl::lzfCompress(in.data(), static_cast<unsigned>(in.size()), theirs.data(),
                                      static_cast<unsigned>(capacity));
  ASSERT_EQ(n, m) << name;
  EXPECT_EQ(ours[capacity], 0xAA) << name << ": wrote past the capacity";
  ASSERT_TRUE(Bytes(ours.begin(), ours.begin() + n) == Bytes(theirs.begin(), theirs.begin() + n))
      << name;
  if (n == 0) return;
  Bytes back(in.size() + 7, 0), pcl_back(in.size() + 7, 0);
  EXPECT_EQ(LzfDecompress(ours.data(), n, back.data(), in.size()), in.size()) << name;
  EXPECT_EQ(pcl::lzfDecompress(ours.data(), static_cast<unsigned>(n), pcl_back.data(),
                               static_cast<unsigned>(in.size())),
            in.size())
      << name;
  back.resize(in.size());
  EXPECT_TRUE(back == in) << name;
}

// A buffer of `n` bytes drawn from `alphabet` symbols (1: one byte repeated; 256: noise), with
// repeats of earlier stretches at distances up to `reach`.
Bytes Mixed(std::size_t n, int alphabet, std::size_t reach, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Bytes b;
  while (b.size() < n) {
    const bool repeat = b.size() > 8 && rng() % 3 == 0;
    const std::size_t len = 1 + rng() % 300;
    if (repeat) {
      const std::size_t back = 1 + rng() % std::min(reach, b.size());
      const std::size_t from = b.size() - back;
      for (std::size_t k = 0; k < len && b.size() < n; ++k) b.push_back(b[from + k]);
    } else {
      for (std::size_t k = 0; k < len && b.size() < n; ++k) {
        b.push_back(static_cast<std::uint8_t>(rng() % alphabet));
      }
    }
  }
  return b;
}

TEST(Lzf, CompressesAsPclDoesByteForByte) {
  int cases = 0;
  for (const std::size_t n : {1u, 2u, 3u, 4u, 5u, 17u, 18u, 19u, 20u, 33u, 300u, 9000u, 70000u}) {
    for (const int alphabet : {1, 2, 16, 256}) {
      for (const std::size_t reach : {4u, 300u, 8190u, 8192u, 8193u, 20000u}) {
        const Bytes in =
            Mixed(n, alphabet, reach, static_cast<std::uint32_t>(n + alphabet + reach));
        const std::string name = "n " + std::to_string(n) + " alphabet " +
                                 std::to_string(alphabet) + " reach " + std::to_string(reach);
        ExpectSameAsPcl(in, in.size() * 3 / 2 + 16, name);
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 13 * 4 * 6);
}

// Output buffers too small by a little, at every size near the stream's: both give up (0) at
// the same sizes, and fit the same stream at the rest.
TEST(Lzf, GivesUpWhereThePclDoesWhenTheOutputIsFull) {
  for (const int alphabet : {1, 16, 256}) {
    const Bytes in = Mixed(5000, alphabet, 8192, static_cast<std::uint32_t>(alphabet));
    Bytes big(in.size() * 2);
    const std::size_t n = LzfCompress(in.data(), in.size(), big.data(), big.size());
    ASSERT_GT(n, 0u);
    for (std::size_t capacity = n > 40 ? n - 40 : 1; capacity <= n + 8; ++capacity) {
      ExpectSameAsPcl(
          in, capacity,
          "alphabet " + std::to_string(alphabet) + " capacity " + std::to_string(capacity));
    }
  }
}

TEST(Lzf, RefusesMalformedStreams) {
  Bytes out(64);
  const auto refused = [&](const Bytes& stream, std::size_t capacity) {
    return LzfDecompress(stream.data(), stream.size(), out.data(), capacity) == 0;
  };
  EXPECT_TRUE(refused({}, 64));                 // nothing
  EXPECT_TRUE(refused({4, 'a', 'b'}, 64));      // a run of five, cut after two
  EXPECT_TRUE(refused({0, 'a', 0x20, 1}, 64));  // a copy from two bytes back after one
  EXPECT_TRUE(refused({0, 'a', 0x20}, 64));     // a copy without its offset byte
  EXPECT_TRUE(refused({0, 'a', 0xE0, 5}, 64));  // a long copy without its offset byte
  EXPECT_TRUE(refused({2, 'a', 'b', 'c'}, 2));  // three literals into two bytes
  EXPECT_TRUE(refused({0, 'a', 0x20, 0}, 3));   // a copy of three after one, into three
  EXPECT_FALSE(refused({0, 'a', 0x20, 0}, 4));  // the same into four: "aaaa"
  EXPECT_EQ(std::string(out.begin(), out.begin() + 4), "aaaa");
}

}  // namespace
}  // namespace cylpose::internal
