#include "simulator/random.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "simulator/internal/pixel_kernels.h"

namespace cylpose::simulator {
namespace {

TEST(CounterRng, UniformsStayInsideTheOpenInterval) {
  for (std::uint64_t bits : {std::uint64_t{0}, ~std::uint64_t{0}, std::uint64_t{1} << 63}) {
    const float u = CounterRng::UniformFFromBits(bits);
    EXPECT_GT(u, 0.0f);
    EXPECT_LT(u, 1.0f);
    EXPECT_TRUE(std::isfinite(CounterRng::InverseNormalCdf(u)));
  }
  // The extremes give the deepest tails the generator reaches: about 5.3 sigma.
  EXPECT_NEAR(CounterRng::InverseNormalCdf(CounterRng::UniformFFromBits(~std::uint64_t{0})), 5.3,
              0.1);
}

// Both generators: draws along one stream (CounterRng), and the first few draws of many pixels
// (PixelRng, as the renderer uses it).
template <typename Draw>
void ExpectStandardNormal(Draw draw) {
  const int n = 1000000;
  double sum = 0, sum_sq = 0;
  int beyond_2 = 0, beyond_3 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = draw(i);
    ASSERT_TRUE(std::isfinite(x));
    sum += x;
    sum_sq += x * x;
    beyond_2 += std::abs(x) > 2;
    beyond_3 += std::abs(x) > 3;
  }
  const double mean = sum / n, var = sum_sq / n - mean * mean;
  // Standard errors at n = 1e6: mean 0.001, variance 0.0014; tail fractions 0.0455 and 0.0027
  // have 0.0002 and 0.00005. Bounds at about 5 standard errors.
  EXPECT_NEAR(mean, 0.0, 0.005);
  EXPECT_NEAR(var, 1.0, 0.007);
  EXPECT_NEAR(beyond_2 / static_cast<double>(n), 0.0455, 0.001);
  EXPECT_NEAR(beyond_3 / static_cast<double>(n), 0.0027, 0.00025);
}

TEST(CounterRng, NormalsHaveTheMomentsAndTailsOfAStandardNormal) {
  const CounterRng rng(StreamKey(1, 2, 3));
  ExpectStandardNormal([&](int i) { return rng.Normal(static_cast<std::uint64_t>(i)); });
}

TEST(PixelRng, NormalsHaveTheMomentsAndTailsOfAStandardNormal) {
  const std::uint64_t view = StreamKey(1, 2, 3);
  ExpectStandardNormal([&](int i) {
    return PixelRng(Mix64(view ^ static_cast<std::uint64_t>(i / 4))).Normal(i % 4);
  });
}

TEST(PixelRng, NeighbouringDrawsAreUncorrelated) {
  const std::uint64_t view = StreamKey(9, 0, 1);
  double sum_xy = 0, sum_xz = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const PixelRng a(Mix64(view ^ static_cast<std::uint64_t>(i)));
    const PixelRng b(Mix64(view ^ static_cast<std::uint64_t>(i + 1)));
    sum_xy += a.Normal(0) * a.Normal(1);  // two draws of one pixel
    sum_xz += a.Normal(2) * b.Normal(2);  // the same draw of neighbouring pixels
  }
  // Correlation estimates have standard error 1 / sqrt(n) = 0.0022: 0.01 is 4.5 of them.
  EXPECT_NEAR(sum_xy / n, 0.0, 0.01);
  EXPECT_NEAR(sum_xz / n, 0.0, 0.01);
}

// The renderer's vector Quantile (eight a step with AVX2, where this CPU has it) against the
// scalar one, bit for bit, over every one of the 2^23 inputs, in runs of every length 0-17 (its
// eight-wide steps and the scalar tail) and shuffled (the entries are loaded in any order).
TEST(NormalTable, VectorQuantilesAreTheScalarOnesBitForBit) {
  constexpr std::uint32_t kInputs = 1u << 23;
  std::vector<std::uint32_t> m(kInputs);
  for (std::uint32_t i = 0; i < kInputs; ++i)
    m[i] = (i * 2654435761u) & (kInputs - 1);  // a bijection
  std::vector<float> out(kInputs);
  internal::Quantiles(m.data(), static_cast<int>(kInputs), out.data());
  int differ = 0;
  for (std::uint32_t i = 0; i < kInputs; ++i) {
    const float q = kNormalTable.Quantile(m[i]);
    differ += std::memcmp(&q, &out[i], sizeof q) != 0;
  }
  EXPECT_EQ(differ, 0);
  for (int n = 0; n <= 17; ++n) {
    std::vector<float> some(n + 1, 7.0f);
    internal::Quantiles(m.data() + 1000, n, some.data());
    for (int j = 0; j < n; ++j) ASSERT_EQ(some[j], kNormalTable.Quantile(m[1000 + j])) << n;
    EXPECT_EQ(some[n], 7.0f) << "wrote past " << n;
  }
}

TEST(NormalTable, QuantilesMatchTheExactInverseCdf) {
  // Every 3rd of the 2^23 inputs, and every input of the deep tails. The bound: linear
  // interpolation errs by h^2 / 8 max |f''| per bin, at most 4e-5 at the coarse bins' outer end
  // (p = 2^-7) and 8e-6 at the fine bins' (p = 2^-12); the deep entries are exact but for float
  // rounding. Either is far below what sensor noise quantised to 1 mm or one colour level can show.
  double worst = 0;
  auto check = [&](std::uint32_t m) {
    const double p = (m + 0.5) * 0x1.0p-23;
    worst = std::max(worst, std::abs(kNormalTable.Quantile(m) - NormalTable::ExactQuantile(p)));
  };
  for (std::uint32_t m = 0; m < (1u << 23); m += 3) check(m);
  for (std::uint32_t m = 0; m < NormalTable::kFineStart; ++m) {
    check(m);
    check((1u << 23) - 1 - m);
  }
  EXPECT_LT(worst, 5e-5);
  // The extremes reach 5.3 sigma, as the 23-bit input's resolution allows.
  EXPECT_NEAR(kNormalTable.Quantile(0), -5.29, 0.01);
  // Exactly symmetric, and monotone across every change of resolution and bin edge.
  float previous = -std::numeric_limits<float>::infinity();
  for (std::uint32_t m = 0; m < (1u << 23); ++m) {
    const float q = kNormalTable.Quantile(m);
    ASSERT_EQ(q, -kNormalTable.Quantile((1u << 23) - 1 - m)) << m;
    ASSERT_LE(previous, q) << m;
    previous = q;
  }
}

TEST(CounterRng, DrawsDependOnlyOnTheirKeyAndIndex) {
  const CounterRng a(StreamKey(7, 1, 2)), b(StreamKey(7, 1, 2)), c(StreamKey(7, 2, 1));
  EXPECT_EQ(a.Uniform(5), b.Uniform(5));
  EXPECT_NE(a.Uniform(5), c.Uniform(5));
  EXPECT_NE(a.Uniform(5), a.Uniform(6));
}

}  // namespace
}  // namespace cylpose::simulator
