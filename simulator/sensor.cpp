#include "simulator/sensor.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/error.h"
#include "core/units.h"
#include "simulator/random.h"

namespace cylpose::simulator {
namespace {

// Draw indices within one pixel's stream; each is one uniform (and one normal made from it).
enum Draw : std::uint32_t {
  kDrawLateralU = 0,
  kDrawLateralV = 1,
  kDrawAxial = 2,
  kDrawAmplitude = 3,
  kDrawColourR = 4,
  kDrawColourG = 5,
  kDrawColourB = 6,
  kDrawFlyingChance = 7,
  kDrawFlyingMix = 8,
};

// The pixel-centre table of one intrinsics, kept per thread: undistorted normalized coordinates.
struct CentreTable {
  CameraIntrinsics intrinsics;
  std::vector<float> x, y;
  Eigen::AlignedBox2f extent;  // theirs, widened by a margin for jittered rays
};

// Rows are rendered a chunk at a time, every per-pixel quantity of the chunk in its own array
// (structure of arrays): the loops over them vectorize and the chunk stays in cache between
// passes. Reused across chunks and calls on one thread: allocating (and page-faulting) a few
// megabytes per view cost more than the ray casting.
constexpr int kChunkRows = 4;
struct Chunk {
  std::vector<std::uint32_t> lo, hi, bits;  // each pixel's key halves; one draw's bits
  std::vector<std::uint8_t> r8, g8, b8;     // colour
  std::vector<float> nu, nv;                // lateral normal draws
  std::vector<float> x, y;                  // the ray's normalized camera coordinates
  std::vector<float> dx, dy, dz;            // and its direction in B
  std::vector<float> ax, ay, az;            // the directions of the whole chunk
  std::vector<int> object;                  // hit: Scene::object() index, -1 nothing
  std::vector<float> t, nx, ny, nz;         // hit: Embree's t (the z-depth) and unit normal
  std::vector<float> cos_theta;             // of the incidence
  std::vector<float> sigma;                 // the lateral sigma each ray was cast with, px
  std::vector<int> floor_object;            // a second pass's floor hits
  std::vector<float> floor_t, floor_nz;
  std::vector<float> g_axial, g_amplitude, g_r, g_g, g_b;  // normal draws
  std::vector<int> cast, recast;                           // pixels queued for Embree
  std::vector<int> cell;                                   // of the frustum grid
  std::vector<std::uint8_t> grazing;
  std::vector<Eigen::Vector3f> cast_dirs;
  std::vector<RayHit> cast_hits;
  std::vector<Eigen::Vector3f> alone_dirs;
  std::unique_ptr<bool[]> alone_hit;
  size_t alone_capacity{0};

  void Resize(int n) {
    for (auto* v : {&lo, &hi, &bits}) v->resize(n);
    for (auto* v : {&r8, &g8, &b8}) v->resize(n);
    for (auto* v :
         {&nu, &nv,        &x,     &y,       &dx,       &dy,      &dz,          &t,   &nx,  &ny,
          &nz, &cos_theta, &sigma, &floor_t, &floor_nz, &g_axial, &g_amplitude, &g_r, &g_g, &g_b}) {
      v->resize(n);
    }
    for (auto* v : {&ax, &ay, &az}) v->resize(n);
    for (auto* v : {&object, &floor_object, &cast, &recast, &cell}) v->resize(n);
    grazing.resize(n);
    cast_dirs.resize(n);
    cast_hits.resize(n);
  }
  bool* AloneHit(size_t n) {
    if (n > alone_capacity) {
      alone_capacity = std::max(n, 2 * alone_capacity);
      alone_hit.reset(new bool[alone_capacity]);
    }
    return alone_hit.get();
  }
};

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

// a . b in Eigen's order for 3-vectors, a0 b0 + (a1 b1 + a2 b2): the loops below give the bytes
// the Eigen expressions they replace gave.
inline float Dot3(float a0, float a1, float a2, float b0, float b1, float b2) {
  return a0 * b0 + (a1 * b1 + a2 * b2);
}

// The per-pixel kernels below are compiled twice, for AVX2 and for the baseline, and the loader
// picks one for the CPU. Neither enables FMA contraction, so both give the same bytes.
#if defined(__x86_64__) && defined(__GNUC__)
#define CYLPOSE_PIXEL_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define CYLPOSE_PIXEL_KERNEL
#endif

// a && b && ... without the short circuit, whose branches would keep the loops from vectorizing.
template <typename... Bools>
constexpr bool AllOf(Bools... b) {
  return (static_cast<unsigned>(b) & ...) != 0;
}

// out[j] = PixelRng(key j).Normal(k) for n pixels whose keys have halves lo[j], hi[j].
CYLPOSE_PIXEL_KERNEL void NormalsOf(const std::uint32_t* __restrict lo,
                                    const std::uint32_t* __restrict hi, std::uint32_t k, int n,
                                    std::uint32_t* __restrict bits, float* __restrict out) {
  for (int j = 0; j < n; ++j) bits[j] = PixelRng::Bits23(lo[j], hi[j], k);
  for (int j = 0; j < n; ++j) out[j] = kNormalTable.Quantile(bits[j]);
}

// The per-pixel kernels of a chunk: plain loops over arrays, written so the compiler vectorizes
// them (no branches, no aliasing).

// Normalized coordinates of the rays through pixel centres (xc, yc) displaced by sigma (nu, nv)
// pixels, for a camera without distortion (where the displacement is exact).
CYLPOSE_PIXEL_KERNEL void DisplaceRays(int n, const float* __restrict xc,
                                       const float* __restrict yc, const float* __restrict sigma,
                                       const float* __restrict nu, const float* __restrict nv,
                                       float inv_fx, float inv_fy, float* __restrict x,
                                       float* __restrict y) {
  for (int j = 0; j < n; ++j) {
    x[j] = xc[j] + sigma[j] * nu[j] * inv_fx;
    y[j] = yc[j] + sigma[j] * nv[j] * inv_fy;
  }
}

// d = R (x, y, 1), in Eigen's order of the products' sums.
CYLPOSE_PIXEL_KERNEL void RotateRays(int n, const Eigen::Matrix3f& R, const float* __restrict x,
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

// FloorPlane::Intersect of each ray: what it hits if the grid clears it. The normal's x and y
// are 0 (the floor's, or none).
CYLPOSE_PIXEL_KERNEL void FloorHits(int n, const FloorPlane& floor, const Eigen::Vector3f& origin,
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
CYLPOSE_PIXEL_KERNEL void Incidence(int n, const int* __restrict object, const float* __restrict nx,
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
CYLPOSE_PIXEL_KERNEL void ShadeColours(int n, const int* __restrict object,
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
CYLPOSE_PIXEL_KERNEL void NoisyDepths(AxialNoise model, int n, const int* __restrict object,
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
CYLPOSE_PIXEL_KERNEL void DepthJumps(int w, const float* __restrict padded,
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
CYLPOSE_PIXEL_KERNEL void MillimetreDepths(int w, const double* __restrict z, bool quantise,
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

// The cell of a kCells x kCells grid over normalized coordinates (x - lo) * inv_cell that each ray
// falls in, or kCells^2 for rays outside it.
CYLPOSE_PIXEL_KERNEL void GridCells(int n, const float* __restrict x, const float* __restrict y,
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
CYLPOSE_PIXEL_KERNEL void GrazingSigmas(int n, const int* __restrict object,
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

void RequireFiniteRange(double value, double lo, double hi, const std::string& source,
                        const char* field) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    throw InputError(source, field,
                     "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

// Which rays of a view may meet an object other than the floor: a grid over normalized camera
// coordinates (x/z, y/z), a cell marked when the projection of some object's bounding box
// overlaps it. A ray in an unmarked cell meets the floor or nothing, which FloorPlane answers
// without Embree; in the paper rig that is over 90 % of a view. Conservative: a box
// reaching behind the camera marks everything, and a ray outside the grid is always cast.
class FrustumGrid {
 public:
  // Kept per thread and reset per view: its tables, allocated afresh each view, cost page faults.
  void Reset(const std::vector<Eigen::Vector3d>& corners_B, const Eigen::Isometry3d& X_BC,
             const Eigen::AlignedBox2f& extent) {
    clear_ = false;
    lo_ = extent.min();
    const Eigen::Vector2f size = extent.sizes();
    inv_cell_ = Eigen::Vector2f(kCells / size.x(), kCells / size.y());
    marked_.assign(kCells * kCells + 1, 0);
    marked_.back() = 1;  // outside the grid
    const Eigen::Isometry3d X_CB = X_BC.inverse();
    for (size_t box = 0; box + 8 <= corners_B.size(); box += 8) {
      Eigen::AlignedBox2f rect;
      for (size_t c = box; c < box + 8; ++c) {
        const Eigen::Vector3d p_C = X_CB * corners_B[c];
        if (p_C.z() < 1e-3) {
          std::fill(marked_.begin(), marked_.end(), 1);
          return;
        }
        rect.extend(Eigen::Vector2f(static_cast<float>(p_C.x() / p_C.z()),
                                    static_cast<float>(p_C.y() / p_C.z())));
      }
      const Eigen::Vector2f a = (rect.min() - lo_).cwiseProduct(inv_cell_);
      const Eigen::Vector2f b = (rect.max() - lo_).cwiseProduct(inv_cell_);
      const int x0 = std::max(0, static_cast<int>(std::floor(a.x())));
      const int y0 = std::max(0, static_cast<int>(std::floor(a.y())));
      const int x1 = std::min(kCells - 1, static_cast<int>(std::floor(b.x())));
      const int y1 = std::min(kCells - 1, static_cast<int>(std::floor(b.y())));
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) marked_[y * kCells + x] = 1;
      }
    }
    // Summed-area table of the marks, for ClearOver.
    sums_.assign((kCells + 1) * (kCells + 1), 0);
    for (int y = 0; y < kCells; ++y) {
      for (int x = 0; x < kCells; ++x) {
        sums_[(y + 1) * (kCells + 1) + x + 1] =
            marked_[y * kCells + x] + sums_[y * (kCells + 1) + x + 1] +
            sums_[(y + 1) * (kCells + 1) + x] - sums_[y * (kCells + 1) + x];
      }
    }
    clear_ = true;
  }
  // Whether no ray of normalized coordinates in [x_lo, x_hi] x [y_lo, y_hi] can meet an object:
  // the rectangle is inside the grid, a cell from its edge, and no cell it touches, or a
  // neighbour of one (for the rays' float rounding), is marked.
  bool ClearOver(double x_lo, double y_lo, double x_hi, double y_hi) const {
    if (!clear_) return false;  // a box behind the camera marked everything
    const double ax = (x_lo - lo_.x()) * inv_cell_.x(), ay = (y_lo - lo_.y()) * inv_cell_.y();
    const double bx = (x_hi - lo_.x()) * inv_cell_.x(), by = (y_hi - lo_.y()) * inv_cell_.y();
    if (!(ax >= 1 && ay >= 1 && bx < kCells - 1 && by < kCells - 1)) return false;
    const int x0 = static_cast<int>(ax) - 1, y0 = static_cast<int>(ay) - 1;
    const int x1 = static_cast<int>(bx) + 2, y1 = static_cast<int>(by) + 2;  // exclusive
    const int row = kCells + 1;
    return sums_[y1 * row + x1] - sums_[y0 * row + x1] - sums_[y1 * row + x0] +
               sums_[y0 * row + x0] ==
           0;
  }
  // The cell of each ray of normalized coordinates (x, y); MayHitObject(cell) tells whether a ray
  // in it may meet an object (one outside the grid always may).
  void Cells(int n, const float* x, const float* y, int* cell) const {
    GridCells(n, x, y, lo_.x(), lo_.y(), inv_cell_.x(), inv_cell_.y(), kCells, cell);
  }
  bool MayHitObject(int cell) const { return marked_[cell] != 0; }

 private:
  static constexpr int kCells = 128;
  Eigen::Vector2f lo_, inv_cell_;
  std::vector<std::uint8_t> marked_;
  std::vector<int> sums_;
  bool clear_{false};
};

template <typename F>
void ParallelRows(int rows, int threads, F body) {
  if (threads <= 1) {
    body(0, rows);
    return;
  }
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, rows, 8),
                      [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end()); });
  });
}

}  // namespace

AxialNoise ParseAxialNoise(const std::string& name, const std::string& source,
                           const std::string& field) {
  if (name == "none") return AxialNoise::kNone;
  if (name == "kinect_v2") return AxialNoise::kKinectV2;
  if (name == "kinect_v1") return AxialNoise::kKinectV1;
  throw InputError(source, field,
                   "unknown noise model '" + name + "' (none, kinect_v2 or kinect_v1)");
}

const char* ToString(AxialNoise model) {
  switch (model) {
    case AxialNoise::kNone:
      return "none";
    case AxialNoise::kKinectV2:
      return "kinect_v2";
    case AxialNoise::kKinectV1:
      return "kinect_v1";
  }
  return "?";
}

NoiseOptions NoiseOptions::None() {
  NoiseOptions n;
  n.axial = AxialNoise::kNone;
  n.lateral = false;
  n.flying_pixels = false;
  n.dropouts = false;
  n.colour_sigma = 0;
  n.quantise = false;
  return n;
}

void NoiseOptions::Validate(const std::string& source) const {
  RequireFiniteRange(axial_scale, 0, 100, source, "axial_scale");
  RequireFiniteRange(flying_edge_m, 0, 100, source, "flying_edge_m");
  RequireFiniteRange(flying_probability, 0, 1, source, "flying_probability");
  RequireFiniteRange(amplitude_threshold, 0, 1e6, source, "amplitude_threshold");
  RequireFiniteRange(amplitude_noise, 0, 10, source, "amplitude_noise");
  RequireFiniteRange(colour_sigma, 0, 255, source, "colour_sigma");
}

void SensorModel::Validate(const std::string& source) const {
  intrinsics.Validate(source);
  if (!(std::isfinite(min_range_m) && min_range_m >= 0)) {
    throw InputError(source, "min_range_m", "must be a finite number >= 0");
  }
  if (!(std::isfinite(max_range_m) && max_range_m > min_range_m)) {
    throw InputError(source, "max_range_m", "must be finite and > min_range_m");
  }
  if (quantisation == DepthQuantisation::kDisparity) {
    RequireFiniteRange(disparity_baseline_m, 1e-3, 10, source, "disparity_baseline_m");
    RequireFiniteRange(disparity_step_px, 1e-4, 10, source, "disparity_step_px");
  }
  noise.Validate(source);
  if (!light_direction_B.allFinite() || light_direction_B.norm() < 1e-9) {
    throw InputError(source, "light_direction", "must be a finite non-zero vector");
  }
  RequireFiniteRange(ambient, 0, 1, source, "ambient");
  RequireFiniteRange(diffuse, 0, 1, source, "diffuse");
}

SensorModel KinectV2Sensor() { return SensorModel{}; }

SensorModel KinectV1Sensor() {
  SensorModel s;
  s.name = "kinect_v1";
  s.intrinsics = KinectV1Intrinsics();
  s.min_range_m = 0.5;
  s.max_range_m = 4.0;
  s.quantisation = DepthQuantisation::kDisparity;
  s.noise.axial = AxialNoise::kKinectV1;
  s.noise.flying_pixels = false;  // structured light: no time-of-flight mixing
  return s;
}

SensorModel SensorByName(const std::string& name, const std::string& source,
                         const std::string& field) {
  if (name == "kinect_v2") return KinectV2Sensor();
  if (name == "kinect_v1") return KinectV1Sensor();
  throw InputError(source, field, "unknown sensor model '" + name + "' (kinect_v2 or kinect_v1)");
}

double AxialSigmaM(AxialNoise model, double z, double theta) {
  switch (model) {
    case AxialNoise::kNone:
      return 0;
    case AxialNoise::kKinectV2:
      return AxialSigmaOf<AxialNoise::kKinectV2>(z, theta);
    case AxialNoise::kKinectV1:
      return AxialSigmaOf<AxialNoise::kKinectV1>(z, theta);
  }
  return 0;
}

double LateralSigmaPx(double theta) {
  theta = std::min(std::abs(theta), kMaxTheta);
  return 0.8 + 0.035 * theta / (kPi / 2 - theta);
}

RenderedView RenderView(const Scene& scene, const SensorModel& sensor,
                        const Eigen::Isometry3d& X_BC, std::uint64_t seed, int frame, int camera,
                        int threads) {
  RenderedView out;
  RenderView(scene, sensor, X_BC, seed, frame, camera, threads, &out);
  return out;
}

void RenderView(const Scene& scene, const SensorModel& sensor, const Eigen::Isometry3d& X_BC,
                std::uint64_t seed, int frame, int camera, int threads, RenderedView* out_view) {
  RenderedView& out = *out_view;
  const CameraIntrinsics& K = sensor.intrinsics;
  const NoiseOptions& noise = sensor.noise;
  const int W = K.width_px, H = K.height_px, N = W * H;
  const Eigen::Matrix3f R_BC = X_BC.linear().cast<float>();
  const Eigen::Vector3f origin_B = X_BC.translation().cast<float>();
  const std::uint64_t view_key =
      StreamKey(seed, static_cast<std::uint64_t>(frame), static_cast<std::uint64_t>(camera));

  // Normalized coordinates of every pixel centre, computed once per thread and intrinsics.
  thread_local CentreTable centre_table;
  if (!(centre_table.intrinsics == K) || centre_table.x.size() != static_cast<size_t>(N)) {
    centre_table.x.resize(N);
    centre_table.y.resize(N);
    Eigen::AlignedBox2f extent;
    for (int v = 0; v < H; ++v) {
      for (int u = 0; u < W; ++u) {
        const Eigen::Vector2f xy = K.Undistort(u, v).cast<float>();
        centre_table.x[v * W + u] = xy.x();
        centre_table.y[v * W + u] = xy.y();
        extent.extend(xy);
      }
    }
    const Eigen::Vector2f margin = 0.1f * extent.sizes();
    centre_table.extent = Eigen::AlignedBox2f(extent.min() - margin, extent.max() + margin);
    centre_table.intrinsics = K;
  }
  const CentreTable& centre = centre_table;
  const bool distorted = K.HasDistortion();
  const float inv_fx = static_cast<float>(1 / K.fx_px), inv_fy = static_cast<float>(1 / K.fy_px);
  // sigma_L(theta) exceeds its theta-free part by 0.05 px where cos(theta) < this.
  const float kRecastCos = static_cast<float>(std::cos(0.05 / (0.035 + 0.05) * (kPi / 2)));
  thread_local FrustumGrid grid_storage;
  grid_storage.Reset(scene.ObjectBoundsCorners(), X_BC, centre.extent);
  const FrustumGrid& grid = grid_storage;
  const FloorPlane floor = scene.floor();
  const Eigen::Vector3f light_B = sensor.light_direction_B.normalized().cast<float>();

  // What shading needs of each object, at index + 1 (0: nothing hit).
  const int num_materials = scene.num_objects() + 1;
  std::vector<std::uint8_t> label_of(num_materials, kLabelNothing);
  // Albedo, and the infrared albedo approximated by the mean of the visible one.
  std::vector<float> red_of(num_materials), green_of(num_materials), blue_of(num_materials),
      albedo_of(num_materials);
  for (int o = 0; o < scene.num_objects(); ++o) {
    const Scene::Object& object = scene.object(o);
    label_of[o + 1] = object.label;
    red_of[o + 1] = object.rgb.x();
    green_of[o + 1] = object.rgb.y();
    blue_of[o + 1] = object.rgb.z();
    albedo_of[o + 1] = object.rgb.mean();
  }

  // What each paper link would cover alone: the same rays, inside the link's projected bounds,
  // against the link alone. A ray that hit the link in the full scene hits it alone; one that
  // hit nothing misses it; one that hit the floor misses it when the link is on the camera's
  // side of the floor (the cast stopped at the floor with nothing before it). Only the rest are
  // cast.
  struct AloneBox {
    int link, u0, u1, v0, v1;
    bool floor_hides_nothing;
  };
  std::vector<AloneBox> alone_boxes;
  for (int link = 1; link <= 8; ++link) {
    const std::vector<Eigen::Vector3d> corners =
        scene.LabelBoundsCorners(static_cast<std::uint8_t>(link));
    if (corners.empty()) continue;
    int u0 = 0, u1 = W - 1, v0 = 0, v1 = H - 1;
    bool in_front = true;
    Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
    double z_lo = 1e30, z_hi = -1e30;
    for (const Eigen::Vector3d& p_B : corners) {
      z_lo = std::min(z_lo, p_B.z());
      z_hi = std::max(z_hi, p_B.z());
      const Eigen::Vector3d p_C = X_BC.inverse() * p_B;
      if (p_C.z() < 1e-3) in_front = false;
      if (!in_front) continue;
      const Eigen::Vector2d uv = K.Project(p_C);
      lo = lo.cwiseMin(uv);
      hi = hi.cwiseMax(uv);
    }
    if (in_front) {
      // The rays are jittered by up to a few sigma_L: widen the box by 8 px.
      u0 = std::max(0, static_cast<int>(std::floor(lo.x())) - 8);
      v0 = std::max(0, static_cast<int>(std::floor(lo.y())) - 8);
      u1 = std::min(W - 1, static_cast<int>(std::ceil(hi.x())) + 8);
      v1 = std::min(H - 1, static_cast<int>(std::ceil(hi.y())) + 8);
    }
    if (u0 > u1 || v0 > v1) continue;
    const double camera_z = origin_B.z(), floor_z = floor.z_m;
    const bool same_side =
        (camera_z > floor_z && z_lo > floor_z) || (camera_z < floor_z && z_hi < floor_z);
    alone_boxes.push_back({link, u0, u1, v0, v1, same_side});
  }

  // 1. Per chunk of rows: rays (jittered by the lateral noise's theta-free part) and the cast;
  // the incidence-dependent part of the lateral sigma matters only near grazing incidence: those
  // pixels are cast again with their full sigma (same normal draws: same direction of
  // displacement). Rays the frustum grid clears meet only the floor and skip Embree. Then range,
  // dropout, axial noise and colour; then the rays for the links alone.
  // Every pixel of every buffer is written below, so reused buffers need no clearing.
  out.depth_mm.resize(N);
  out.rgb.resize(3 * N);
  out.label.resize(N);
  // A cloud nobody else holds is reused: a fresh one costs thousands of page faults.
  if (!out.cloud || out.cloud.use_count() > 1 || out.cloud->width != static_cast<unsigned>(W) ||
      out.cloud->height != static_cast<unsigned>(H)) {
    out.cloud = std::make_shared<CloudXYZRGB>(W, H);
  }
  CloudXYZRGB* cloud = out.cloud.get();
  cloud->is_dense = false;
  thread_local std::vector<float> depth_buffer;  // before flying pixels; 0: no return
  std::vector<float>& depth_m = depth_buffer;
  depth_m.resize(N);
  std::array<std::atomic<int>, 9> alone_cast_hits{};
  const double axial_scale = noise.axial_scale, amplitude_noise = noise.amplitude_noise;
  const double colour_sigma = noise.colour_sigma;
  const double min_range = sensor.min_range_m, max_range = sensor.max_range_m;

  // Blocks of a row whose rays, however the lateral noise displaces them (by under 4.3 px:
  // 0.8 px times the normal table's 5.3 sigma), meet nothing: no object's projected box is near
  // and they point away from the floor. They skip every pass (sky, in most views' upper half).
  constexpr int kSkyBlock = 64;
  const int blocks_per_row = (W + kSkyBlock - 1) / kSkyBlock;
  std::vector<std::uint8_t> surely_sky(H * blocks_per_row, 0);
  if (!distorted) {
    const Eigen::Matrix3d& R = X_BC.linear();
    const float rise = floor.z_m - origin_B.z();  // as FloorHits computes it
    constexpr double kMargin = 5.0;               // px
    for (int v = 0; v < H; ++v) {
      for (int b = 0; b < blocks_per_row; ++b) {
        const double u_lo = b * kSkyBlock - kMargin;
        const double u_hi = std::min(W, (b + 1) * kSkyBlock) - 1 + kMargin;
        const double x_lo = (u_lo - K.cx_px) / K.fx_px, x_hi = (u_hi - K.cx_px) / K.fx_px;
        const double y_lo = (v - kMargin - K.cy_px) / K.fy_px;
        const double y_hi = (v + kMargin - K.cy_px) / K.fy_px;
        // dz is linear in (x, y): its extremes over the block are at the corners. With the
        // camera above the floor a ray meets it only pointing down (dz < 0), and below it only
        // pointing up; a margin covers the rays' float rounding.
        bool floor_clear = floor.object < 0 || rise == 0;
        if (!floor_clear) {
          floor_clear = true;
          for (const double x : {x_lo, x_hi}) {
            for (const double y : {y_lo, y_hi}) {
              const double dz = R(2, 0) * x + R(2, 1) * y + R(2, 2);
              floor_clear = floor_clear && (rise < 0 ? dz > 1e-6 : dz < -1e-6);
            }
          }
        }
        surely_sky[v * blocks_per_row + b] = floor_clear && grid.ClearOver(x_lo, y_lo, x_hi, y_hi);
      }
    }
  }

  auto render_rows = [&](int r0, int r1) {
    thread_local Chunk chunk;
    Chunk& c = chunk;
    if (c.lo.size() < static_cast<size_t>(kChunkRows * W)) c.Resize(kChunkRows * W);
    std::array<int, 9> alone_here{};
    for (int v0 = r0; v0 < r1; v0 += kChunkRows) {
      const int v1 = std::min(r1, v0 + kChunkRows);
      const int chunk_base = v0 * W, chunk_n = (v1 - v0) * W;
      // Every pass over pixels [chunk_base + s0, chunk_base + s1) of the chunk.
      auto run = [&](int s0, int s1) {
        const int base = chunk_base + s0, n = s1 - s0;
        const float* xc = centre.x.data() + base;
        const float* yc = centre.y.data() + base;
        for (int j = 0; j < n; ++j) {
          const std::uint64_t key = Mix64(view_key ^ static_cast<std::uint64_t>(base + j));
          c.lo[j] = static_cast<std::uint32_t>(key);
          c.hi[j] = static_cast<std::uint32_t>(key >> 32);
        }
        if (noise.lateral) {
          NormalsOf(c.lo.data(), c.hi.data(), kDrawLateralU, n, c.bits.data(), c.nu.data());
          NormalsOf(c.lo.data(), c.hi.data(), kDrawLateralV, n, c.bits.data(), c.nv.data());
        } else {
          std::fill_n(c.nu.begin(), n, 0.0f);
          std::fill_n(c.nv.begin(), n, 0.0f);
        }
        // The rays (x/z, y/z, 1) through the pixels displaced by sigma (nu, nv) pixels: not unit
        // length, so a hit's t is its z-depth. Without distortion the displacement is exact in
        // normalized coordinates; with it, the full undistortion runs. Then the floor, for the
        // pixels of the pass (all, then the recast ones); the grid sends those it does not clear
        // to Embree.
        int num_recast = 0;
        auto aim_and_shoot = [&](bool first) {
          int num_cast = 0;
          if (distorted) {
            for (int j = 0; j < n; ++j) {
              const float du = c.sigma[j] * c.nu[j], dv = c.sigma[j] * c.nv[j];
              Eigen::Vector2f xy(xc[j], yc[j]);
              if (du != 0 || dv != 0) {
                const int i = base + j;
                xy = K.Undistort(i % W + du, i / W + dv).cast<float>();
              }
              c.x[j] = xy.x();
              c.y[j] = xy.y();
            }
          } else {
            DisplaceRays(n, xc, yc, c.sigma.data(), c.nu.data(), c.nv.data(), inv_fx, inv_fy,
                         c.x.data(), c.y.data());
          }
          RotateRays(n, R_BC, c.x.data(), c.y.data(), c.dx.data(), c.dy.data(), c.dz.data());
          if (first) {
            FloorHits(n, floor, origin_B, c.dx.data(), c.dy.data(), c.dz.data(), c.object.data(),
                      c.t.data(), c.nz.data());
            std::fill_n(c.nx.begin(), n, 0.0f);
            std::fill_n(c.ny.begin(), n, 0.0f);
            grid.Cells(n, c.x.data(), c.y.data(), c.cell.data());
            for (int j = 0; j < n; ++j) {
              c.cast[num_cast] = j;  // kept when the cell is marked
              num_cast += grid.MayHitObject(c.cell[j]);
            }
          } else {  // only the recast pixels take their new hits
            FloorHits(n, floor, origin_B, c.dx.data(), c.dy.data(), c.dz.data(),
                      c.floor_object.data(), c.floor_t.data(), c.floor_nz.data());
            grid.Cells(n, c.x.data(), c.y.data(), c.cell.data());
            for (int k = 0; k < num_recast; ++k) {
              const int j = c.recast[k];
              if (grid.MayHitObject(c.cell[j])) {
                c.cast[num_cast++] = j;
              } else {
                c.object[j] = c.floor_object[j];
                c.t[j] = c.floor_t[j];
                c.nx[j] = c.ny[j] = 0;
                c.nz[j] = c.floor_nz[j];
              }
            }
          }
          for (int k = 0; k < num_cast; ++k) {
            const int j = c.cast[k];
            c.cast_dirs[k] = Eigen::Vector3f(c.dx[j], c.dy[j], c.dz[j]);
          }
          scene.Intersect(origin_B, c.cast_dirs.data(), num_cast, c.cast_hits.data());
          for (int k = 0; k < num_cast; ++k) {
            const int j = c.cast[k];
            const RayHit& hit = c.cast_hits[k];
            c.object[j] = hit.object;
            c.t[j] = hit.t;
            c.nx[j] = hit.normal_B.x();
            c.ny[j] = hit.normal_B.y();
            c.nz[j] = hit.normal_B.z();
          }
          Incidence(n, c.object.data(), c.nx.data(), c.ny.data(), c.nz.data(), c.dx.data(),
                    c.dy.data(), c.dz.data(), c.cos_theta.data());
        };
        std::fill_n(c.sigma.begin(), n, kLateralSigma0);
        aim_and_shoot(true);
        if (noise.lateral) {
          // Grazing hits again with their full sigma.
          GrazingSigmas(n, c.object.data(), c.cos_theta.data(), kRecastCos, kLateralSigma0,
                        c.sigma.data(), c.grazing.data());
          for (int j = 0; j < n; ++j) {
            c.recast[num_recast] = j;  // kept when grazing
            num_recast += c.grazing[j];
          }
          if (num_recast > 0) aim_and_shoot(false);
        }

        // Range, dropout, axial noise, colour, over the spans of blocks with a hit: much of a view
        // is sky, whose pixels keep the defaults (no label, black, no return).
        std::uint8_t* label = out.label.data() + base;
        std::uint8_t* rgb = out.rgb.data() + 3 * base;
        pcl::PointXYZRGB* points = cloud->points.data() + base;
        float* depth = depth_m.data() + base;
        const double threshold =
            noise.dropouts ? noise.amplitude_threshold : -std::numeric_limits<double>::infinity();
        auto shade = [&](int j0, int j1) {
          const int m = j1 - j0;
          auto normals = [&](std::uint32_t k, std::vector<float>& g) {
            NormalsOf(c.lo.data() + j0, c.hi.data() + j0, k, m, c.bits.data(), g.data() + j0);
          };
          if (colour_sigma > 0) {
            normals(kDrawColourR, c.g_r);
            normals(kDrawColourG, c.g_g);
            normals(kDrawColourB, c.g_b);
          }
          if (noise.dropouts) normals(kDrawAmplitude, c.g_amplitude);
          if (noise.axial != AxialNoise::kNone) normals(kDrawAxial, c.g_axial);
          for (int j = j0; j < j1; ++j) label[j] = label_of[c.object[j] + 1];
          // Colour: the RGB camera sees the surface whether or not the depth camera gets a return.
          ShadeColours(m, c.object.data() + j0, c.nx.data() + j0, c.ny.data() + j0,
                       c.nz.data() + j0, light_B, sensor.ambient, sensor.diffuse, red_of.data(),
                       green_of.data(), blue_of.data(), colour_sigma, c.g_r.data() + j0,
                       c.g_g.data() + j0, c.g_b.data() + j0, c.r8.data() + j0, c.g8.data() + j0,
                       c.b8.data() + j0);
          for (int j = j0; j < j1; ++j) {
            rgb[3 * j] = c.r8[j];
            rgb[3 * j + 1] = c.g8[j];
            rgb[3 * j + 2] = c.b8[j];
            points[j].rgba = 0xff000000u | static_cast<std::uint32_t>(c.r8[j]) << 16 |
                             static_cast<std::uint32_t>(c.g8[j]) << 8 | c.b8[j];
          }
          NoisyDepths(noise.axial, m, c.object.data() + j0, c.t.data() + j0,
                      c.cos_theta.data() + j0, albedo_of.data(), c.g_amplitude.data() + j0,
                      c.g_axial.data() + j0, min_range, max_range, amplitude_noise, threshold,
                      axial_scale, depth + j0);
        };
        auto sky = [&](int j0, int j1) {
          std::fill(label + j0, label + j1, kLabelNothing);
          std::fill(rgb + 3 * j0, rgb + 3 * j1, 0);
          std::fill(depth + j0, depth + j1, 0.0f);
          for (int j = j0; j < j1; ++j) points[j].rgba = 0xff000000u;
        };
        constexpr int kBlock = 64;
        int span = 0;  // start of the run of blocks with hits being collected
        for (int b0 = 0; b0 < n; b0 += kBlock) {
          const int b1 = std::min(n, b0 + kBlock);
          int hits = 0;
          for (int j = b0; j < b1; ++j) hits += c.object[j] >= 0;
          if (hits > 0) continue;
          if (span < b0) shade(span, b0);
          sky(b0, b1);
          span = b1;
        }
        if (span < n) shade(span, n);

        // The rays' directions, for the link-alone pass below.
        std::copy_n(c.dx.begin(), n, c.ax.begin() + s0);
        std::copy_n(c.dy.begin(), n, c.ay.begin() + s0);
        std::copy_n(c.dz.begin(), n, c.az.begin() + s0);
      };
      int span = -1;  // start of the run of blocks that need the passes
      for (int v = v0; v < v1; ++v) {
        for (int b = 0; b < blocks_per_row; ++b) {
          const int j0 = (v - v0) * W + b * kSkyBlock;
          const int j1 = j0 + std::min(kSkyBlock, W - b * kSkyBlock);
          if (!surely_sky[v * blocks_per_row + b]) {
            if (span < 0) span = j0;
            continue;
          }
          if (span >= 0) run(span, j0);
          span = -1;
          const int i0 = chunk_base + j0, i1 = chunk_base + j1;
          std::fill(out.label.begin() + i0, out.label.begin() + i1, kLabelNothing);
          std::fill(out.rgb.begin() + 3 * i0, out.rgb.begin() + 3 * i1, 0);
          std::fill(depth_m.begin() + i0, depth_m.begin() + i1, 0.0f);
          for (int i = i0; i < i1; ++i) cloud->points[i].rgba = 0xff000000u;
        }
      }
      if (span >= 0) run(span, chunk_n);

      const std::uint8_t* label = out.label.data() + chunk_base;
      for (const AloneBox& box : alone_boxes) {
        const int va = std::max(v0, box.v0), vb = std::min(v1 - 1, box.v1);
        if (va > vb) continue;
        c.alone_dirs.clear();
        for (int v = va; v <= vb; ++v) {
          for (int u = box.u0; u <= box.u1; ++u) {
            const int j = (v - v0) * W + u;
            const std::uint8_t l = label[j];
            if (l == box.link || l == kLabelNothing ||
                (l == kLabelFloor && box.floor_hides_nothing)) {
              continue;
            }
            c.alone_dirs.emplace_back(c.ax[j], c.ay[j], c.az[j]);
          }
        }
        if (c.alone_dirs.empty()) continue;
        bool* hit = c.AloneHit(c.alone_dirs.size());
        scene.IntersectLabelAlone(static_cast<std::uint8_t>(box.link), origin_B,
                                  c.alone_dirs.data(), static_cast<int>(c.alone_dirs.size()), hit);
        alone_here[box.link] += static_cast<int>(std::count(hit, hit + c.alone_dirs.size(), true));
      }
    }
    for (int l = 0; l < 9; ++l) alone_cast_hits[l] += alone_here[l];  // integer sums
  };
  ParallelRows(H, threads, render_rows);

  // 2. Flying pixels: an edge pixel's return mixes its depth with its neighbour's across the
  // edge (reading the depths before mixing, so the result does not depend on visiting order);
  // quantisation; the cloud (from the depth image and the pixel-centre rays, as a real driver
  // computes it); counts.
  const bool flying = noise.flying_pixels && noise.flying_probability > 0;
  // jump > flying_edge_m (a double) as a float comparison: the largest float not above it.
  float edge = static_cast<float>(noise.flying_edge_m);
  if (edge > noise.flying_edge_m)
    edge = std::nextafter(edge, -std::numeric_limits<float>::infinity());
  std::array<std::atomic<int>, kNumLabels> labelled{}, visible{};
  auto finish_rows = [&](int r0, int r1) {
    thread_local std::vector<float> padded, other, zeros;
    thread_local std::vector<float> px, py, pz;
    thread_local std::vector<double> z;
    thread_local std::vector<std::uint8_t> candidate, valid;
    padded.assign(W + 2, 0.0f);
    zeros.assign(W, 0.0f);
    other.resize(W);
    for (auto* b : {&px, &py, &pz}) b->resize(W);
    candidate.resize(W);
    valid.resize(W);
    z.resize(W);
    // Four histograms, by column: consecutive pixels mostly share a label.
    std::array<std::array<int, kNumLabels>, 4> labelled_here{}, visible_here{};
    for (int v = r0; v < r1; ++v) {
      const float* row = depth_m.data() + v * W;
      for (int u = 0; u < W; ++u) z[u] = row[u];
      if (flying) {
        std::copy(row, row + W, padded.begin() + 1);
        DepthJumps(W, padded.data(), v > 0 ? row - W : zeros.data(),
                   v + 1 < H ? row + W : zeros.data(), edge, other.data(), candidate.data());
        for (int u = 0; u < W; ++u) {
          if ((u & 15) == 0 && u + 16 <= W) {  // most blocks of 16 have no edge
            std::uint32_t any = 0;
            for (int k = u; k < u + 16; ++k) any |= candidate[k];
            if (any == 0) {
              u += 15;
              continue;
            }
          }
          if (!candidate[u]) continue;
          const PixelRng rng(Mix64(view_key ^ static_cast<std::uint64_t>(v * W + u)));
          if (rng.UniformF(kDrawFlyingChance) < noise.flying_probability) {
            z[u] = row[u] + rng.UniformF(kDrawFlyingMix) * (other[u] - row[u]);
          }
        }
      }
      if (noise.quantise && sensor.quantisation == DepthQuantisation::kDisparity) {
        const double fb = K.fx_px * sensor.disparity_baseline_m;
        const double step = sensor.disparity_step_px;
        for (int u = 0; u < W; ++u) {
          if (z[u] > 0) z[u] = fb / (std::round(fb / z[u] / step) * step);
        }
      }
      MillimetreDepths(W, z.data(), noise.quantise, centre.x.data() + v * W,
                       centre.y.data() + v * W, out.depth_mm.data() + v * W, px.data(), py.data(),
                       pz.data(), valid.data());
      const std::uint8_t* label = out.label.data() + v * W;
      pcl::PointXYZRGB* points = cloud->points.data() + v * W;
      for (int u = 0; u < W; ++u) {
        points[u].x = px[u];
        points[u].y = py[u];
        points[u].z = pz[u];
        ++labelled_here[u & 3][label[u]];
        visible_here[u & 3][label[u]] += valid[u];
      }
    }
    for (int l = 0; l < kNumLabels; ++l) {  // integer sums: the same in any order
      for (int k = 0; k < 4; ++k) {
        labelled[l] += labelled_here[k][l];
        visible[l] += visible_here[k][l];
      }
    }
  };
  ParallelRows(H, threads, finish_rows);
  for (int l = 0; l < kNumLabels; ++l) {
    out.labelled_pixels[l] = labelled[l];
    out.visible_points[l] = visible[l];
    out.alone_pixels[l] = 0;
  }
  for (const AloneBox& box : alone_boxes) {
    out.alone_pixels[box.link] = out.labelled_pixels[box.link] + alone_cast_hits[box.link];
  }
}

}  // namespace cylpose::simulator
