#pragma once
// Joint angles of the UR5's joints 1-3 from the oriented axes of paper links 2, 3, 5 in B
// (formulas in estimator/estimator.h). Radians.

#include <Eigen/Core>

namespace cylpose::estimator {

// z1: link 2's axis pointing away from the base's z axis; d3: shoulder -> elbow;
// d5: elbow -> wrist 1. None needs to be unit length; z1 is projected onto the horizontal plane.
double Q1FromAxes(const Eigen::Vector3d& z1);
double Q2FromAxes(const Eigen::Vector3d& z1, const Eigen::Vector3d& d3);
double Q3FromAxes(const Eigen::Vector3d& z1, const Eigen::Vector3d& d3, const Eigen::Vector3d& d5);

}  // namespace cylpose::estimator
