#pragma once
// What a posture estimator returns for one frame: joint angles q1-q6 (UR controller angles in
// degrees; the paper's methods estimate q1-q3 only), how each was obtained, and enough of the
// intermediate results to see why. An estimator that cannot determine a joint says so
// (kUnmeasurable, q NaN); it never returns a silent guess.

#include <array>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/paper_link.h"

namespace cylpose {

enum class JointStatus { kMeasured, kCompensated, kUnmeasurable };

// "measured", "compensated", "unmeasurable" (the CSV contract's spelling).
const char* ToString(JointStatus status);
// The inverse of ToString; false (status untouched) for any other text.
bool ParseJointStatus(const std::string& text, JointStatus* status);

struct CylinderFit {
  bool valid{false};
  // The axis from the inliers' lowest to their highest projection: point_B + t axis_B for t in
  // [0, length_m] spans the fitted part of the link.
  Eigen::Vector3d point_B{Eigen::Vector3d::Zero()};
  Eigen::Vector3d axis_B{Eigen::Vector3d::Zero()};  // unit, oriented as the method decided
  double length_m{0.0};
  double radius_m{0.0};
  int inliers{0};
};

// One camera's pose correction as a fit with camera refinement found it, about the camera's
// centre: the rotation vector (rad) and the centre's shift (m) in B, and their covariance
// (the prior the fit was given included).
struct CameraCorrection {
  Eigen::Matrix<double, 6, 1> xi{Eigen::Matrix<double, 6, 1>::Zero()};
  Eigen::Matrix<double, 6, 6> covariance{Eigen::Matrix<double, 6, 6>::Zero()};
};

struct StageTimes {
  double merge_ms{0}, crop_ms{0}, segment_ms{0}, filter_ms{0}, normals_ms{0}, fit_ms{0},
      angles_ms{0}, total_ms{0};
  double model_ms{0};  // model_fit: its own points, wrist search and fit, after its start
};

// q1..q6; the paper's methods estimate the first three.
constexpr int kMaxJoints = 6;
constexpr int kPaperJoints = 3;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Joint angles in degrees, q1..q6; NaN where there is no value.
using JointDeg = std::array<double, kMaxJoints>;
constexpr JointDeg kNoJointDeg{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};

struct JointEstimate {
  // Joints q1..q<num_joints> are the method's; the rest stay unmeasurable and are not scored.
  int num_joints{kPaperJoints};
  JointDeg q_deg{kNoJointDeg};  // NaN exactly when unmeasurable
  std::array<JointStatus, kMaxJoints> status{
      JointStatus::kUnmeasurable, JointStatus::kUnmeasurable, JointStatus::kUnmeasurable,
      JointStatus::kUnmeasurable, JointStatus::kUnmeasurable, JointStatus::kUnmeasurable};
  // One standard deviation of each measured joint's estimate, where the method gives one
  // (model_fit: from the fit's covariance); NaN otherwise.
  JointDeg sigma_deg{kNoJointDeg};
  // The painted links' clusters (kPaintedLinks): points before and after outlier removal, and
  // the cylinders fitted to them.
  PerPaperLink<int> cluster_points{};
  PerPaperLink<int> filtered_points{};
  PerPaperLink<CylinderFit> cylinders{};
  StageTimes times;
  std::string note;  // why a joint is unmeasurable, for a person reading the CSV
  // With camera refinement (model_fit): the largest camera correction this frame's fit found
  // (rotation about the camera's centre, the centre's shift) and the corrections' Wald
  // statistic; 0, 0 and the statistic when it judged the rig the nominal one; NaN without.
  double camera_rotation_deg{kNaN};
  double camera_translation_mm{kNaN};
  double camera_chi2{kNaN};
  // Per view, the corrections the refined fit found, whether or not the Wald test kept them
  // (a rig tracker fuses them over frames); empty without refinement or when the fit was
  // rejected.
  std::vector<CameraCorrection> camera_corrections;
};

}  // namespace cylpose
