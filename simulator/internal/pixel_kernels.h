#pragma once
// The renderer's per-pixel kernels (simulator/view_renderer.cpp): plain loops over arrays of one
// chunk of pixels, written so the compiler vectorizes them (no branches, no aliasing), and the
// inline formulas they share with the sensor model. Internal to simulator/.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <Eigen/Core>

#include "core/units.h"
#include "simulator/scene.h"
#include "simulator/sensor.h"

namespace cylpose::simulator::internal {

constexpr double kMaxTheta = kPi / 2 - 1e-3;  // keeps theta / (pi/2 - theta) finite
constexpr float kLateralSigma0 = 0.8f;        // sigma_L at normal incidence, px

// acos on [0, 1] to 2e-8 rad (Abramowitz and Stegun 4.4.46): a polynomial and a square root,
// several times cheaper than the library's.
inline float AcosUnit(float x) {
  const float p =
      ((((((-0.0012624911f * x + 0.0066700901f) * x - 0.0170881256f) * x + 0.0308918810f) * x -
         0.0501743046f) *
            x +
        0.0889789874f) *
           x -
       0.2145988016f) *
          x +
      1.5707963050f;
  return std::sqrt(std::max(0.0f, 1.0f - x)) * p;
}

// LateralSigmaPx in float, for theta from AcosUnit (at most pi / 2).
inline float LateralSigmaPxF(float theta) {
  theta = std::min(theta, static_cast<float>(kMaxTheta));
  return kLateralSigma0 + 0.035f * theta / (static_cast<float>(kPi / 2) - theta);
}

// AxialSigmaM with the model fixed, inline for the per-pixel loops.
template <AxialNoise kModel>
inline double AxialSigmaOf(double z, double theta) {
  theta = std::min(std::abs(theta), kMaxTheta);
  const double t = theta * theta / ((kPi / 2 - theta) * (kPi / 2 - theta));
  if constexpr (kModel == AxialNoise::kKinectV2) {  // Fankhauser et al. 2015, in mm
    return 1e-3 * (1.5 - 0.5 * z + 0.3 * z * z + 0.1 * z * std::sqrt(z) * t);
  } else if constexpr (kModel == AxialNoise::kKinectV1) {  // Nguyen, Izadi, Lovell 2012, in m
    return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4) + 0.0001 / std::sqrt(z) * t;
  } else {
    return 0;
  }
}

// std::clamp(std::lround(x), 0, top) without the library call or a branch (colour
// registration's bins), top >= 0: x clamped to [0, top] (below 1/2 or NaN: 0), then
// floor(c + 1/2), which is round-half-up exactly: c + 1/2 rounded to a double can reach the
// integer above only from within half its ulp, and a multiple of c's ulp below an integer is at
// least one ulp of c away from it, at least half an ulp of the sum. Below 1/2 the answer is 0
// (and 0.5 - 2^-54 + 1/2 would round to 1). c + 1/2 >= 0, so truncation is its floor.
// RegistrationBins takes the same operations four lanes at a time.
inline int ClampedRound(double x, int top) {
  const double c = x >= 0.5 ? std::min(x, static_cast<double>(top)) : 0.0;
  return static_cast<int>(c + 0.5);
}

// Whether object index o (Scene::object(), -1 for nothing) is a robot's or an occluder's hit: not
// the floor's, not nothing.
inline bool RobotOrOccluder(int o, int floor_object) { return (o >= 0) & (o != floor_object); }

// Whether any of object[0, 16) is a robot's or an occluder's hit (RobotOrOccluder): two
// compares of eight ints. Most runs of a view are sky or floor, which the lab's
// passes over the robot's pixels skip with it.
inline bool AnyObject16(const int* object, int floor_object) {
  using Ints = std::int32_t __attribute__((vector_size(32)));
  Ints a, b;
  std::memcpy(&a, object, sizeof a);
  std::memcpy(&b, object + 8, sizeof b);
  const Ints any = ((a >= 0) & (a != floor_object)) | ((b >= 0) & (b != floor_object));
  std::int32_t fold = 0;
  for (int k = 0; k < 8; ++k) fold |= any[k];
  return fold != 0;
}

// a . b in Eigen's order for 3-vectors, a0 b0 + (a1 b1 + a2 b2): the loops below give the bytes
// the Eigen expressions they replace gave.
inline float Dot3(float a0, float a1, float a2, float b0, float b1, float b2) {
  return a0 * b0 + (a1 * b1 + a2 * b2);
}

// The kernels below are defined in pixel_kernels.cpp, each compiled twice, for AVX2 and for the
// baseline (target_clones on the definition only: callers see one ifunc symbol, and the loader
// picks the clone for the CPU). Neither enables FMA contraction, so both give the same bytes.

// a && b && ... without the short circuit, whose branches would keep the loops from vectorizing.
template <typename... Bools>
constexpr bool AllOf(Bools... b) {
  return (static_cast<unsigned>(b) & ...) != 0;
}

// The halves of pixel keys Mix64(view_key ^ (first + j)), j < n: the PixelRng of each pixel.
void PixelKeys(std::uint64_t view_key, std::uint64_t first, int n, std::uint32_t* __restrict lo,
               std::uint32_t* __restrict hi);

// out[j] = kNormalTable.Quantile(m[j]), j < n: eight at a time with AVX2 where the CPU has it
// (the same operations in the same order: the same bits), else one at a time.
void Quantiles(const std::uint32_t* __restrict m, int n, float* __restrict out);

// out[j] = PixelRng(key j).Normal(k) for n pixels whose keys have halves lo[j], hi[j].
void NormalsOf(const std::uint32_t* __restrict lo, const std::uint32_t* __restrict hi,
               std::uint32_t k, int n, std::uint32_t* __restrict bits, float* __restrict out);

// The per-pixel kernels of a chunk: plain loops over arrays, written so the compiler vectorizes
// them (no branches, no aliasing).
// Normalized coordinates of the rays through pixel centres (xc, yc) displaced by sigma (nu, nv)
// pixels, for a camera without distortion (where the displacement is exact).
void DisplaceRays(int n, const float* __restrict xc, const float* __restrict yc,
                  const float* __restrict sigma, const float* __restrict nu,
                  const float* __restrict nv, float inv_fx, float inv_fy, float* __restrict x,
                  float* __restrict y);

// d = R (x, y, 1), in Eigen's order of the products' sums.
void RotateRays(int n, const Eigen::Matrix3f& R, const float* __restrict x,
                const float* __restrict y, float* __restrict dx, float* __restrict dy,
                float* __restrict dz);

// o = R v, bit for bit Eigen's Matrix3f * Vector3f (row i: R(i,0) v0 + (R(i,1) v1 + R(i,2) v2)).
void RotateVectors(int n, const Eigen::Matrix3f& R, const float* __restrict vx,
                   const float* __restrict vy, const float* __restrict vz, float* __restrict ox,
                   float* __restrict oy, float* __restrict oz);

// FloorPlane::Intersect of each ray: what it hits if the grid clears it. The normal's x and y
// are 0 (the floor's, or none).
void FloorHits(int n, const FloorPlane& floor, const Eigen::Vector3f& origin,
               const float* __restrict dx, const float* __restrict dy, const float* __restrict dz,
               int* __restrict object, float* __restrict t, float* __restrict nz);

// cos(theta) of each hit (1 where nothing was hit), clamped to [0, 1].
void Incidence(int n, const int* __restrict object, const float* __restrict nx,
               const float* __restrict ny, const float* __restrict nz, const float* __restrict dx,
               const float* __restrict dy, const float* __restrict dz, float* __restrict cos_theta);

// Lambertian shading of each hit's albedo (ar, ag, ab of the object, indexed by object + 1) under
// one directional light plus ambient, with Gaussian noise (g, sigma in 8-bit levels); black where
// nothing was hit.
void ShadeColours(int n, const int* __restrict object, const float* __restrict nx,
                  const float* __restrict ny, const float* __restrict nz,
                  const Eigen::Vector3f& light, double ambient, double diffuse,
                  const float* __restrict ar, const float* __restrict ag,
                  const float* __restrict ab, double sigma, const float* __restrict gr,
                  const float* __restrict gg, const float* __restrict gb,
                  std::uint8_t* __restrict r8, std::uint8_t* __restrict g8,
                  std::uint8_t* __restrict b8);

// NoisyDepthsOf for the sensor's axial noise model (a template cannot be cloned for AVX2).
void NoisyDepths(AxialNoise model, int n, const int* __restrict object, const float* __restrict t,
                 const float* __restrict cos_theta, const float* __restrict albedo,
                 const float* __restrict g_amplitude, const float* __restrict g_axial,
                 double min_range, double max_range, double amplitude_noise,
                 double amplitude_threshold, double axial_scale, float* __restrict depth);

// Flying-pixel candidates of one row of depths (0: no return), given with a zero on each side
// (`padded`, w + 2 long) and the rows above and below (zeros beyond the image): each pixel's
// largest jump to a 4-neighbour with a return (tested left, right, up, down; the first of equal
// jumps wins), that neighbour's depth, and whether the pixel has a return and the jump exceeds
// `edge`.
void DepthJumps(int w, const float* __restrict padded, const float* __restrict up,
                const float* __restrict down, float edge, float* __restrict other,
                std::uint8_t* __restrict candidate);

// Depth to millimetres and points: z (0 or less: no return) rounded to whole millimetres when
// `quantise` (round half up: z >= 0); 0 mm and a NaN point where the rounded depth is none or
// beyond 65.535 m, else the point z (xc, yc, 1) of the pixel-centre ray, as a driver computes it.
void MillimetreDepths(int w, const double* __restrict z, bool quantise, const float* __restrict xc,
                      const float* __restrict yc, std::uint16_t* __restrict mm,
                      float* __restrict px, float* __restrict py, float* __restrict pz,
                      std::uint8_t* __restrict valid);

// out[j] = ClampedRound(x[j], top), four at a time.
void ClampedRounds(int n, const double* __restrict x, int top, int* __restrict out);

// Colour registration's bins of a row's returns z (NaN or 0 and less: none, -1): for pixel u,
// q = u + fb / z, its bin ClampedRound(q + pad, top) and the bin it takes its colour from,
// ClampedRound(q + du + pad, top).
void RegistrationBins(int w, const float* __restrict z, double fb, double pad, double du, int top,
                      int* __restrict bin, int* __restrict colour_bin);

// The cell of a kCells x kCells grid over normalized coordinates (x - lo) * inv_cell that each ray
// falls in, or kCells^2 for rays outside it.
void GridCells(int n, const float* __restrict x, const float* __restrict y, float lo_x, float lo_y,
               float inv_x, float inv_y, int cells, int* __restrict cell);

// The lateral sigma of each grazing hit (cos(theta) below recast_cos) and whether it is one;
// sigma0 elsewhere.
void GrazingSigmas(int n, const int* __restrict object, const float* __restrict cos_theta,
                   float recast_cos, float sigma0, float* __restrict sigma,
                   std::uint8_t* __restrict grazing);

}  // namespace cylpose::simulator::internal
