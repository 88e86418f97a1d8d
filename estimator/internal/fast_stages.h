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

 private:
  int least_max_{256};                   // the least max not below min_value 255 - 1e-6
  std::array<int, 256> least_spread_{};  // per max: the least spread not below its bound
};

}  // namespace fast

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

  // Merge, crop and colour segmentation in one pass over every view's pixels.
  void Segment(const Observation& observation, const EstimatorOptions& o);
  // StatisticalOutlierRemoval's rule with neighbours in the image.
  void RemoveOutliers(int cluster, const EstimatorOptions& o);
  // PCA normals over an image window of about k points. The windows' sums come from a
  // summed-area table unless the cluster is sparse in its image box, or `direct_sums` (the
  // tests' reference for the table).
  void EstimateNormals(int cluster, int k, bool direct_sums = false);
  int num_points(int cluster) const;
  const std::vector<Eigen::Vector3f>& points(int cluster) const;
  const std::vector<Eigen::Vector3f>& normals(int cluster) const;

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
                                       JointEstimate& out);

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

}  // namespace fast
}  // namespace cylpose::estimator
