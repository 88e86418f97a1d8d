#pragma once
// The fast implementation's cylinder fit: PCL's cylinder model (two points and their normals,
// the same weighted inlier test as SACSegmentationFromNormals) found by RANSAC with adaptive
// termination and hypotheses scored on a subsample, then refined by Levenberg-Marquardt on the
// point-to-surface distance over all inliers (wall_fit.h's Refine, the slope held at 0). PCL's fit
// (estimator/internal/pcl_stages.h) is its oracle in the tests. Internal to estimator/.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/joint_estimate.h"
#include "estimator/estimator.h"
#include "estimator/internal/wall_fit.h"

namespace cylpose::estimator::fast {

// RANSAC + Gauss-Newton cylinder on points with normals (exposed for the tests and benchmarks);
// invalid when no model is found. Deterministic: the samples come from `seed`.
CylinderFit FitCylinder(const std::vector<Eigen::Vector3f>& points,
                        const std::vector<Eigen::Vector3f>& normals, const EstimatorOptions& o,
                        std::uint64_t seed);

// PCL's weighted inlier test of point p with normal n against a cylinder (a Cone of slope 0):
// w * (the angle between n and the radial direction, folded to [0, pi/2]) + (1 - w) * |distance
// to the axis - radius| below the threshold.
bool IsInlier(const Cone& m, const Eigen::Vector3f& p, const Eigen::Vector3f& n, double w,
              double threshold);

// IsInlier of points[indices[k]] for k < n, four at a time, the same answers: how many are
// inliers, and their indices appended to `inliers` when given (in order).
int Inliers(const Cone& m, const std::vector<Eigen::Vector3f>& points,
            const std::vector<Eigen::Vector3f>& normals, const std::vector<int>& indices, double w,
            double threshold, std::vector<int>* inliers);

}  // namespace cylpose::estimator::fast
