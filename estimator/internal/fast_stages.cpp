#include "estimator/internal/fast_stages.h"

#include <algorithm>
#include <cmath>
#include <limits>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "core/avx2_clones.h"
#include "estimator/internal/pcl_stages.h"
#include "estimator/internal/radial_lanes.h"
#include "estimator/internal/wall_fit.h"

namespace cylpose::estimator::fast {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Pixel offsets within a radius of 6 pixels, nearest first (ties in raster order): the order in
// which a point's image neighbours are taken.
constexpr int kSpiralRadius = 6;
struct Offset {
  int du, dv;
};
const std::vector<Offset>& Spiral() {
  static const std::vector<Offset> offsets = [] {
    constexpr int r = kSpiralRadius;
    std::vector<Offset> o;
    for (int dv = -r; dv <= r; ++dv) {
      for (int du = -r; du <= r; ++du) {
        if (du * du + dv * dv <= r * r) o.push_back({du, dv});
      }
    }
    std::stable_sort(o.begin(), o.end(), [](const Offset& a, const Offset& b) {
      return a.du * a.du + a.dv * a.dv < b.du * b.du + b.dv * b.dv;
    });
    return o;
  }();
  return offsets;
}

// Per view, which cluster each pixel's point is in (-1: none), its index there and its
// coordinates in B, a plane each, where the options filter outliers (RemoveOutliers reads eight
// neighbouring pixels' at once). A pixel that holds no point keeps whatever coordinates a frame
// left there (zero at first): read only under a mask.
struct Grid {
  int width{0}, height{0};
  std::vector<std::int8_t> label;
  std::vector<std::int32_t> slot;
  std::array<std::vector<float>, 3> xyz;
};

// One cluster's points in B, and where each came from.
struct Cluster {
  std::vector<Eigen::Vector3f> p;
  std::vector<int> view, pixel;
  std::vector<Eigen::Vector3f> normal;
  // Keeps the points i for which keep(i), in order, and takes the others out of their view's
  // grid (label -1); the kept ones' grid slots follow them.
  template <typename Keep>
  void Compact(std::vector<Grid>& grids, Keep keep);
  void Clear() {
    p.clear();
    view.clear();
    pixel.clear();
    normal.clear();
  }
};

}  // namespace

namespace {

// The characteristic polynomial p(x) = x^3 - a x^2 + b x - d of a symmetric 3 x 3 matrix has its
// eigenvalues as roots. Below the smallest root it is negative, increasing and concave, so
// Newton's method from 0 (covariances are positive semi-definite) climbs to that root without
// overshooting.
struct Characteristic {
  double a, b, d;
};

Characteristic CharacteristicOf(const Eigen::Matrix3d& c) {
  return {c.trace(),
          c(0, 0) * c(1, 1) - c(0, 1) * c(0, 1) + c(0, 0) * c(2, 2) - c(0, 2) * c(0, 2) +
              c(1, 1) * c(2, 2) - c(1, 2) * c(1, 2),
          c.determinant()};
}

double SmallestRoot(const Characteristic& c) {
  const double a = c.a, b = c.b, d = c.d;
  double x = 0;
  for (int i = 0; i < 50; ++i) {
    const double p = ((x - a) * x + b) * x - d, slope = (3 * x - 2 * a) * x + b;
    if (!(slope > 0)) break;  // a double or triple root: the fallback below decides
    const double step = p / slope;
    x -= step;
    if (std::abs(step) <= 1e-12 * a) break;
  }
  return x;
}

// The unit null vector of c - x I, x the smallest eigenvalue.
Eigen::Vector3d NullVector(const Eigen::Matrix3d& c, double x, double a) {
  // The largest cross product of two of its rows.
  const Eigen::Matrix3d m = c - x * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d crosses[3] = {m.row(0).cross(m.row(1)), m.row(0).cross(m.row(2)),
                                      m.row(1).cross(m.row(2))};
  int best = 0;
  for (int k = 1; k < 3; ++k) {
    if (crosses[k].squaredNorm() > crosses[best].squaredNorm()) best = k;
  }
  // Rows nearly parallel: the two smallest eigenvalues (nearly) coincide and any vector of
  // their plane would do; the general solver settles it.
  if (!(crosses[best].norm() > 1e-6 * a * a)) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c);
    return eig.eigenvectors().col(0);
  }
  return crosses[best].normalized();
}

}  // namespace

namespace root_kernels {

using lanes::Lanes;

// SmallestRoot of n characteristic polynomials (n a multiple of 4), four at a time: Newton's
// iterations are a chain of dependent multiplications and a division, so one polynomial leaves
// the FPU idle most of the time. Each lane takes SmallestRoot's steps and stops where it stops
// (a lane that has stopped keeps its x while the others go on), so the roots are its roots, bit
// for bit; no FMA contraction in either clone.
//
// Two groups of four side by side (kGroups): an iteration is a chain of a division's latency, so
// one group left the divider idle between its steps. A group that has stopped keeps its x.
CYLPOSE_AVX2_CLONES void SmallestRoots(const Characteristic* c, int n, double* roots) {
  using Mask = long long __attribute__((vector_size(32)));
  constexpr int kGroups = 2;
  const Lanes zero = {0, 0, 0, 0}, one = {1, 1, 1, 1};
  for (int j0 = 0; j0 < n; j0 += 4 * kGroups) {
    const int groups = std::min(kGroups, (n - j0) / 4);
    Lanes a[kGroups] = {}, b[kGroups] = {}, d[kGroups] = {}, tolerance[kGroups] = {};
    Lanes x[kGroups] = {};
    Mask active[kGroups] = {};
    for (int q = 0; q < groups; ++q) {
      const int j = j0 + 4 * q;
      a[q] = Lanes{c[j].a, c[j + 1].a, c[j + 2].a, c[j + 3].a};
      b[q] = Lanes{c[j].b, c[j + 1].b, c[j + 2].b, c[j + 3].b};
      d[q] = Lanes{c[j].d, c[j + 1].d, c[j + 2].d, c[j + 3].d};
      tolerance[q] = 1e-12 * a[q];
      active[q] = Mask{-1, -1, -1, -1};
    }
    const auto any = [&] {
      long long bits = 0;
      for (int q = 0; q < kGroups; ++q)
        bits |= active[q][0] | active[q][1] | active[q][2] | active[q][3];
      return bits != 0;
    };
    for (int i = 0; i < 50 && any(); ++i) {
      for (int q = 0; q < kGroups; ++q) {
        const Lanes p = ((x[q] - a[q]) * x[q] + b[q]) * x[q] - d[q];
        const Lanes slope = (3 * x[q] - 2 * a[q]) * x[q] + b[q];
        const Mask ok = active[q] & (slope > zero);
        const Lanes step = p / (ok ? slope : one);
        x[q] = ok ? x[q] - step : x[q];
        const Lanes magnitude = step < zero ? -step : step;
        active[q] = ok & ~(magnitude <= tolerance[q]);
      }
    }
    for (int q = 0; q < groups; ++q) {
      for (int k = 0; k < 4; ++k) roots[j0 + 4 * q + k] = x[q][k];
    }
  }
}

// NullVector of n matrices (n a multiple of 4, roots[i] the smallest eigenvalue of c[i] and
// p[i].a its trace), four at a time: its operations lane by lane, in Eigen's order (cross products
// coefficient by coefficient, squared norms (x^2 + y^2) + z^2, a correctly rounded root, each
// coefficient divided by the norm), so the same bits. The lanes whose rows are nearly parallel
// get settle[i] = 1 and no vector: the caller takes Eigen's solver there, as NullVector does.
CYLPOSE_AVX2_CLONES void NullVectors(const Eigen::Matrix3d* c, const double* roots,
                                     const Characteristic* p, int n, Eigen::Vector3d* out,
                                     unsigned char* settle) {
  for (int j = 0; j < n; j += 4) {
    Lanes m[3][3] = {};
    for (int r = 0; r < 3; ++r) {
      for (int q = 0; q < 3; ++q) {
        m[r][q] = Lanes{c[j](r, q), c[j + 1](r, q), c[j + 2](r, q), c[j + 3](r, q)};
      }
    }
    const Lanes x = {roots[j], roots[j + 1], roots[j + 2], roots[j + 3]};
    for (int r = 0; r < 3; ++r) m[r][r] = m[r][r] - x;
    // Rows (0, 1), (0, 2), (1, 2), crossed.
    constexpr int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    Lanes cross[3][3], squared[3];
    for (int k = 0; k < 3; ++k) {
      const Lanes* a = m[kPairs[k][0]];
      const Lanes* b = m[kPairs[k][1]];
      cross[k][0] = a[1] * b[2] - a[2] * b[1];
      cross[k][1] = a[2] * b[0] - a[0] * b[2];
      cross[k][2] = a[0] * b[1] - a[1] * b[0];
      squared[k] =
          (cross[k][0] * cross[k][0] + cross[k][1] * cross[k][1]) + cross[k][2] * cross[k][2];
    }
    for (int l = 0; l < 4; ++l) {
      int best = 0;
      for (int k = 1; k < 3; ++k) {
        if (squared[k][l] > squared[best][l]) best = k;
      }
      const double norm = std::sqrt(squared[best][l]), a = p[j + l].a;
      settle[j + l] = !(norm > 1e-6 * a * a);
      if (settle[j + l]) continue;
      out[j + l] = Eigen::Vector3d(cross[best][0][l] / norm, cross[best][1][l] / norm,
                                   cross[best][2][l] / norm);
    }
  }
}

// Covariance of each of n windows from its sums (1, x, y, z, xx, xy, xz, yy, yz, zz, kWindowSums
// doubles a window), four windows at a time: Eigen's second / m - mean mean' coefficient by
// coefficient (a division, a product, a difference), so the same bits. The loop held each
// window's nine quotients one at a time, a division's latency each and a store the next load
// could not forward from.
CYLPOSE_AVX2_CLONES void Covariances(const double* sums, int n, Eigen::Matrix3d* out) {
  constexpr int kS = kWindowSums;
  // (row, column) of the covariance and the sum of products it takes.
  constexpr int kEntries[6][3] = {{0, 0, 4}, {0, 1, 5}, {0, 2, 6}, {1, 1, 7}, {1, 2, 8}, {2, 2, 9}};
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const double* w = sums + static_cast<size_t>(j) * kS;
    Lanes channel[kS] = {};
    for (int ch = 0; ch < kS; ++ch) {
      channel[ch] = Lanes{w[ch], w[kS + ch], w[2 * kS + ch], w[3 * kS + ch]};
    }
    const Lanes m = channel[0];
    const Lanes mean[3] = {channel[1] / m, channel[2] / m, channel[3] / m};
    for (const auto& e : kEntries) {
      const Lanes c = channel[e[2]] / m - mean[e[0]] * mean[e[1]];
      for (int l = 0; l < 4; ++l) out[j + l](e[0], e[1]) = out[j + l](e[1], e[0]) = c[l];
    }
  }
  for (; j < n; ++j) {
    const double* w = sums + static_cast<size_t>(j) * kS;
    const double m = w[0];
    const Eigen::Vector3d mean(w[1] / m, w[2] / m, w[3] / m);
    Eigen::Matrix3d second;
    second << w[4], w[5], w[6], w[5], w[7], w[8], w[6], w[8], w[9];
    out[j] = second / m - mean * mean.transpose();
  }
}

}  // namespace root_kernels

Eigen::Vector3d SmallestEigenvector(const Eigen::Matrix3d& c) {
  const Characteristic p = CharacteristicOf(c);
  return NullVector(c, SmallestRoot(p), p.a);
}

void SmallestEigenvectors(const std::vector<Eigen::Matrix3d>& covariances,
                          std::vector<Eigen::Vector3d>& out) {
  const int n = static_cast<int>(covariances.size()), padded = (n + 3) / 4 * 4;
  // Padding of p(x) = x^3 - x^2, whose slope at 0 is 0: those lanes stop at once.
  std::vector<Characteristic> polynomials(padded, Characteristic{1, 0, 0});
  for (int i = 0; i < n; ++i) polynomials[i] = CharacteristicOf(covariances[i]);
  std::vector<double> roots(padded);
  root_kernels::SmallestRoots(polynomials.data(), padded, roots.data());
  // Whole groups of four in lanes; the last few, and the lanes that settle, one by one.
  const int whole = n / 4 * 4;
  std::vector<unsigned char> settle(n, 1);
  out.resize(n);
  root_kernels::NullVectors(covariances.data(), roots.data(), polynomials.data(), whole, out.data(),
                            settle.data());
  for (int i = 0; i < n; ++i) {
    if (settle[i]) out[i] = NullVector(covariances[i], roots[i], polynomials[i].a);
  }
}

namespace {

template <typename Keep>
void Cluster::Compact(std::vector<Grid>& grids, Keep keep) {
  size_t kept = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    Grid& grid = grids[view[i]];
    if (!keep(i)) {
      grid.label[pixel[i]] = -1;
      continue;
    }
    grid.slot[pixel[i]] = static_cast<std::int32_t>(kept);
    p[kept] = p[i];
    view[kept] = view[i];
    pixel[kept] = pixel[i];
    ++kept;
  }
  p.resize(kept);
  view.resize(kept);
  pixel.resize(kept);
}

// Reused across frames: no allocation once warm.
struct Buffers {
  std::array<Cluster, 3> clusters;
  std::vector<Grid> grids;
  std::vector<float> distance;                // RemoveOutliers': each point's sum, then mean ...
  std::vector<int> found;                     // ... over this many neighbours ...
  std::vector<int> neighbour;                 // ... eight points' neighbours' slots
  std::vector<int> steps;                     // the spiral as raster steps (SpiralSteps) ...
  int steps_width{-1};                        // ... for this width
  bool planes{false};                         // whether Segment wrote the grids' coordinates
  std::vector<double> table;                  // summed-area table of EstimateNormals
  std::vector<double> window_sums;            // EstimateNormals': the windows' sums ...
  std::vector<Eigen::Matrix3d> covariances;   // ... their covariances ...
  std::vector<int> covariance_of;             // ... the point each is of ...
  std::vector<Eigen::Vector3d> eigenvectors;  // ... and their normals
};

// ClassifyColour with the prefilter first.
Paint QuickColour(const ColourPrefilter& prefilter, std::uint8_t r, std::uint8_t g, std::uint8_t b,
                  const ColourThresholds& t) {
  return prefilter.Rejects(r, g, b) ? Paint::kNone : ClassifyColour(r, g, b, t);
}

// The slots of the first `count` points of `c`'s cluster nearest to point i in its image (i
// itself excluded), in spiral order, into out; returns how many it found. `delta` is the spiral
// as steps in the grid's raster (SpiralSteps of its width). Inside the image the test is
// branch-free: every pixel's slot is written and the count moves on only for the cluster's, as
// the cluster's edges made the branch a coin toss. out holds count + 7.
int ImageNeighbours(const Cluster& cluster, const std::vector<Grid>& grids, int c, int i, int count,
                    const std::vector<int>& delta, int* out) {
  const Grid& grid = grids[cluster.view[i]];
  const int W = grid.width, pixel = cluster.pixel[i];
  const int u = pixel % W, v = pixel / W;
  const std::vector<Offset>& spiral = Spiral();
  const std::int8_t* label = grid.label.data();
  const std::int32_t* slot = grid.slot.data();
  int found = 0;
  const int r = kSpiralRadius;
  if (u >= r && v >= r && u + r < W && v + r < grid.height) {  // the whole spiral is inside
    // Eight offsets between tests of the count: the last block may find up to seven more than
    // `count`, written past it (out holds count + 7) and not counted.
    size_t k = 1;
    for (; k + 8 <= delta.size() && found < count; k += 8) {
      for (size_t j = k; j < k + 8; ++j) {
        const int n = pixel + delta[j];
        out[found] = slot[n];
        found += label[n] == c;
      }
    }
    for (; k < delta.size() && found < count; ++k) {
      const int n = pixel + delta[k];
      out[found] = slot[n];
      found += label[n] == c;
    }
    return std::min(found, count);
  }
  for (size_t k = 1; k < spiral.size() && found < count; ++k) {
    const int uu = u + spiral[k].du, vv = v + spiral[k].dv;
    if (uu < 0 || vv < 0 || uu >= W || vv >= grid.height) continue;
    const int n = vv * W + uu;
    if (label[n] != c) continue;
    out[found++] = slot[n];
  }
  return found;
}

// The spiral's offsets as steps in a raster of width W.
void SpiralSteps(int W, std::vector<int>& delta) {
  delta.clear();
  for (const Offset& o : Spiral()) delta.push_back(o.dv * W + o.du);
}

// Merge, crop and colour segmentation in one pass over every view's pixels, or over the crop's
// returns (the same points in the same order, so the same clusters).
void Segment(const Observation& observation, const EstimatorOptions& o, Buffers& s,
             const Crop* crop) {
  for (Cluster& c : s.clusters) c.Clear();
  s.grids.resize(observation.views.size());
  const Eigen::Vector3f lo = o.crop_min_m.cast<float>(), hi = o.crop_max_m.cast<float>();
  const ReachGate gate(o);
  const ColourPrefilter prefilter(o.colour);
  const bool cropped = crop && crop->Of(o, observation.views.size());
  // The coordinate planes for the outlier filter alone (the original method has none).
  const bool planes = s.planes = o.outlier_removal;
  for (size_t v = 0; v < observation.views.size(); ++v) {
    const View& view = observation.views[v];
    Grid& grid = s.grids[v];
    grid.width = view.cloud ? static_cast<int>(view.cloud->width) : 0;
    grid.height = view.cloud ? static_cast<int>(view.cloud->height) : 0;
    const size_t n = static_cast<size_t>(grid.width) * grid.height;
    grid.label.assign(n, -1);
    grid.slot.resize(n);
    if (planes) {
      for (std::vector<float>& plane : grid.xyz) plane.resize(n);
    }
    if (n == 0) continue;
    const CloudXYZRGB& cloud = *view.cloud;
    // Pixel i, a return in the box at q in B, of paint `paint`.
    auto take = [&](size_t i, Paint paint, const Eigen::Vector3f& q) {
      const int c = static_cast<int>(paint);
      if (!gate.Within(c, q)) return;
      Cluster& cluster = s.clusters[c];
      grid.label[i] = static_cast<std::int8_t>(c);
      grid.slot[i] = static_cast<std::int32_t>(cluster.p.size());
      if (planes) {
        for (int a = 0; a < 3; ++a) grid.xyz[a][i] = q[a];
      }
      cluster.p.push_back(q);
      cluster.view.push_back(static_cast<int>(v));
      cluster.pixel.push_back(static_cast<int>(i));
    };
    if (cropped) {
      for (const Crop::Return& r : crop->views[v]) {
        take(static_cast<size_t>(r.pixel), static_cast<Paint>(r.paint), r.p_B);
      }
      continue;
    }
    const Eigen::Matrix3f R = view.X_BC.linear().cast<float>();
    const Eigen::Vector3f t = view.X_BC.translation().cast<float>();
    auto pixel = [&](size_t i) {
      const pcl::PointXYZRGB& p = cloud[i];
      const Paint paint = QuickColour(prefilter, p.r, p.g, p.b, o.colour);
      if (paint == Paint::kNone) return;
      if (!IsReturn(p)) return;
      const Eigen::Vector3f q = R * p.getVector3fMap() + t;
      if (!InBox(q, lo, hi)) return;
      take(i, paint, q);
    };
    // Most pixels are dark or grey: through the prefilter first, and only those it passes one
    // by one, in pixel order.
    constexpr int kStride = sizeof(pcl::PointXYZRGB) / sizeof(std::uint32_t);
    static_assert(sizeof(pcl::PointXYZRGB) % sizeof(std::uint32_t) == 0);
    VisitMasked(
        n,
        [&](size_t first, size_t groups, std::uint8_t* masks) {
          prefilter.PassingMasks(&cloud[8 * first].rgba, kStride, groups, masks);
        },
        pixel);
  }
  for (int c = 0; c < 3; ++c) {  // thinned as the reference thins, every stride-th point kept
    Cluster& cluster = s.clusters[c];
    const size_t stride = ThinningStride(cluster.p.size(), o.max_cluster_points);
    if (stride > 1) cluster.Compact(s.grids, [&](size_t i) { return i % stride == 0; });
  }
}

// total[l] = the sum over m < k of (p[slots[l][m]] - p[centre[l]]).norm(), in m's order, for
// eight points l side by side (slots[l] of row length `row`): the same float operations in the
// same order as one point alone (Eigen's (x^2 + y^2) + z^2, an IEEE square root, the sum from
// +0), four lanes to an SSE register where SSE is at hand. A row's neighbour m of point l is a
// vector's lane, so no distance is stored and read back.
void SumsOfDistances(const std::vector<Eigen::Vector3f>& p, const int* centre, const int* slots,
                     int row, int k, float* total) {
#if defined(__SSE2__)
  for (int half = 0; half < 2; ++half) {
    const int* lane = centre + 4 * half;
    const int* s = slots + static_cast<size_t>(4 * half) * row;
    const Eigen::Vector3f &a = p[lane[0]], &b = p[lane[1]], &c = p[lane[2]], &d = p[lane[3]];
    const __m128 x = _mm_setr_ps(a.x(), b.x(), c.x(), d.x());
    const __m128 y = _mm_setr_ps(a.y(), b.y(), c.y(), d.y());
    const __m128 z = _mm_setr_ps(a.z(), b.z(), c.z(), d.z());
    __m128 sum = _mm_setzero_ps();
    for (int m = 0; m < k; ++m) {
      const Eigen::Vector3f &e = p[s[m]], &f = p[s[row + m]], &g = p[s[2 * row + m]],
                            &h = p[s[3 * row + m]];
      const __m128 dx = _mm_sub_ps(_mm_setr_ps(e.x(), f.x(), g.x(), h.x()), x);
      const __m128 dy = _mm_sub_ps(_mm_setr_ps(e.y(), f.y(), g.y(), h.y()), y);
      const __m128 dz = _mm_sub_ps(_mm_setr_ps(e.z(), f.z(), g.z(), h.z()), z);
      const __m128 squared =
          _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
      sum = _mm_add_ps(sum, _mm_sqrt_ps(squared));
    }
    _mm_storeu_ps(total + 4 * half, sum);
  }
#else
  for (int l = 0; l < 8; ++l) {
    total[l] = 0;
    for (int m = 0; m < k; ++m) {
      total[l] += (p[slots[static_cast<size_t>(l) * row + m]] - p[centre[l]]).norm();
    }
  }
#endif
}

#if defined(__x86_64__) && defined(__GNUC__)
// ImageNeighbours and SumsOfDistances at once for the m <= 8 points at consecutive pixels
// p0 .. p0 + m - 1 of a grid, whose spirals lie inside the image, and the eight pixels from p0 in
// each spiral's rows: at each of the spiral's offsets the neighbours are consecutive pixels,
// whose labels and coordinates are plain loads. A lane takes the pixel where it is of cluster c
// and the lane has fewer than k (a lane past m starts with k), so each lane adds the distances of
// ImageNeighbours' neighbours in their order, the same float operations as SumsOfDistances
// ((x^2 + y^2) + z^2, an IEEE root), and +0 (its sum as it is) where it takes none.
__attribute__((target("avx2"))) void RunSumsAvx2(const Grid& grid, int p0, int m, int c, int k,
                                                 const std::vector<int>& steps, float* total,
                                                 int* found) {
  const float *x = grid.xyz[0].data(), *y = grid.xyz[1].data(), *z = grid.xyz[2].data();
  const __m256 cx = _mm256_loadu_ps(x + p0), cy = _mm256_loadu_ps(y + p0);
  const __m256 cz = _mm256_loadu_ps(z + p0);
  const __m256i mine = _mm256_set1_epi32(c), limit = _mm256_set1_epi32(k);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  __m256i count = _mm256_andnot_si256(_mm256_cmpgt_epi32(_mm256_set1_epi32(m), lane), limit);
  __m256 sum = _mm256_setzero_ps();
  for (size_t j = 1; j < steps.size(); ++j) {
    const int q = p0 + steps[j];
    const __m256i labels = _mm256_cvtepi8_epi32(
        _mm_loadl_epi64(reinterpret_cast<const __m128i*>(grid.label.data() + q)));
    const __m256i take =
        _mm256_and_si256(_mm256_cmpeq_epi32(labels, mine), _mm256_cmpgt_epi32(limit, count));
    const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(x + q), cx);
    const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(y + q), cy);
    const __m256 dz = _mm256_sub_ps(_mm256_loadu_ps(z + q), cz);
    const __m256 squared = _mm256_add_ps(
        _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
    sum = _mm256_add_ps(sum, _mm256_and_ps(_mm256_castsi256_ps(take), _mm256_sqrt_ps(squared)));
    count = _mm256_sub_epi32(count, take);  // take's lanes are -1
    if (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(limit, count))) == 0) break;
  }
  alignas(32) float sums[8];
  alignas(32) int counts[8];
  _mm256_store_ps(sums, sum);
  _mm256_store_si256(reinterpret_cast<__m256i*>(counts), count);
  std::copy(sums, sums + m, total);
  std::copy(counts, counts + m, found);
}
#endif

// How many of points i, i + 1, ... (at most 8) lie at consecutive pixels of one view from point
// i's, with the spirals of eight pixels from there inside the image (RunSumsAvx2's case); 0
// where point i's is not so.
int RunFrom(const Cluster& cluster, const std::vector<Grid>& grids, int i) {
  const int view = cluster.view[i], p0 = cluster.pixel[i];
  const Grid& grid = grids[view];
  const int u = p0 % grid.width, v = p0 / grid.width, r = kSpiralRadius;
  if (!(u >= r && v >= r && u + 7 + r < grid.width && v + r < grid.height)) return 0;
  const int end = std::min(i + 8, static_cast<int>(cluster.p.size()));
  int m = 1;
  while (i + m < end && cluster.view[i + m] == view && cluster.pixel[i + m] == p0 + m) ++m;
  return m;
}

// StatisticalOutlierRemoval's rule (mean distance to k neighbours beyond the cluster's mean +
// alpha sample standard deviations) with the k neighbours taken in the image. A point with no
// neighbour at all is an outlier.
//
// A point's distances are summed in float one after another, in spiral order: a chain of k
// dependent additions, which bounded the pass. So up to eight points are taken at once, side by
// side in vector registers, each lane the same additions in the same order as one point alone:
// on an AVX2 CPU those at consecutive pixels, a cluster's rows eight at a time, by RunSumsAvx2;
// the others (near the image's edges, or on other CPUs) gathered kBatch at a time by
// ImageNeighbours and SumsOfDistances. A point's missing neighbours are the point itself, whose
// distance +0 leaves its sum as it is. The statistics then in the points' order.
void RemoveOutliers(int c, const EstimatorOptions& o, Buffers& s) {
  constexpr int kBatch = 8;
  Cluster& cluster = s.clusters[c];
  const int n = static_cast<int>(cluster.p.size());
  if (n <= o.outlier_k) return;            // too few points to estimate the distribution: keep them
  const int k = o.outlier_k, row = k + 7;  // ImageNeighbours may write seven past k
  s.distance.resize(n);
  s.found.resize(n);
  s.neighbour.resize(static_cast<size_t>(row) * kBatch);
  auto steps_for = [&](int view) {
    const int W = s.grids[view].width;
    if (W != s.steps_width) SpiralSteps(s.steps_width = W, s.steps);
  };
  int pending[kBatch], batch = 0;
  auto gathered = [&] {
    int found[kBatch] = {}, centre[kBatch];
    for (int l = 0; l < kBatch; ++l) {
      // Lanes past the batch: its first point with itself as every neighbour, unused.
      const int i = centre[l] = l < batch ? pending[l] : pending[0];
      int* slots = s.neighbour.data() + static_cast<size_t>(l) * row;
      if (l < batch) {
        steps_for(cluster.view[i]);
        found[l] = ImageNeighbours(cluster, s.grids, c, i, k, s.steps, slots);
      }
      std::fill(slots + found[l], slots + k, i);
    }
    float total[kBatch];
    SumsOfDistances(cluster.p, centre, s.neighbour.data(), row, k, total);
    for (int l = 0; l < batch; ++l) {
      s.found[pending[l]] = found[l];
      s.distance[pending[l]] = total[l];
    }
    batch = 0;
  };
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  const bool runs = avx2 && s.planes;  // else every point by the gathered path
#endif
  for (int i = 0; i < n;) {
#if defined(__x86_64__) && defined(__GNUC__)
    if (const int m = runs ? RunFrom(cluster, s.grids, i) : 0; m > 0) {
      steps_for(cluster.view[i]);
      RunSumsAvx2(s.grids[cluster.view[i]], cluster.pixel[i], m, c, k, s.steps, &s.distance[i],
                  &s.found[i]);
      i += m;
      continue;
    }
#endif
    pending[batch++] = i++;
    if (batch == kBatch) gathered();
  }
  if (batch > 0) gathered();
  double sum = 0, sum_sq = 0;
  int finite = 0;
  for (int i = 0; i < n; ++i) {
    float& distance = s.distance[i];
    distance = s.found[i] > 0 ? distance / s.found[i] : std::numeric_limits<float>::infinity();
    if (s.found[i] > 0) {
      sum += distance;
      sum_sq += static_cast<double>(distance) * distance;
      ++finite;
    }
  }
  double threshold = std::numeric_limits<double>::infinity();
  if (finite > 1) {
    const double mean = sum / finite;
    const double variance = std::max(0.0, (sum_sq - sum * sum / finite) / (finite - 1));
    threshold = mean + o.outlier_alpha * std::sqrt(variance);
  }
  cluster.Compact(s.grids, [&](size_t i) { return s.distance[i] <= threshold; });
}

// Normals by PCA (smallest eigenvector) over the cluster's points in a square image window
// around each point, (2h + 1)^2 pixels with (2h + 1)^2 closest to k: 7 x 7 for PCL's K = 50,
// widened where it holds fewer points. The window's sums (count, coordinates, their products)
// come from summed-area tables over the cluster's bounding box in each view, so a point costs
// the same whatever k is. NaN where fewer than 3 points are at hand.
void EstimateNormals(int c, int k, Buffers& s, bool direct_sums = false) {
  Cluster& cluster = s.clusters[c];
  const int n = static_cast<int>(cluster.p.size());
  cluster.normal.assign(n, Eigen::Vector3f(kNaN, kNaN, kNaN));
  s.window_sums.clear();  // each point's window, solved together at the end
  s.covariance_of.clear();
  const int h = std::max(1, static_cast<int>(std::lround((std::sqrt(k) - 1) / 2)));
  const double full = (2.0 * h + 1) * (2 * h + 1);
  constexpr int kChannels = kWindowSums;  // 1, x, y, z, xx, xy, xz, yy, yz, zz
  constexpr int kMaxRadius = 6;
  for (size_t v = 0; v < s.grids.size(); ++v) {
    const Grid& grid = s.grids[v];
    int u0 = grid.width, v0 = grid.height, u1 = -1, v1 = -1, in_view = 0;
    for (int i = 0; i < n; ++i) {
      if (cluster.view[i] != static_cast<int>(v)) continue;
      ++in_view;
      const int u = cluster.pixel[i] % grid.width, w = cluster.pixel[i] / grid.width;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, w), v1 = std::max(v1, w);
    }
    if (u1 < 0) continue;
    auto add_point = [&](int pixel, double* sum) {
      AddToWindowSums(cluster.p[grid.slot[pixel]].cast<double>(), sum);
    };
    // Table row r, column q holds the sums over pixels [u0, u0 + q) x [v0, v0 + r): doubles, as
    // the sums of squares grow with the box and the covariance is their small difference. A box
    // far larger than its points (a thinned or scattered cluster) is summed window by window
    // instead, so that the table's size stays bounded by the points'.
    const int bw = u1 - u0 + 1, bh = v1 - v0 + 1, stride = (bw + 1) * kChannels;
    const bool dense = !direct_sums && static_cast<double>(bw) * bh <= 64.0 * in_view + 4096;
    if (dense) {
      // Every entry but row 0's and column 0's is written below: those alone are zeroed (the
      // whole table was a memset of a megabyte or two a frame).
      s.table.resize(static_cast<size_t>(bh + 1) * stride);
      std::fill(s.table.begin(), s.table.begin() + stride, 0.0);
      for (int r = 0; r < bh; ++r) {
        double row[kChannels] = {};
        const double* above = &s.table[static_cast<size_t>(r) * stride];
        double* out = &s.table[static_cast<size_t>(r + 1) * stride];
        std::fill(out, out + kChannels, 0.0);
        for (int q = 0; q < bw; ++q) {
          const int pixel = (v0 + r) * grid.width + u0 + q;
          if (grid.label[pixel] == c) add_point(pixel, row);
          for (int ch = 0; ch < kChannels; ++ch) {
            out[(q + 1) * kChannels + ch] = above[(q + 1) * kChannels + ch] + row[ch];
          }
        }
      }
    }
    const double* t = s.table.data();
    auto window_sums = [&](int u, int w, int r, double* sum) {
      const int qa = std::max(0, u - r), qb = std::min(bw, u + r + 1);
      const int ra = std::max(0, w - r), rb = std::min(bh, w + r + 1);
      if (!dense) {
        std::fill(sum, sum + kChannels, 0.0);
        for (int y = ra; y < rb; ++y) {
          for (int x = qa; x < qb; ++x) {
            const int pixel = (v0 + y) * grid.width + u0 + x;
            if (grid.label[pixel] == c) add_point(pixel, sum);
          }
        }
        return;
      }
      for (int ch = 0; ch < kChannels; ++ch) {
        sum[ch] = t[static_cast<size_t>(rb) * stride + qb * kChannels + ch] -
                  t[static_cast<size_t>(ra) * stride + qb * kChannels + ch] -
                  t[static_cast<size_t>(rb) * stride + qa * kChannels + ch] +
                  t[static_cast<size_t>(ra) * stride + qa * kChannels + ch];
      }
    };
    for (int i = 0; i < n; ++i) {
      if (cluster.view[i] != static_cast<int>(v)) continue;
      const int u = cluster.pixel[i] % grid.width - u0, w = cluster.pixel[i] / grid.width - v0;
      // At the cluster's edges and holes the window holds fewer points: widen it, as a nearest-
      // neighbour search reaches further, until it holds a full window's count (or reaches the
      // radius of 6 pixels the neighbour searches stop at).
      double sum[kChannels];
      window_sums(u, w, h, sum);
      for (int r = h + 1; r <= std::max(h, kMaxRadius) && sum[0] < full; ++r) {
        window_sums(u, w, r, sum);
      }
      if (sum[0] < 3) continue;
      s.window_sums.insert(s.window_sums.end(), sum, sum + kChannels);
      s.covariance_of.push_back(i);
    }
  }
  s.covariances.resize(s.covariance_of.size());
  root_kernels::Covariances(s.window_sums.data(), static_cast<int>(s.covariances.size()),
                            s.covariances.data());
  SmallestEigenvectors(s.covariances, s.eigenvectors);
  for (size_t k = 0; k < s.covariances.size(); ++k) {
    cluster.normal[s.covariance_of[k]] = s.eigenvectors[k].cast<float>();
  }
}

}  // namespace

ColourPrefilter::ColourPrefilter(const ColourThresholds& t) : min_saturation_(t.min_saturation) {
  for (int max = 255; max >= 0 && !(max < t.min_value * 255 - 1e-6); --max) least_max_ = max;
  for (int max = 0; max < 256; ++max) {
    int spread = 0;
    while (spread <= max && spread < t.min_saturation * max - 1e-6) ++spread;
    least_spread_[max] = spread;
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// The eight pixels' test in AVX2: max and min of the three bytes, max >= least_max_, and the
// spread against min_saturation max - 1e-6 in double, as the table was built (the spread is at
// most max, so spread < least_spread_[max] exactly when spread < that bound). The colours by
// scalar loads: AVX2's gather was 3.6 times slower here.
__attribute__((target("avx2"))) void PassingMasksAvx2(const std::uint32_t* rgba, int stride,
                                                      size_t groups, int least_max,
                                                      double min_saturation, std::uint8_t* masks) {
  const __m256i byte = _mm256_set1_epi32(255), bright_from = _mm256_set1_epi32(least_max - 1);
  const __m256d saturation = _mm256_set1_pd(min_saturation), margin = _mm256_set1_pd(1e-6);
  for (size_t group = 0; group < groups; ++group, rgba += 8 * static_cast<size_t>(stride)) {
    const auto at = [&](int j) { return static_cast<int>(rgba[static_cast<size_t>(j) * stride]); };
    const __m256i colour =
        _mm256_setr_epi32(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7));
    const __m256i b = _mm256_and_si256(colour, byte);
    const __m256i g = _mm256_and_si256(_mm256_srli_epi32(colour, 8), byte);
    const __m256i r = _mm256_and_si256(_mm256_srli_epi32(colour, 16), byte);
    const __m256i max = _mm256_max_epi32(r, _mm256_max_epi32(g, b));
    const __m256i spread = _mm256_sub_epi32(max, _mm256_min_epi32(r, _mm256_min_epi32(g, b)));
    const unsigned bright = static_cast<unsigned>(
        _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(max, bright_from))));
    unsigned saturated = 0;
    for (int half = 0; half < 2; ++half) {
      const __m128i max4 = half ? _mm256_extracti128_si256(max, 1) : _mm256_castsi256_si128(max);
      const __m128i spread4 =
          half ? _mm256_extracti128_si256(spread, 1) : _mm256_castsi256_si128(spread);
      const __m256d bound =
          _mm256_sub_pd(_mm256_mul_pd(saturation, _mm256_cvtepi32_pd(max4)), margin);
      saturated |= static_cast<unsigned>(_mm256_movemask_pd(
                       _mm256_cmp_pd(_mm256_cvtepi32_pd(spread4), bound, _CMP_GE_OQ)))
                   << (4 * half);
    }
    masks[group] = static_cast<std::uint8_t>(bright & saturated);
  }
}
#endif

void ColourPrefilter::PassingMasks(const std::uint32_t* rgba, int stride, size_t groups,
                                   std::uint8_t* masks) const {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return PassingMasksAvx2(rgba, stride, groups, least_max_, min_saturation_, masks);
#endif
  for (size_t group = 0; group < groups; ++group) {
    unsigned passing = 0;
    for (int j = 0; j < 8; ++j) {
      const std::uint32_t c = rgba[(8 * group + j) * static_cast<size_t>(stride)];
      passing |= static_cast<unsigned>(!Rejects(c >> 16 & 255, c >> 8 & 255, c & 255)) << j;
    }
    masks[group] = static_cast<std::uint8_t>(passing);
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// Eight points' coordinates by eight 16-byte loads and a 4 x 4 transpose in each half; the
// tests as IsReturn's (x - x is 0 exactly when x is finite) and the box widened by `margin`.
__attribute__((target("avx2"))) void BoxCandidateMasksAvx2(const float* xyz, int stride,
                                                           size_t groups, const float* m,
                                                           std::uint8_t* masks) {
  const size_t s = static_cast<size_t>(stride);
  const __m256 zero = _mm256_setzero_ps();
  __m256 c[18];  // R row by row, t, lo, hi
  for (int k = 0; k < 18; ++k) c[k] = _mm256_set1_ps(m[k]);
  for (size_t group = 0; group < groups; ++group, xyz += 8 * s) {
    __m256 q[4];  // points j and j + 4
    for (size_t j = 0; j < 4; ++j) {
      q[j] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(xyz + j * s)),
                                  _mm_loadu_ps(xyz + (j + 4) * s), 1);
    }
    const __m256 ab_lo = _mm256_unpacklo_ps(q[0], q[1]), cd_lo = _mm256_unpacklo_ps(q[2], q[3]);
    const __m256 ab_hi = _mm256_unpackhi_ps(q[0], q[1]), cd_hi = _mm256_unpackhi_ps(q[2], q[3]);
    const __m256 p[3] = {_mm256_shuffle_ps(ab_lo, cd_lo, 0x44),
                         _mm256_shuffle_ps(ab_lo, cd_lo, 0xee),
                         _mm256_shuffle_ps(ab_hi, cd_hi, 0x44)};
    __m256 keep = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
    __m256 nonzero = zero;
    for (int i = 0; i < 3; ++i) {
      keep = _mm256_and_ps(keep, _mm256_cmp_ps(_mm256_sub_ps(p[i], p[i]), zero, _CMP_EQ_OQ));
      nonzero = _mm256_or_ps(nonzero, _mm256_cmp_ps(p[i], zero, _CMP_NEQ_UQ));
    }
    keep = _mm256_and_ps(keep, nonzero);
    for (int i = 0; i < 3; ++i) {
      const __m256 v = _mm256_add_ps(
          _mm256_add_ps(
              _mm256_mul_ps(c[3 * i], p[0]),
              _mm256_add_ps(_mm256_mul_ps(c[3 * i + 1], p[1]), _mm256_mul_ps(c[3 * i + 2], p[2]))),
          c[9 + i]);
      keep = _mm256_and_ps(keep, _mm256_and_ps(_mm256_cmp_ps(v, c[12 + i], _CMP_GE_OQ),
                                               _mm256_cmp_ps(v, c[15 + i], _CMP_LE_OQ)));
    }
    masks[group] = static_cast<std::uint8_t>(_mm256_movemask_ps(keep));
  }
}
#endif

void BoxCandidateMasks(const float* xyz, int stride, size_t groups, const Eigen::Matrix3f& R,
                       const Eigen::Vector3f& t, const Eigen::Vector3f& lo,
                       const Eigen::Vector3f& hi, std::uint8_t* masks) {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  // A point the box holds after the exact transform has |p| <= |p_B| + |t| (R a rotation), so
  // the transform's rounding is a few float ulps of the box's and the translation's scale.
  const float scale =
      1 + std::max({lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff(), t.cwiseAbs().maxCoeff()});
  const float margin = 1e-5f * scale;
  if (avx2 && std::isfinite(margin)) {
    float m[18];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) m[3 * i + j] = R(i, j);
      m[9 + i] = t[i];
      m[12 + i] = lo[i] - margin;
      m[15 + i] = hi[i] + margin;
    }
    return BoxCandidateMasksAvx2(xyz, stride, groups, m, masks);
  }
#else
  (void)xyz, (void)stride, (void)R, (void)t, (void)lo, (void)hi;
#endif
  std::fill(masks, masks + groups, std::uint8_t{0xff});
}

struct Stages::Scratch : Buffers {};
Stages::Stages() : s_(std::make_unique<Scratch>()) {}
Stages::~Stages() = default;
void Stages::Segment(const Observation& observation, const EstimatorOptions& o, const Crop* crop) {
  fast::Segment(observation, o, *s_, crop);
}
void Stages::RemoveOutliers(int cluster, const EstimatorOptions& o) {
  fast::RemoveOutliers(cluster, o, *s_);
}
void Stages::EstimateNormals(int cluster, int k, bool direct_sums) {
  fast::EstimateNormals(cluster, k, *s_, direct_sums);
}
int Stages::num_points(int cluster) const {
  return static_cast<int>(s_->clusters.at(cluster).p.size());
}
const std::vector<Eigen::Vector3f>& Stages::points(int cluster) const {
  return s_->clusters.at(cluster).p;
}
const std::vector<Eigen::Vector3f>& Stages::normals(int cluster) const {
  return s_->clusters.at(cluster).normal;
}
const std::vector<int>& Stages::views(int cluster) const { return s_->clusters.at(cluster).view; }
const std::vector<int>& Stages::pixels(int cluster) const { return s_->clusters.at(cluster).pixel; }

int NormalNeighbours(const std::vector<Eigen::Vector3f>& points, int cluster,
                     const EstimatorOptions& o) {
  const int k = o.adaptive_normals
                    ? AdaptiveNeighbourCount(points, o.expected_radius_m[cluster], o.patch_fraction,
                                             o.adaptive_k_min, o.adaptive_k_max)
                    : o.normal_k;
  return std::min<int>(k, static_cast<int>(points.size()) - 1);
}

std::array<Eigen::Vector3d, 3> Measure(const Observation& observation, const EstimatorOptions& o,
                                       JointEstimate& out, const Crop* crop) {
  thread_local Stages stages;
  auto t = Clock::now();
  // Merge, crop and segmentation in one pass: all in segment_ms.
  stages.Segment(observation, o, crop);
  out.times.segment_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    out.cluster_points[kPaintedLinks[c]] = stages.num_points(c);
    if (o.outlier_removal) stages.RemoveOutliers(c, o);
    out.filtered_points[kPaintedLinks[c]] = stages.num_points(c);
  }
  out.times.filter_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    if (ShouldFit(out, kPaintedLinks[c], o)) {
      stages.EstimateNormals(c, NormalNeighbours(stages.points(c), c, o));
    }
  }
  out.times.normals_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    if (ShouldFit(out, kPaintedLinks[c], o)) {
      out.cylinders[kPaintedLinks[c]] = FitCylinder(stages.points(c), stages.normals(c), o, 1 + c);
      if (o.wall_fit) {
        out.cylinders[kPaintedLinks[c]] =
            FitToWall(stages.points(c), out.cylinders[kPaintedLinks[c]]);
      }
    }
  }
  out.times.fit_ms = MsSince(t);
  std::array<Eigen::Vector3d, 3> centre;
  for (int c = 0; c < 3; ++c) centre[c] = Centroid(stages.points(c));
  return centre;
}

bool Organized(const Observation& observation) {
  for (const View& view : observation.views) {
    if (view.cloud && view.cloud->height <= 1) return false;
  }
  return true;
}

}  // namespace cylpose::estimator::fast
