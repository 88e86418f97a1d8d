#pragma once
// Counter-based random numbers: every draw is a pure function of (seed, frame, camera, pixel,
// draw index), so results do not depend on thread count or the order frames are rendered in.

#include <cmath>
#include <cstdint>

namespace cylpose::simulator {

// SplitMix64's finaliser: a bijective mix with full avalanche.
constexpr std::uint64_t Mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

constexpr std::uint64_t StreamKey(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0,
                                  std::uint64_t c = 0) {
  return Mix64(Mix64(Mix64(Mix64(seed) ^ a) ^ b) ^ c);
}

class CounterRng {
 public:
  explicit CounterRng(std::uint64_t key) : key_(key) {}
  // Uniform in (0, 1), 53 bits.
  double Uniform(std::uint64_t i) const {
    return (static_cast<double>(Mix64(key_ ^ Mix64(i)) >> 11) + 0.5) * 0x1.0p-53;
  }
  // Uniform in (0, 1) with 23 bits, for float work: never 0 or 1. (With 24 bits the largest
  // value, (2^24 - 0.5) / 2^24, rounds to 1.0f.)
  float UniformF(std::uint64_t i) const { return UniformFFromBits(Mix64(key_ ^ Mix64(i))); }
  static float UniformFFromBits(std::uint64_t bits) {
    return (static_cast<float>(bits >> 41) + 0.5f) * 0x1.0p-23f;
  }

  // Standard normal from uniform i by the inverse CDF (Acklam's rational approximation,
  // relative error ~1e-7 in float): one uniform per draw and, in 95 % of draws, no
  // transcendental function at all, which is what makes per-pixel noise cheap. Tails reach
  // 5.3 sigma (the 23-bit uniform's resolution).
  float Normal(std::uint64_t i) const { return InverseNormalCdf(UniformF(i)); }

  static float InverseNormalCdf(float p) {
    constexpr float a[6] = {-3.969683028665376e+01f, 2.209460984245205e+02f,
                            -2.759285104469687e+02f, 1.383577518672690e+02f,
                            -3.066479806614716e+01f, 2.506628277459239e+00f};
    constexpr float b[5] = {-5.447609879822406e+01f, 1.615858368580409e+02f,
                            -1.556989798598866e+02f, 6.680131188771972e+01f,
                            -1.328068155288572e+01f};
    constexpr float c[6] = {-7.784894002430293e-03f, -3.223964580411365e-01f,
                            -2.400758277161838e+00f, -2.549732539343734e+00f,
                            4.374664141464968e+00f,  2.938163982698783e+00f};
    constexpr float d[4] = {7.784695709041462e-03f, 3.224671290700398e-01f, 2.445134137142996e+00f,
                            3.754408661907416e+00f};
    constexpr float kLow = 0.02425f;
    if (p < kLow || p > 1 - kLow) {
      const float q = std::sqrt(-2 * std::log(p < kLow ? p : 1 - p));
      const float x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
                      ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
      return p < kLow ? x : -x;
    }
    const float q = p - 0.5f, r = q * q;
    return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
           (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }

 private:
  std::uint64_t key_;
};

// Standard normal quantiles of a 23-bit input m, the quantile of p = (m + 0.5) / 2^23, by table:
// a load and a multiply-add instead of a rational function with a division and, in the tails, a
// logarithm (per-pixel noise is seven draws a pixel). By symmetry only p < 1/2 is tabulated, at
// three resolutions so that linear interpolation in p stays within 4e-5 of the exact quantile
// (tests check every input): bins of 2^11 inputs where p >= 2^-7, of 2^5 inputs down to 2^-12,
// and below that (one draw in 2^11) the exact quantile of every input. Values are exact to double
// precision (Acklam's approximation refined by Halley steps on erfc). Branch-free, so loops over
// many draws vectorize.
class NormalTable {
 public:
  NormalTable() {
    auto set_bin = [&](std::uint32_t index, double p_lo, double p_hi) {
      const float lo = static_cast<float>(ExactQuantile(p_lo));
      bins_[index] = {lo, static_cast<float>(ExactQuantile(p_hi)) - lo};
    };
    for (std::uint32_t k = kCoarseFirst; k < kHalf >> kCoarseShift; ++k) {
      set_bin(k, std::ldexp(k, kCoarseShift - 23), std::ldexp(k + 1, kCoarseShift - 23));
    }
    for (std::uint32_t k = kFineStart >> kFineShift; k < kCoarseStart >> kFineShift; ++k) {
      set_bin(kFineBase + k, std::ldexp(k, kFineShift - 23), std::ldexp(k + 1, kFineShift - 23));
    }
    for (std::uint32_t m = 0; m < kFineStart; ++m) {
      bins_[kDeepBase + m] = {static_cast<float>(ExactQuantile((m + 0.5) * 0x1.0p-23)), 0.0f};
    }
  }

  float Quantile(std::uint32_t m) const {
    const std::uint32_t upper = m >> 22;  // p > 1/2: the negated quantile of 1 - p
    const std::uint32_t mf = upper != 0 ? m ^ (2 * kHalf - 1) : m;
    const bool deep = mf < kFineStart, fine = mf < kCoarseStart;
    const std::uint32_t coarse_index = mf >> kCoarseShift;
    const std::uint32_t fine_index = kFineBase + (mf >> kFineShift);
    const std::uint32_t index = deep ? kDeepBase + mf : fine ? fine_index : coarse_index;
    // Where in its bin, in (0, 1); deep entries have no rise.
    const float coarse_f = (static_cast<float>(mf & ((1u << kCoarseShift) - 1)) + 0.5f) *
                           (1.0f / (1u << kCoarseShift));
    const float fine_f =
        (static_cast<float>(mf & ((1u << kFineShift) - 1)) + 0.5f) * (1.0f / (1u << kFineShift));
    const float f = fine ? fine_f : coarse_f;
    const Bin& bin = bins_[index];
    const float q = bin.value + f * bin.delta;
    return upper != 0 ? -q : q;
  }

  static double ExactQuantile(double p) {
    double x = CounterRng::InverseNormalCdf(static_cast<float>(p));
    for (int i = 0; i < 3; ++i) {  // Halley on Phi(x) - p
      const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
      const double u = e * std::sqrt(2 * 3.14159265358979323846) * std::exp(x * x / 2);
      x -= u / (1 + x * u / 2);
    }
    return x;
  }

  // The layout, for tests: inputs of the lower half below kFineStart are deep, below
  // kCoarseStart fine, the rest coarse.
  static constexpr std::uint32_t kHalf = 1u << 22;
  static constexpr int kCoarseShift = 11, kFineShift = 5;
  static constexpr std::uint32_t kFineStart = 1u << 11;    // p = 2^-12
  static constexpr std::uint32_t kCoarseStart = 1u << 16;  // p = 2^-7

  // Coarse bins at their own index (kCoarseFirst..2047), then the fine ones, then the deep; each
  // two floats, the quantile at the bin's left edge and its rise across the bin, in 8 bytes (a
  // vector Quantile loads both at once: simulator/internal/pixel_kernels.cpp).
  static constexpr std::uint32_t kFineBase = (kHalf >> kCoarseShift) - (kFineStart >> kFineShift);
  static constexpr std::uint32_t kDeepBase = kFineBase + (kCoarseStart >> kFineShift);
  const float* bin_floats() const { return &bins_[0].value; }

 private:
  static constexpr std::uint32_t kCoarseFirst = kCoarseStart >> kCoarseShift;
  static constexpr std::uint32_t kNumBins = kDeepBase + kFineStart;
  struct alignas(8) Bin {  // 8-aligned: read as one double-sized word
    float value, delta;
  };
  static_assert(sizeof(Bin) == 2 * sizeof(float));
  Bin bins_[kNumBins] = {};
};
inline const NormalTable kNormalTable;

// The per-pixel generator of the renderer: one 64-bit key per pixel, then each draw k costs one
// 32-bit finaliser (MurmurHash3's fmix32, a bijection with full avalanche) instead of two 64-bit
// mixes, and its normals come from the table. Statistically plenty for sensor noise; tests check
// its moments and tails.
class PixelRng {
 public:
  explicit PixelRng(std::uint64_t key)
      : lo_(static_cast<std::uint32_t>(key)), hi_(static_cast<std::uint32_t>(key >> 32)) {}

  float UniformF(std::uint32_t k) const { return UniformOfBits(Bits23(lo_, hi_, k)); }
  float Normal(std::uint32_t k) const { return kNormalTable.Quantile(Bits23(lo_, hi_, k)); }

  // Draw k of the generator whose key has halves (lo, hi): for loops over many pixels' keys.
  static std::uint32_t Bits23(std::uint32_t lo, std::uint32_t hi, std::uint32_t k) {
    std::uint32_t x = (lo + k * 0x9e3779b9u) ^ hi;
    x ^= x >> 16;
    x *= 0x85ebca6bu;
    x ^= x >> 13;
    x *= 0xc2b2ae35u;
    x ^= x >> 16;
    return x >> 9;
  }
  static float UniformOfBits(std::uint32_t m) {
    return (static_cast<float>(m) + 0.5f) * 0x1.0p-23f;  // never 0 or 1
  }

 private:
  std::uint32_t lo_, hi_;
};

}  // namespace cylpose::simulator
