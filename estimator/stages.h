#pragma once
// The estimator's stages as separate functions, on PCL clouds. Included by estimator.cpp and
// the tests; keep it out of headers that many files include (it pulls in PCL).

#include <array>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/joint_estimate.h"
#include "core/observation.h"
#include "estimator/estimator.h"

namespace cylpose::estimator {

using Cloud = pcl::PointCloud<pcl::PointXYZRGB>;
using Normals = pcl::PointCloud<pcl::Normal>;

// Every view's finite, non-zero points, transformed into B by the view's X_BC.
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

// The neighbourhood size for a cluster of a cylinder of radius r: the cluster's density over
// its visible surface (about pi r L for visible length L along its principal axis) times the
// area of a patch of radius patch_fraction * r, clamped to [k_min, k_max].
int AdaptiveNeighbourCount(const Cloud& cloud, double radius_m, double patch_fraction, int k_min,
                           int k_max);

// RANSAC cylinder through PCL's SACSegmentationFromNormals; invalid when no model is found.
CylinderFit FitCylinder(const Cloud& cloud, const Normals& normals,
                        const EstimatorOptions& options);

Eigen::Vector3d Centroid(const Cloud& cloud);

}  // namespace cylpose::estimator
