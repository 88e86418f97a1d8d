#pragma once
// The robot's dimensions the paper's methods take from its description
// (EstimatorOptions::ForRobot): a painted mesh part's radius, and the arm's geometry
// (EstimatorOptions::ArmGeometry) with the kinematic check that holds a fitted axis to it.
// Internal to estimator/.

#include <array>
#include <vector>

#include <Eigen/Geometry>

#include "core/joint_estimate.h"
#include "estimator/estimator.h"

namespace cylpose::estimator::internal {

using Triangles = std::vector<std::array<Eigen::Vector3d, 3>>;
using ArmGeometry = EstimatorOptions::ArmGeometry;

// A painted mesh part's radius: the area-weighted median distance of its triangles' centroids
// from its principal axis, the largest eigenvector of the surface's second moment. 0 for no area.
double RadiusAboutPrincipalAxis(const Triangles& triangles);

// The arm's geometry from the model at q = 0 (link poses X_BL, joint axes and a point on each);
// `known` false when the arm is not of the shape it assumes (EstimatorOptions::ArmGeometry).
ArmGeometry ArmGeometryOf(const robots::KinematicModel& model,
                          const std::vector<Eigen::Isometry3d>& X_BL,
                          const std::vector<Eigen::Vector3d>& axis,
                          const std::vector<Eigen::Vector3d>& origin);

// The kinematic check: whether a fit's axis passes `offset` from p (to tolerance_m) and its
// fitted part lies within `range` along it from the foot of p (to slack_m).
bool FitsTheArm(const CylinderFit& fit, const Eigen::Vector3d& p, double offset,
                const double range[2], double tolerance_m, double slack_m);

// The elbow (joint 3's point of ArmGeometry) placed from link 3's fitted axis (shoulder ->
// elbow) and z1.
Eigen::Vector3d PlaceElbow(const ArmGeometry& arm, const CylinderFit& link3,
                           const Eigen::Vector3d& z1);

}  // namespace cylpose::estimator::internal
