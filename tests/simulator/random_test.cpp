#include "simulator/random.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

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

TEST(NormalTable, QuantilesMatchTheExactInverseCdf) {
  // Every 7th of the 2^23 inputs, tails (formula) and table (interpolation) alike. The bound:
  // linear interpolation errs by h^2 / 8 max |f''| per bin, at most 4e-5 at the table's outer
  // bins; the float formula of the tails errs by up to 4e-4 at 5 sigma. Either is far below what
  // sensor noise quantised to 1 mm or one colour level can show.
  double worst_table = 0, worst_tail = 0;
  for (std::uint32_t m = 0; m < (1u << 23); m += 7) {
    const double p = (m + 0.5) * 0x1.0p-23;
    const double error = std::abs(kNormalTable.Quantile(m) - NormalTable::ExactQuantile(p));
    const std::uint32_t bin = m >> (23 - NormalTable::kBits);
    const bool tail =
        bin < NormalTable::kTailBins || bin >= NormalTable::kSize - NormalTable::kTailBins;
    (tail ? worst_tail : worst_table) = std::max(tail ? worst_tail : worst_table, error);
  }
  EXPECT_LT(worst_table, 5e-5);
  EXPECT_LT(worst_tail, 5e-4);
  // Symmetric to float rounding, and monotone across a bin edge.
  EXPECT_NEAR(kNormalTable.Quantile(1000000), -kNormalTable.Quantile((1u << 23) - 1 - 1000000),
              1e-5);
  const std::uint32_t edge = 1500u << (23 - NormalTable::kBits);
  EXPECT_LT(kNormalTable.Quantile(edge - 1), kNormalTable.Quantile(edge));
}

TEST(CounterRng, DrawsDependOnlyOnTheirKeyAndIndex) {
  const CounterRng a(StreamKey(7, 1, 2)), b(StreamKey(7, 1, 2)), c(StreamKey(7, 2, 1));
  EXPECT_EQ(a.Uniform(5), b.Uniform(5));
  EXPECT_NE(a.Uniform(5), c.Uniform(5));
  EXPECT_NE(a.Uniform(5), a.Uniform(6));
}

}  // namespace
}  // namespace cylpose::simulator
