#include "simulator/internal/pixel_kernels.h"

#include <cstring>
#include <limits>

#include <immintrin.h>

#include "core/avx2_clones.h"
#include "simulator/random.h"

namespace cylpose::simulator::internal {

// Four keys a step in the AVX2 clone (its 64-bit multiplies made of 32-bit ones), where the
// baseline makes two.
CYLPOSE_AVX2_CLONES void PixelKeys(std::uint64_t view_key, std::uint64_t first, int n,
                                   std::uint32_t* __restrict lo, std::uint32_t* __restrict hi) {
  for (int j = 0; j < n; ++j) {
    const std::uint64_t key = Mix64(view_key ^ (first + static_cast<std::uint64_t>(j)));
    lo[j] = static_cast<std::uint32_t>(key);
    hi[j] = static_cast<std::uint32_t>(key >> 32);
  }
}

namespace {

// NormalTable::Quantile, eight inputs a step. GCC vectorizes the scalar loop with two 4-byte
// loads and two inserts per table entry (and AVX2's gathers are slower still on this CPU:
// 8.06-8.09 against 7.54-7.55 ms a paper-rig frame on one thread); here each entry is one 8-byte
// load, its value and rise split by shuffles. No FMA: the multiply and the add round as the
// scalar code's do, so the bits are the same (tests/simulator/random_test.cpp holds all 2^23).
// Returns how many it did: n rounded down to eight.
__attribute__((target("avx2"))) int QuantilesAvx2(const std::uint32_t* __restrict m, int n,
                                                  float* __restrict out) {
  using T = NormalTable;
  const auto* table = reinterpret_cast<const char*>(kNormalTable.bin_floats());
  const __m256i zero = _mm256_setzero_si256();
  const __m256i mirror = _mm256_set1_epi32(static_cast<int>(2 * T::kHalf - 1));
  const __m256i fine_start = _mm256_set1_epi32(static_cast<int>(T::kFineStart));
  const __m256i coarse_start = _mm256_set1_epi32(static_cast<int>(T::kCoarseStart));
  const __m256i fine_base = _mm256_set1_epi32(static_cast<int>(T::kFineBase));
  const __m256i deep_base = _mm256_set1_epi32(static_cast<int>(T::kDeepBase));
  const __m256i coarse_low = _mm256_set1_epi32((1 << T::kCoarseShift) - 1);
  const __m256i fine_low = _mm256_set1_epi32((1 << T::kFineShift) - 1);
  const __m256 half = _mm256_set1_ps(0.5f);
  const __m256 coarse_scale = _mm256_set1_ps(1.0f / (1u << T::kCoarseShift));
  const __m256 fine_scale = _mm256_set1_ps(1.0f / (1u << T::kFineShift));
  const __m256 sign = _mm256_set1_ps(-0.0f);
  alignas(32) std::uint32_t at[8];
  int j = 0;
  for (; j + 8 <= n; j += 8) {
    const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(m + j));
    const __m256i upper = _mm256_cmpgt_epi32(_mm256_srli_epi32(v, 22), zero);
    const __m256i mf = _mm256_blendv_epi8(v, _mm256_xor_si256(v, mirror), upper);
    // mf < 2^22: the signed compares are the unsigned ones.
    const __m256i deep = _mm256_cmpgt_epi32(fine_start, mf);
    const __m256i fine = _mm256_cmpgt_epi32(coarse_start, mf);
    const __m256i coarse_index = _mm256_srli_epi32(mf, T::kCoarseShift);
    const __m256i fine_index = _mm256_add_epi32(fine_base, _mm256_srli_epi32(mf, T::kFineShift));
    const __m256i deep_index = _mm256_add_epi32(deep_base, mf);
    const __m256i index =
        _mm256_blendv_epi8(_mm256_blendv_epi8(coarse_index, fine_index, fine), deep_index, deep);
    _mm256_store_si256(reinterpret_cast<__m256i*>(at), _mm256_slli_epi32(index, 3));  // bytes
    const __m256 coarse_f = _mm256_mul_ps(
        _mm256_add_ps(_mm256_cvtepi32_ps(_mm256_and_si256(mf, coarse_low)), half), coarse_scale);
    const __m256 fine_f = _mm256_mul_ps(
        _mm256_add_ps(_mm256_cvtepi32_ps(_mm256_and_si256(mf, fine_low)), half), fine_scale);
    const __m256 f = _mm256_blendv_ps(coarse_f, fine_f, _mm256_castsi256_ps(fine));
    // Entries 0, 1, 4, 5 and 2, 3, 6, 7 as (value, rise) pairs in two registers' 128-bit lanes.
    auto pair = [&](int a, int b) {
      return _mm_castpd_ps(_mm_loadh_pd(_mm_load_sd(reinterpret_cast<const double*>(table + at[a])),
                                        reinterpret_cast<const double*>(table + at[b])));
    };
    const __m256 e0 = _mm256_insertf128_ps(_mm256_castps128_ps256(pair(0, 1)), pair(4, 5), 1);
    const __m256 e1 = _mm256_insertf128_ps(_mm256_castps128_ps256(pair(2, 3)), pair(6, 7), 1);
    const __m256 value = _mm256_shuffle_ps(e0, e1, _MM_SHUFFLE(2, 0, 2, 0));
    const __m256 delta = _mm256_shuffle_ps(e0, e1, _MM_SHUFFLE(3, 1, 3, 1));
    const __m256 q = _mm256_add_ps(value, _mm256_mul_ps(f, delta));
    _mm256_storeu_ps(out + j,
                     _mm256_blendv_ps(q, _mm256_xor_ps(q, sign), _mm256_castsi256_ps(upper)));
  }
  return j;
}

}  // namespace

void Quantiles(const std::uint32_t* __restrict m, int n, float* __restrict out) {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  for (int j = avx2 ? QuantilesAvx2(m, n, out) : 0; j < n; ++j) {
    out[j] = kNormalTable.Quantile(m[j]);
  }
}

// out[j] = PixelRng(key j).Normal(k) for n pixels whose keys have halves lo[j], hi[j].
CYLPOSE_AVX2_CLONES void NormalsOf(const std::uint32_t* __restrict lo,
                                   const std::uint32_t* __restrict hi, std::uint32_t k, int n,
                                   std::uint32_t* __restrict bits, float* __restrict out) {
  for (int j = 0; j < n; ++j) bits[j] = PixelRng::Bits23(lo[j], hi[j], k);
  Quantiles(bits, n, out);
}

// The per-pixel kernels of a chunk: plain loops over arrays, written so the compiler vectorizes
// them (no branches, no aliasing).

// Normalized coordinates of the rays through pixel centres (xc, yc) displaced by sigma (nu, nv)
// pixels, for a camera without distortion (where the displacement is exact).
CYLPOSE_AVX2_CLONES void DisplaceRays(int n, const float* __restrict xc, const float* __restrict yc,
                                      const float* __restrict sigma, const float* __restrict nu,
                                      const float* __restrict nv, float inv_fx, float inv_fy,
                                      float* __restrict x, float* __restrict y) {
  for (int j = 0; j < n; ++j) {
    x[j] = xc[j] + sigma[j] * nu[j] * inv_fx;
    y[j] = yc[j] + sigma[j] * nv[j] * inv_fy;
  }
}

// d = R (x, y, 1), in Eigen's order of the products' sums.
CYLPOSE_AVX2_CLONES void RotateRays(int n, const Eigen::Matrix3f& R, const float* __restrict x,
                                    const float* __restrict y, float* __restrict dx,
                                    float* __restrict dy, float* __restrict dz) {
  const float r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2);
  const float r10 = R(1, 0), r11 = R(1, 1), r12 = R(1, 2);
  const float r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
  for (int j = 0; j < n; ++j) {
    dx[j] = r00 * x[j] + (r01 * y[j] + r02);
    dy[j] = r10 * x[j] + (r11 * y[j] + r12);
    dz[j] = r20 * x[j] + (r21 * y[j] + r22);
  }
}

CYLPOSE_AVX2_CLONES void RotateVectors(int n, const Eigen::Matrix3f& R, const float* __restrict vx,
                                       const float* __restrict vy, const float* __restrict vz,
                                       float* __restrict ox, float* __restrict oy,
                                       float* __restrict oz) {
  const float r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2);
  const float r10 = R(1, 0), r11 = R(1, 1), r12 = R(1, 2);
  const float r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
  for (int j = 0; j < n; ++j) {
    ox[j] = r00 * vx[j] + (r01 * vy[j] + r02 * vz[j]);
    oy[j] = r10 * vx[j] + (r11 * vy[j] + r12 * vz[j]);
    oz[j] = r20 * vx[j] + (r21 * vy[j] + r22 * vz[j]);
  }
}

// FloorPlane::Intersect of each ray: what it hits if the grid clears it. The normal's x and y
// are 0 (the floor's, or none).
CYLPOSE_AVX2_CLONES void FloorHits(int n, const FloorPlane& floor, const Eigen::Vector3f& origin,
                                   const float* __restrict dx, const float* __restrict dy,
                                   const float* __restrict dz, int* __restrict object,
                                   float* __restrict t, float* __restrict nz) {
  const float inf = std::numeric_limits<float>::infinity();
  const int floor_object = floor.object;
  const bool has_floor = floor_object >= 0;
  const float rise = floor.z_m - origin.z(), ox = origin.x(), oy = origin.y();
  for (int j = 0; j < n; ++j) {
    const float tf = rise / dz[j];  // +-inf or NaN where dz = 0: no hit
    const float hx = ox + tf * dx[j], hy = oy + tf * dy[j];
    const bool hit = AllOf(has_floor, tf > 0, tf < inf, std::abs(hx) <= FloorPlane::kHalfSize,
                           std::abs(hy) <= FloorPlane::kHalfSize);
    object[j] = hit ? floor_object : -1;
    t[j] = hit ? tf : 0.0f;
    const float up = dz[j] > 0 ? -1.0f : 1.0f;  // facing the ray
    nz[j] = hit ? up : 0.0f;
  }
}

// cos(theta) of each hit (1 where nothing was hit), clamped to [0, 1].
CYLPOSE_AVX2_CLONES void Incidence(int n, const int* __restrict object, const float* __restrict nx,
                                   const float* __restrict ny, const float* __restrict nz,
                                   const float* __restrict dx, const float* __restrict dy,
                                   const float* __restrict dz, float* __restrict cos_theta) {
  for (int j = 0; j < n; ++j) {
    const float dot = Dot3(nx[j], ny[j], nz[j], dx[j], dy[j], dz[j]);
    const float norm = std::sqrt(Dot3(dx[j], dy[j], dz[j], dx[j], dy[j], dz[j]));
    // std::clamp(-dot / norm, 0, 1), written as max then min.
    const float c = std::min(std::max(-dot / norm, 0.0f), 1.0f);
    cos_theta[j] = object[j] < 0 ? 1.0f : c;
  }
}

// Lambertian shading of each hit's albedo (ar, ag, ab of the object, indexed by object + 1) under
// one directional light plus ambient, with Gaussian noise (g, sigma in 8-bit levels); black where
// nothing was hit.
CYLPOSE_AVX2_CLONES void ShadeColours(int n, const int* __restrict object,
                                      const float* __restrict nx, const float* __restrict ny,
                                      const float* __restrict nz, const Eigen::Vector3f& light,
                                      double ambient, double diffuse, const float* __restrict ar,
                                      const float* __restrict ag, const float* __restrict ab,
                                      double sigma, const float* __restrict gr,
                                      const float* __restrict gg, const float* __restrict gb,
                                      std::uint8_t* __restrict r8, std::uint8_t* __restrict g8,
                                      std::uint8_t* __restrict b8) {
  const float lx = light.x(), ly = light.y(), lz = light.z();
  for (int j = 0; j < n; ++j) {
    const float lambert = std::max(0.0f, -Dot3(nx[j], ny[j], nz[j], lx, ly, lz));
    const float shade = static_cast<float>(ambient + diffuse * lambert);
    const int o = object[j] + 1;
    // std::clamp(level + 0.5, 0, 255), written as max then min.
    const double r = std::min(std::max(255.0 * ar[o] * shade + sigma * gr[j] + 0.5, 0.0), 255.0);
    const double g = std::min(std::max(255.0 * ag[o] * shade + sigma * gg[j] + 0.5, 0.0), 255.0);
    const double b = std::min(std::max(255.0 * ab[o] * shade + sigma * gb[j] + 0.5, 0.0), 255.0);
    const bool hit = object[j] >= 0;
    r8[j] = hit ? static_cast<std::uint8_t>(r) : 0;
    g8[j] = hit ? static_cast<std::uint8_t>(g) : 0;
    b8[j] = hit ? static_cast<std::uint8_t>(b) : 0;
  }
}

// Each hit's depth with a return: in range, its amplitude albedo cos(theta) / z^2 (the
// object's albedo, indexed by object + 1; with
// relative noise g_amplitude) at least the threshold, plus axial noise (g_axial times the
// model's sigma); 0 where there is none.
template <AxialNoise kModel>
__attribute__((always_inline)) inline void NoisyDepthsOf(
    int n, const int* __restrict object, const float* __restrict t,
    const float* __restrict cos_theta, const float* __restrict albedo,
    const float* __restrict g_amplitude, const float* __restrict g_axial, double min_range,
    double max_range, double amplitude_noise, double amplitude_threshold, double axial_scale,
    float* __restrict depth) {
  for (int j = 0; j < n; ++j) {
    const double z_hit = t[j];  // the ray's z component is 1
    bool returned = AllOf(object[j] >= 0, z_hit >= min_range, z_hit <= max_range);
    const double z = returned ? z_hit : 1.0;  // keeps the arithmetic below finite
    const double amplitude = static_cast<double>(albedo[object[j] + 1]) * cos_theta[j] / (z * z) *
                             (1.0 + amplitude_noise * g_amplitude[j]);
    returned = AllOf(returned, !(amplitude < amplitude_threshold));
    double z_noisy = z;
    if constexpr (kModel != AxialNoise::kNone) {
      const double theta = AcosUnit(cos_theta[j]);
      z_noisy += axial_scale * AxialSigmaOf<kModel>(z, theta) * g_axial[j];
    }
    depth[j] = returned ? static_cast<float>(std::max(z_noisy, 1e-3)) : 0.0f;
  }
}
// NoisyDepthsOf for the sensor's axial noise model (a template cannot be cloned for AVX2).
CYLPOSE_AVX2_CLONES void NoisyDepths(AxialNoise model, int n, const int* __restrict object,
                                     const float* __restrict t, const float* __restrict cos_theta,
                                     const float* __restrict albedo,
                                     const float* __restrict g_amplitude,
                                     const float* __restrict g_axial, double min_range,
                                     double max_range, double amplitude_noise,
                                     double amplitude_threshold, double axial_scale,
                                     float* __restrict depth) {
  switch (model) {
    case AxialNoise::kNone:
      return NoisyDepthsOf<AxialNoise::kNone>(n, object, t, cos_theta, albedo, g_amplitude, g_axial,
                                              min_range, max_range, amplitude_noise,
                                              amplitude_threshold, axial_scale, depth);
    case AxialNoise::kKinectV2:
      return NoisyDepthsOf<AxialNoise::kKinectV2>(n, object, t, cos_theta, albedo, g_amplitude,
                                                  g_axial, min_range, max_range, amplitude_noise,
                                                  amplitude_threshold, axial_scale, depth);
    case AxialNoise::kKinectV1:
      return NoisyDepthsOf<AxialNoise::kKinectV1>(n, object, t, cos_theta, albedo, g_amplitude,
                                                  g_axial, min_range, max_range, amplitude_noise,
                                                  amplitude_threshold, axial_scale, depth);
  }
}

// Flying-pixel candidates of one row of depths (0: no return), given with a zero on each side
// (`padded`, w + 2 long) and the rows above and below (zeros beyond the image): each pixel's
// largest jump to a 4-neighbour with a return (tested left, right, up, down; the first of equal
// jumps wins), that neighbour's depth, and whether the pixel has a return and the jump exceeds
// `edge`.
CYLPOSE_AVX2_CLONES void DepthJumps(int w, const float* __restrict padded,
                                    const float* __restrict up, const float* __restrict down,
                                    float edge, float* __restrict other,
                                    std::uint8_t* __restrict candidate) {
  for (int u = 0; u < w; ++u) {
    const float centre = padded[u + 1];
    const float neighbours[4] = {padded[u], padded[u + 2], up[u], down[u]};
    float jump = 0, depth = 0;
    for (const float d : neighbours) {
      const float a = std::abs(d - centre);
      const bool take = AllOf(d != 0, a > jump);
      jump = take ? a : jump;
      depth = take ? d : depth;
    }
    other[u] = depth;
    candidate[u] = AllOf(centre != 0, jump > edge);
  }
}

// Depth to millimetres and points: z (0 or less: no return) rounded to whole millimetres when
// `quantise` (round half up: z >= 0); 0 mm and a NaN point where the rounded depth is none or
// beyond 65.535 m, else the point z (xc, yc, 1) of the pixel-centre ray, as a driver computes it.
CYLPOSE_AVX2_CLONES void MillimetreDepths(int w, const double* __restrict z, bool quantise,
                                          const float* __restrict xc, const float* __restrict yc,
                                          std::uint16_t* __restrict mm, float* __restrict px,
                                          float* __restrict py, float* __restrict pz,
                                          std::uint8_t* __restrict valid) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int u = 0; u < w; ++u) {
    const double capped = z[u] < 66.0 ? z[u] : 66.0;  // beyond any depth a uint16 holds
    const int rounded = static_cast<int>(capped * 1000.0 + 0.5);
    const double zq = quantise ? rounded / 1000.0 : z[u];
    const bool ok = AllOf(zq > 0, zq <= 65.535);
    mm[u] = ok ? static_cast<std::uint16_t>(rounded) : 0;
    px[u] = ok ? static_cast<float>(xc[u] * zq) : nan;
    py[u] = ok ? static_cast<float>(yc[u] * zq) : nan;
    pz[u] = ok ? static_cast<float>(zq) : nan;
    valid[u] = ok;
  }
}

namespace {

// Four doubles, floats and ints (GCC's vector extensions: one AVX register in the AVX2 clone, two
// SSE2 registers in the baseline's).
using Doubles4 = double __attribute__((vector_size(32)));
using Ints4 = int __attribute__((vector_size(16)));
using Floats4 = float __attribute__((vector_size(16)));

// ClampedRound's operations on four values (taken by reference: a 32-byte vector argument's ABI
// differs between the clones' targets).
[[gnu::always_inline]] inline Ints4 ClampedRound4(const Doubles4& x, int top) {
  const double h = static_cast<double>(top);
  const Doubles4 high = {h, h, h, h}, zero = {}, half = {0.5, 0.5, 0.5, 0.5};
  const Doubles4 below = x < high ? x : high;
  const Doubles4 c = x >= half ? below : zero;      // below 1/2 or NaN: 0
  return __builtin_convertvector(c + half, Ints4);  // truncation: c + 1/2 >= 0, its floor
}

}  // namespace

CYLPOSE_AVX2_CLONES void ClampedRounds(int n, const double* __restrict x, int top,
                                       int* __restrict out) {
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    Doubles4 x4;
    std::memcpy(&x4, x + j, sizeof x4);
    const Ints4 r = ClampedRound4(x4, top);
    std::memcpy(out + j, &r, sizeof r);
  }
  for (; j < n; ++j) out[j] = ClampedRound(x[j], top);
}

CYLPOSE_AVX2_CLONES void RegistrationBins(int w, const float* __restrict z, double fb, double pad,
                                          double du, int top, int* __restrict bin,
                                          int* __restrict colour_bin) {
  const Floats4 zero = {}, one = {1, 1, 1, 1};
  const Ints4 none = {-1, -1, -1, -1};
  const Doubles4 four = {4, 4, 4, 4};
  Doubles4 columns = {0, 1, 2, 3};  // u, exact
  int u = 0;
  for (; u + 4 <= w; u += 4, columns += four) {
    Floats4 z4;
    std::memcpy(&z4, z + u, sizeof z4);
    const Ints4 returns = z4 > zero;  // all ones where there is a return
    const Doubles4 q = columns + fb / __builtin_convertvector(returns ? z4 : one, Doubles4);
    const Ints4 b = returns ? ClampedRound4(q + pad, top) : none;
    const Ints4 c = returns ? ClampedRound4(q + du + pad, top) : none;
    std::memcpy(bin + u, &b, sizeof b);
    std::memcpy(colour_bin + u, &c, sizeof c);
  }
  for (; u < w; ++u) {
    const bool ok = z[u] > 0;
    const double q = u + fb / static_cast<double>(ok ? z[u] : 1.0f);
    bin[u] = ok ? ClampedRound(q + pad, top) : -1;
    colour_bin[u] = ok ? ClampedRound(q + du + pad, top) : -1;
  }
}

// The cell of a kCells x kCells grid over normalized coordinates (x - lo) * inv_cell that each ray
// falls in, or kCells^2 for rays outside it.
CYLPOSE_AVX2_CLONES void GridCells(int n, const float* __restrict x, const float* __restrict y,
                                   float lo_x, float lo_y, float inv_x, float inv_y, int cells,
                                   int* __restrict cell) {
  const float top = static_cast<float>(cells);
  for (int j = 0; j < n; ++j) {
    const float cx = (x[j] - lo_x) * inv_x, cy = (y[j] - lo_y) * inv_y;
    const bool inside = AllOf(cx >= 0, cy >= 0, cx < top, cy < top);
    // Clamped before converting (NaN to 0): only inside cells are used.
    const int ix = static_cast<int>(std::min(std::max(0.0f, cx), top - 1));
    const int iy = static_cast<int>(std::min(std::max(0.0f, cy), top - 1));
    cell[j] = inside ? iy * cells + ix : cells * cells;
  }
}

// The lateral sigma of each grazing hit (cos(theta) below recast_cos) and whether it is one;
// sigma0 elsewhere.
CYLPOSE_AVX2_CLONES void GrazingSigmas(int n, const int* __restrict object,
                                       const float* __restrict cos_theta, float recast_cos,
                                       float sigma0, float* __restrict sigma,
                                       std::uint8_t* __restrict grazing) {
  for (int j = 0; j < n; ++j) {
    const bool again = AllOf(object[j] >= 0, cos_theta[j] < recast_cos);
    const float full = LateralSigmaPxF(AcosUnit(cos_theta[j]));
    sigma[j] = again ? full : sigma0;
    grazing[j] = again;
  }
}

}  // namespace cylpose::simulator::internal
