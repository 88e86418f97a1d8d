#pragma once
// The estimator's stages as PCL's stock classes run them on the merged cloud
// (Implementation::kPclReference, as the paper did), separate functions on PCL clouds; the
// oracle of the fast stages in the tests. Internal to estimator/; keep it out of headers that
// many files include (it pulls in PCL).

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <Eigen/Eigenvalues>

#include "core/joint_estimate.h"
#include "core/observation.h"
#include "estimator/estimator.h"

namespace cylpose::estimator {

using Cloud = pcl::PointCloud<pcl::PointXYZRGB>;
using Normals = pcl::PointCloud<pcl::Normal>;

// Whether a cloud point is a return: finite, and not the zeros real drivers mark "no return" by.
inline bool IsReturn(const pcl::PointXYZRGB& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
         !(p.x == 0 && p.y == 0 && p.z == 0);
}

// Whether v lies in the axis-aligned box [lo, hi], faces included.
inline bool InBox(const Eigen::Vector3f& v, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  return (v.array() >= lo.array()).all() && (v.array() <= hi.array()).all();
}

// Every view's points that are returns (IsReturn), transformed into B by the view's X_BC.
Cloud::Ptr MergeViews(const Observation& observation);

// Points inside the axis-aligned box [min, max] (pass-through crop).
Cloud::Ptr CropToBox(const Cloud& cloud, const Eigen::Vector3d& min_m,
                     const Eigen::Vector3d& max_m);

enum class Paint { kNone = -1, kBlue = 0, kRed = 1, kGreen = 2 };  // clusters of links 2, 3, 5
Paint ClassifyColour(std::uint8_t r, std::uint8_t g, std::uint8_t b, const ColourThresholds& t);
// Clusters of paper links 2, 3, 5 (index 0, 1, 2).
std::array<Cloud::Ptr, 3> SegmentByColour(const Cloud& cloud, const ColourThresholds& thresholds);

// PCL's StatisticalOutlierRemoval: mean distance to k neighbours beyond mean + alpha * std.
Cloud::Ptr RemoveStatisticalOutliers(const Cloud& cloud, int k, double alpha);

// Normals from the k nearest neighbours (PCL's NormalEstimation on a kd-tree).
Normals::Ptr EstimateNormals(const Cloud& cloud, int k);

// A point's position, for the helpers below that take PCL clouds and plain point lists alike.
inline Eigen::Vector3d Position(const pcl::PointXYZRGB& p) {
  return p.getVector3fMap().cast<double>();
}
inline Eigen::Vector3d Position(const Eigen::Vector3f& p) { return p.cast<double>(); }

// The mean position; zero for no points.
template <typename Points>
Eigen::Vector3d Centroid(const Points& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& p : points) sum += Position(p);
  return points.empty() ? sum : sum / static_cast<double>(points.size());
}

// The neighbourhood size for a cluster of a cylinder of radius r: the cluster's density over
// its visible surface (about pi r L for visible length L along its principal axis) times the
// area of a patch of radius patch_fraction * r, clamped to [k_min, k_max].
template <typename Points>
int AdaptiveNeighbourCount(const Points& points, double radius_m, double patch_fraction, int k_min,
                           int k_max) {
  if (points.size() < 3) return k_min;
  const Eigen::Vector3d c = Centroid(points);
  // The lower triangle alone, which is all the solver reads (d d' is symmetric).
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d d = Position(p) - c;
    for (int r = 0; r < 3; ++r) {
      for (int q = 0; q <= r; ++q) scatter(r, q) += d[r] * d[q];
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  const Eigen::Vector3d principal = eig.eigenvectors().col(2);
  double lo = 1e30, hi = -1e30;
  for (const auto& p : points) {
    const double s = (Position(p) - c).dot(principal);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  const double length = std::max(hi - lo, radius_m);  // a short stub: at least one radius
  const double pi = 3.14159265358979323846;
  const double density = static_cast<double>(points.size()) / (pi * radius_m * length);
  const double patch = pi * patch_fraction * patch_fraction * radius_m * radius_m;
  return std::clamp(static_cast<int>(std::lround(density * patch)), k_min, k_max);
}

// proposed's reach gate (EstimatorOptions::reach_gate): whether a point of colour cluster c may
// be its link's, within the link's reach of the shoulder (plus the margin). Every point passes
// when the gate is off or the arm's geometry unknown.
class ReachGate {
 public:
  explicit ReachGate(const EstimatorOptions& o) : on_(o.reach_gate && o.arm.known) {
    shoulder_ = o.arm.shoulder_m.cast<float>();
    for (int c = 0; c < 3; ++c) {
      const double r = o.arm.reach_m[c] + o.reach_margin_m;
      reach_sq_[c] = static_cast<float>(r * r);
    }
  }
  bool Within(int c, const Eigen::Vector3f& p_B) const {
    return !on_ || (p_B - shoulder_).squaredNorm() <= reach_sq_[c];
  }

 private:
  bool on_;
  Eigen::Vector3f shoulder_;
  float reach_sq_[3];
};

// Keeping every stride-th point of n leaves at most `max` (EstimatorOptions::max_cluster_points).
inline size_t ThinningStride(size_t n, int max) {
  const auto m = static_cast<size_t>(max);
  return n <= m ? 1 : (n + m - 1) / m;
}

// RANSAC cylinder through PCL's SACSegmentationFromNormals; invalid when no model is found.
CylinderFit FitCylinder(const Cloud& cloud, const Normals& normals,
                        const EstimatorOptions& options);

}  // namespace cylpose::estimator
