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
  // Two independent standard normals by Box-Muller from uniforms 2i and 2i + 1.
  void NormalPair(std::uint64_t i, double* a, double* b) const {
    const double r = std::sqrt(-2.0 * std::log(Uniform(2 * i)));
    const double phi = 6.283185307179586 * Uniform(2 * i + 1);
    *a = r * std::cos(phi);
    *b = r * std::sin(phi);
  }
  double Normal(std::uint64_t i) const {
    double a, b;
    NormalPair(i, &a, &b);
    return a;
  }

 private:
  std::uint64_t key_;
};

}  // namespace cylpose::simulator
