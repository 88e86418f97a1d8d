#include "simulator/random.h"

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

TEST(CounterRng, NormalsHaveTheMomentsAndTailsOfAStandardNormal) {
  const CounterRng rng(StreamKey(1, 2, 3));
  const int n = 1000000;
  double sum = 0, sum_sq = 0;
  int beyond_2 = 0, beyond_3 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Normal(static_cast<std::uint64_t>(i));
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

TEST(CounterRng, DrawsDependOnlyOnTheirKeyAndIndex) {
  const CounterRng a(StreamKey(7, 1, 2)), b(StreamKey(7, 1, 2)), c(StreamKey(7, 2, 1));
  EXPECT_EQ(a.Uniform(5), b.Uniform(5));
  EXPECT_NE(a.Uniform(5), c.Uniform(5));
  EXPECT_NE(a.Uniform(5), a.Uniform(6));
}

}  // namespace
}  // namespace cylpose::simulator
