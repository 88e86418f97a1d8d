#pragma once
// The fast implementation of the estimator's stages (Implementation::kFast), and what it shares
// with the PCL reference in estimator.cpp. Internal to estimator/.
//
// Instead of kd-tree searches on the merged cloud it works on each organized view: a point's
// neighbours are the same cluster's points nearest to it in the image (a spiral of pixel
// offsets), which is what a k-nearest search on one view's surface finds, at a fraction of the
// cost. Segmentation, merging and cropping are one pass over the pixels; the cylinder comes from
// estimator/internal/cylinder_ransac.h.

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "core/joint_estimate.h"
#include "core/observation.h"
#include "estimator/estimator.h"
#include "estimator/internal/cylinder_ransac.h"

namespace cylpose::estimator {

namespace fast {

// A cheap integer test before ClassifyColour that rejects exactly the dark and the unsaturated
// pixels it would reject: max(r, g, b) < min_value 255 - 1e-6, or max - min < min_saturation max
// - 1e-6 (a margin of 1e-6 keeps the two on the same side of a threshold). Its two thresholds are
// the integers those double comparisons stand for, found once, so that a pixel costs integer
// comparisons only.
class ColourPrefilter {
 public:
  explicit ColourPrefilter(const ColourThresholds& t);
  bool Rejects(std::uint8_t r, std::uint8_t g, std::uint8_t b) const {
    const int max = std::max({r, g, b}), min = std::min({r, g, b});
    return max < least_max_ || max - min < least_spread_[max];
  }
  // Of 8 x groups pixels whose packed colours (PCL's rgba: b in the low byte, then g, r) are
  // rgba[0], rgba[stride], ...: bit j of masks[g] set where pixel 8 g + j is not rejected. On an
  // AVX2 CPU eight at once, the spread's bound as the double comparison it stands for.
  void PassingMasks(const std::uint32_t* rgba, int stride, size_t groups,
                    std::uint8_t* masks) const;

 private:
  int least_max_{256};                   // the least max not below min_value 255 - 1e-6
  std::array<int, 256> least_spread_{};  // per max: the least spread not below its bound
  double min_saturation_{0};
};

// visit(i), in order, for each of n points whose bit is set: masks_of(first, groups, masks)
// sets bit j of masks[g] for point 8 (first + g) + j, 64 groups (512 points, which stay in L1
// for the second look) at a time; the last n % 8 points are visited all. Segment's colour
// prefilter and Collect's box candidates go through it.
template <typename MasksOf, typename Visit>
void VisitMasked(size_t n, MasksOf masks_of, Visit visit) {
  constexpr size_t kGroups = 64;
  std::uint8_t masks[kGroups];
  const size_t num_groups = n / 8;
  for (size_t first = 0; first < num_groups; first += kGroups) {
    const size_t groups = std::min(kGroups, num_groups - first);
    masks_of(first, groups, masks);
    for (size_t g = 0; g < groups; ++g) {
      for (unsigned m = masks[g]; m != 0; m &= m - 1) {
        visit(8 * (first + g) + static_cast<size_t>(__builtin_ctz(m)));
      }
    }
  }
  for (size_t i = 8 * num_groups; i < n; ++i) visit(i);
}

// Of 8 x groups points whose x, y, z are the first three of `stride` floats a point (PCL's
// layouts): bit j of masks[g] set where point 8 g + j may be a return (IsReturn) that the
// transform p -> R p + t moves into the box [lo, hi]. A superset of those points: the box is
// widened by a margin that covers the transform's rounding in any order of its sums (1e-5 of the
// coordinates' scale, against float's few 1e-7), so a caller that tests the set bits exactly
// finds every point it would have found testing them all. On an AVX2 CPU eight points at once;
// elsewhere every bit is set.
void BoxCandidateMasks(const float* xyz, int stride, size_t groups, const Eigen::Matrix3f& R,
                       const Eigen::Vector3f& t, const Eigen::Vector3f& lo,
                       const Eigen::Vector3f& hi, std::uint8_t* masks);

// A frame's painted returns in the crop box, each view's in pixel order with its point in B
// (the view's X_BC in float, as Segment transforms it) and its paint (ClassifyColour's Paint
// under `colour`): what model_fit's Collect finds anyway, handed to Segment so that the frame's
// clouds are read and classified once, not twice. For the box and colours it was made with.
struct Crop {
  struct Return {
    int pixel{0};
    Eigen::Vector3f p_B{Eigen::Vector3f::Zero()};
    std::int8_t paint{-1};
  };
  // At most this many returns in all (2.5 MB; a paper-rig frame has about 7,000 painted ones in
  // the box of its 434,176 pixels): a cloud with more leaves the crop incomplete, and Segment
  // reads the clouds.
  static constexpr size_t kMaxReturns = size_t{1} << 17;
  Eigen::Vector3f lo{Eigen::Vector3f::Zero()}, hi{Eigen::Vector3f::Zero()};
  ColourThresholds colour;
  std::vector<std::vector<Return>> views;
  bool complete{false};
  // Whether it is the whole crop of `o`'s box and colours, with a list for each of `num_views`
  // views.
  bool Of(const EstimatorOptions& o, size_t num_views) const {
    return complete && lo == o.crop_min_m.cast<float>() && hi == o.crop_max_m.cast<float>() &&
           colour == o.colour && views.size() == num_views;
  }
};

}  // namespace fast

// Estimate, with the frame's crop already found (model_fit's): the fast implementation segments
// from it when it is the options' crop (fast::Crop::Of); anything else as Estimate. The same
// estimate either way.
JointEstimate EstimateFromCrop(const Observation& observation, const EstimatorOptions& options,
                               const fast::Crop* crop);

// Stage timing for StageTimes: milliseconds since `start`.
using Clock = std::chrono::steady_clock;
inline double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// A painted link's cluster is fitted when it keeps at least min_cluster_points after filtering.
inline bool ShouldFit(const JointEstimate& e, PaperLink link, const EstimatorOptions& o) {
  return e.filtered_points[link] >= o.min_cluster_points;
}

namespace fast {

// The stages one at a time on one frame's data, for the stage benchmarks; Measure runs them in
// order: Segment, then per cluster RemoveOutliers, EstimateNormals and FitCylinder. Buffers are
// kept across frames.
class Stages {
 public:
  Stages();
  ~Stages();
  Stages(const Stages&) = delete;
  Stages& operator=(const Stages&) = delete;

  // Merge, crop and colour segmentation in one pass over every view's pixels (over the crop's
  // returns alone, with one that is the options' crop).
  void Segment(const Observation& observation, const EstimatorOptions& o,
               const Crop* crop = nullptr);
  // StatisticalOutlierRemoval's rule with neighbours in the image.
  void RemoveOutliers(int cluster, const EstimatorOptions& o);
  // PCA normals over an image window of about k points. The windows' sums come from a
  // summed-area table unless the cluster is sparse in its image box, or `direct_sums` (the
  // tests' reference for the table).
  void EstimateNormals(int cluster, int k, bool direct_sums = false);
  int num_points(int cluster) const;
  const std::vector<Eigen::Vector3f>& points(int cluster) const;
  const std::vector<Eigen::Vector3f>& normals(int cluster) const;
  // Where each point came from: its view and its pixel there (v * width + u).
  const std::vector<int>& views(int cluster) const;
  const std::vector<int>& pixels(int cluster) const;

 private:
  struct Scratch;
  std::unique_ptr<Scratch> s_;
};

// The normal neighbourhood's size for a cluster of `points`: the method's fixed k or its adaptive
// one, at most the cluster's other points.
int NormalNeighbours(const std::vector<Eigen::Vector3f>& points, int cluster,
                     const EstimatorOptions& o);

// Fills `out` up to the cylinder fits (cluster and filtered counts, cylinders, stage times) and
// returns the filtered clusters' centres, as the reference does. Merge, crop and segmentation
// are one pass, timed as segment_ms (merge_ms and crop_ms stay 0).
std::array<Eigen::Vector3d, 3> Measure(const Observation& observation, const EstimatorOptions& o,
                                       JointEstimate& out, const Crop* crop = nullptr);

// Whether every view's cloud is organized (width x height, height > 1): image-space
// neighbourhoods need it. Unorganized clouds go to the reference implementation.
bool Organized(const Observation& observation);

// The unit eigenvector of a symmetric positive semi-definite 3 x 3 matrix's smallest eigenvalue
// (the normal of a neighbourhood's covariance): the eigenvalue by Newton's method on the
// characteristic polynomial, the vector from cross products, no trigonometry; Eigen's solver
// where the two smallest eigenvalues nearly coincide.
Eigen::Vector3d SmallestEigenvector(const Eigen::Matrix3d& covariance);

// SmallestEigenvector of each matrix, the same vectors, the eigenvalues' Newton iterations of
// four matrices at a time.
void SmallestEigenvectors(const std::vector<Eigen::Matrix3d>& covariances,
                          std::vector<Eigen::Vector3d>& out);

// The sums of a normal's window, in this order: 1, x, y, z, xx, xy, xz, yy, yz, zz.
constexpr int kWindowSums = 10;

// p's terms added to a window's sums.
inline void AddToWindowSums(const Eigen::Vector3d& p, double* sum) {
  const double values[kWindowSums] = {1,
                                      p.x(),
                                      p.y(),
                                      p.z(),
                                      p.x() * p.x(),
                                      p.x() * p.y(),
                                      p.x() * p.z(),
                                      p.y() * p.y(),
                                      p.y() * p.z(),
                                      p.z() * p.z()};
  for (int ch = 0; ch < kWindowSums; ++ch) sum[ch] += values[ch];
}

namespace root_kernels {
// out[i] = second / m - mean mean' for window i's sums (kWindowSums doubles from
// sums + i kWindowSums; m, the count, positive), with mean = (x, y, z) / m: the Eigen expression's
// bits, four windows at a time.
void Covariances(const double* sums, int n, Eigen::Matrix3d* out);
}  // namespace root_kernels

}  // namespace fast
}  // namespace cylpose::estimator
