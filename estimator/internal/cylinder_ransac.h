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

namespace cylpose::estimator::fast {

// RANSAC + Gauss-Newton cylinder on points with normals (exposed for the tests and benchmarks);
// invalid when no model is found. Deterministic: the samples come from `seed`.
CylinderFit FitCylinder(const std::vector<Eigen::Vector3f>& points,
                        const std::vector<Eigen::Vector3f>& normals, const EstimatorOptions& o,
                        std::uint64_t seed);

}  // namespace cylpose::estimator::fast
