// The renderer's kernels against the scalar formulas they vectorize.
#include "simulator/internal/pixel_kernels.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace cylpose::simulator::internal {
namespace {

// Abramowitz and Stegun 4.4.46 is good to 2e-8 rad in exact arithmetic; in float the
// polynomial's rounding adds a few ulps of pi / 2 (1.2e-7 each).
TEST(PixelKernels, AcosUnitMatchesTheLibrarysAcos) {
  double worst = 0;
  for (int i = 0; i <= 10000; ++i) {
    const float x = i / 10000.0f;
    worst = std::max(worst, std::abs(AcosUnit(x) - std::acos(static_cast<double>(x))));
  }
  EXPECT_LT(worst, 5e-7);
}

// Registration's bins: every input the library's lround decides, clamped, the same: exact
// halves (where truncation and rounding part), their neighbours one ulp away, the clamp's ends,
// 2^52 (where doubles stop having halves) and what lies beyond it. Where the rounded value is
// beyond a long, lround's result is unspecified (C11 7.12.9.7; glibc gives LONG_MIN, clamped to
// 0): there the clamp decides, top above and 0 below; NaN gives 0.
TEST(PixelKernels, ClampedRoundIsTheLibrarysLroundClamped) {
  const int top = 600;
  auto library = [&](double x) {
    if (std::isnan(x)) return 0;
    if (std::abs(x) >= 0x1p62) return x > 0 ? top : 0;
    return static_cast<int>(std::clamp(std::lround(x), 0L, static_cast<long>(top)));
  };
  std::vector<double> xs = {0.0,
                            -0.0,
                            -0.5,
                            -0.49999999999999994,
                            0.49999999999999994,
                            1e-300,
                            0x1p52,
                            0x1p52 - 0.5,
                            0x1p53,
                            1e300,
                            std::numeric_limits<double>::infinity(),
                            -std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::quiet_NaN()};
  for (int k = -3; k <= top + 3; ++k) {
    const double half = k + 0.5;
    xs.insert(xs.end(), {half, std::nextafter(half, -1e9), std::nextafter(half, 1e9), double(k)});
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> any(-20.0, top + 20.0);
  for (int i = 0; i < 100000; ++i) xs.push_back(any(rng));
  int differ = 0;
  for (const double x : xs) differ += ClampedRound(x, top) != library(x);
  EXPECT_EQ(differ, 0);
  // The four-lane kernel on the same inputs (a count not a multiple of four: its scalar tail too).
  xs.push_back(0.5);
  std::vector<int> rounded(xs.size());
  ClampedRounds(static_cast<int>(xs.size()), xs.data(), top, rounded.data());
  int differ4 = 0;
  for (size_t j = 0; j < xs.size(); ++j) differ4 += rounded[j] != library(xs[j]);
  EXPECT_EQ(differ4, 0);
}

// A row's bins, four pixels at a time, are ClampedRound's of u + fb / z one pixel at a time:
// depths across the range, none (0, below 0, NaN), the smallest float above 0 (fb / z beyond any
// bin), over a width that is not whole groups of four.
TEST(PixelKernels, RegistrationBinsAreEachReturnsClampedRounds) {
  const int w = 515, top = 595;
  const double fb = 365.5 * 0.052, pad = 42, du = -3.25;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> depth(0.3f, 6.0f);
  std::vector<float> z(w);
  for (int u = 0; u < w; ++u) z[u] = depth(rng);
  z[0] = 0;
  z[5] = -1;
  z[10] = std::numeric_limits<float>::quiet_NaN();
  z[11] = std::numeric_limits<float>::denorm_min();
  z[w - 1] = 0;
  std::vector<int> bin(w), colour(w);
  RegistrationBins(w, z.data(), fb, pad, du, top, bin.data(), colour.data());
  int differ = 0;
  for (int u = 0; u < w; ++u) {
    const bool ok = z[u] > 0;
    const double q = u + fb / z[u];
    differ += bin[u] != (ok ? ClampedRound(q + pad, top) : -1);
    differ += colour[u] != (ok ? ClampedRound(q + du + pad, top) : -1);
  }
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(bin[0], -1);
  EXPECT_EQ(bin[11], top);  // fb / z overflows no bin: the last
}

// The multipath pass's normals in the camera frame: what Eigen's Matrix3f * Vector3f gives, bit
// for bit (its sums associate as R(i,0) v0 + (R(i,1) v1 + R(i,2) v2), which a different order
// misses by an ulp in 275 of these 1,003 vectors: the test can tell), a count that leaves
// a tail after the eight-wide part.
TEST(PixelKernels, RotateVectorsIsEigensProductBitForBit) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  const Eigen::Matrix3f R =
      Eigen::AngleAxisf(0.7f, Eigen::Vector3f(unit(rng), unit(rng), unit(rng)).normalized())
          .toRotationMatrix();
  constexpr int n = 1003;
  std::vector<float> vx(n), vy(n), vz(n), ox(n), oy(n), oz(n);
  for (int j = 0; j < n; ++j) {
    vx[j] = unit(rng);
    vy[j] = unit(rng);
    vz[j] = unit(rng);
  }
  RotateVectors(n, R, vx.data(), vy.data(), vz.data(), ox.data(), oy.data(), oz.data());
  int differ = 0;
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3f expected = R * Eigen::Vector3f(vx[j], vy[j], vz[j]);
    differ += ox[j] != expected.x() || oy[j] != expected.y() || oz[j] != expected.z();
  }
  EXPECT_EQ(differ, 0);
}

TEST(PixelKernels, AxialAndLateralSigmasAreTheSensorModels) {
  for (double z : {0.6, 1.3, 2.9}) {
    for (double theta : {0.0, 0.4, 1.2}) {
      EXPECT_DOUBLE_EQ(AxialSigmaOf<AxialNoise::kKinectV2>(z, theta),
                       AxialSigmaM(AxialNoise::kKinectV2, z, theta));
      EXPECT_DOUBLE_EQ(AxialSigmaOf<AxialNoise::kKinectV1>(z, theta),
                       AxialSigmaM(AxialNoise::kKinectV1, z, theta));
      EXPECT_NEAR(LateralSigmaPxF(static_cast<float>(theta)), LateralSigmaPx(theta), 1e-6);
    }
  }
}

// Millimetres rounded half up, none at or below 0 or beyond a uint16's 65.535 m; the point is
// z (x, y, 1) of the pixel-centre ray at the rounded depth.
TEST(PixelKernels, MillimetreDepthsRoundAndDropWhatAUint16CannotHold) {
  const std::vector<double> z = {1.23449, 1.23451, 0.0, -1.0, 65.5354, 70.0};
  const std::vector<float> xc(z.size(), 0.5f), yc(z.size(), -0.25f);
  std::vector<std::uint16_t> mm(z.size());
  std::vector<float> px(z.size()), py(z.size()), pz(z.size());
  std::vector<std::uint8_t> valid(z.size());
  MillimetreDepths(static_cast<int>(z.size()), z.data(), true, xc.data(), yc.data(), mm.data(),
                   px.data(), py.data(), pz.data(), valid.data());
  EXPECT_EQ(mm[0], 1234);
  EXPECT_EQ(mm[1], 1235);
  EXPECT_FLOAT_EQ(pz[1], 1.235f);
  EXPECT_FLOAT_EQ(px[1], 0.5f * 1.235f);
  EXPECT_FLOAT_EQ(py[1], -0.25f * 1.235f);
  EXPECT_EQ(mm[4], 65535);
  for (size_t i : {2u, 3u, 5u}) {
    EXPECT_EQ(mm[i], 0) << i;
    EXPECT_FALSE(valid[i]) << i;
    EXPECT_TRUE(std::isnan(pz[i])) << i;
  }
  // Unquantised, the depth is kept as it is.
  MillimetreDepths(1, z.data(), false, xc.data(), yc.data(), mm.data(), px.data(), py.data(),
                   pz.data(), valid.data());
  EXPECT_FLOAT_EQ(pz[0], static_cast<float>(z[0]));
}

// The largest jump to a 4-neighbour with a return, the first of equal jumps winning (left,
// right, up, down); a candidate when the pixel has a return and the jump exceeds the edge.
TEST(PixelKernels, DepthJumpsFindTheLargestStepToANeighbourWithAReturn) {
  const std::vector<float> padded = {0, 1.0f, 1.0f, 2.0f, 0.0f, 3.0f, 0};  // a row of 5
  const std::vector<float> up = {1.0f, 0, 0, 0, 0}, down = {0, 0, 1.5f, 0, 0};
  std::vector<float> other(5);
  std::vector<std::uint8_t> candidate(5);
  DepthJumps(5, padded.data(), up.data(), down.data(), 0.05f, other.data(), candidate.data());
  EXPECT_FALSE(candidate[0]);  // its neighbours are at its own depth
  EXPECT_TRUE(candidate[1]);   // 1 -> 2 to the right
  EXPECT_FLOAT_EQ(other[1], 2.0f);
  EXPECT_TRUE(candidate[2]);  // 2 -> 1 left (first) beats 2 -> 1.5 down
  EXPECT_FLOAT_EQ(other[2], 1.0f);
  EXPECT_FALSE(candidate[3]);  // no return of its own
  EXPECT_FALSE(candidate[4]);  // no neighbour with a return
}

// In range and bright enough: the depth plus sigma times the draw; else no return (0).
TEST(PixelKernels, NoisyDepthsDropOutOfRangeAndDarkReturns) {
  const int n = 4;
  const std::vector<int> object = {0, 0, 0, -1};
  const std::vector<float> t = {1.0f, 5.0f, 1.0f, 1.0f}, cos_theta(n, 1.0f);
  const std::vector<float> albedo = {0.0f, 0.5f};  // nothing, object 0
  std::vector<float> g_amplitude = {0, 0, -0.99f, 0}, g_axial(n, 2.0f), depth(n);
  NoisyDepths(AxialNoise::kKinectV2, n, object.data(), t.data(), cos_theta.data(), albedo.data(),
              g_amplitude.data(), g_axial.data(), 0.5, 4.5, 1.0, 0.02, 1.0, depth.data());
  EXPECT_NEAR(depth[0], 1.0 + 2.0 * AxialSigmaM(AxialNoise::kKinectV2, 1.0, 0), 1e-6);
  EXPECT_EQ(depth[1], 0.0f);  // beyond 4.5 m
  EXPECT_EQ(depth[2], 0.0f);  // amplitude 0.5 x 0.01 below 0.02
  EXPECT_EQ(depth[3], 0.0f);  // nothing hit
}

}  // namespace
}  // namespace cylpose::simulator::internal
