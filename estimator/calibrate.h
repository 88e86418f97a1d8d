#pragma once
// The robot as a calibration target: each camera's pose X_BC from frames whose joint angles are
// known (the truth of a rendered dataset, or a controller's joint readings).
//
// Per camera, over all its frames at once: each return in the crop box (in B by the current
// X_BC) is paired with the nearest surface of its paint on the robot posed at the frame's
// joints, static visuals (pedestal, base) included, if within the gate; Gauss-Newton on the
// camera's 6-DoF correction (a rotation about its own centre and a translation, the
// perturbation a touched tripod or a checkerboard registration leaves) minimises the Huber cost
// of the signed point-to-surface distances in depth-noise sigmas, re-pairing every iteration
// (point-to-plane ICP against the model's exact surfaces: distance fields for meshes, closed
// forms for primitives). The gates shrink from a start error of several centimetres to the
// noise. What lies beyond the gate (the floor, an operator, clutter) is left out; what lies
// within it and is not the robot is down-weighted by the Huber cost.
//
// The pose's uncertainty is s^2 (J^T W J)^-1 over the last gate's pairing. A camera whose points
// do not fix its pose (too few on the robot, or all on one surface that slides along itself) is
// an InputError naming the camera.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/observation.h"

namespace cylpose::robots {
class KinematicModel;
}

namespace cylpose::estimator {

struct CalibrationOptions {
  // Pairing gates, each a few Gauss-Newton iterations: the first covers a start 2 deg / 20 mm
  // off at 2 m (7 cm of displacement at most of a link), the last is a few noise sigmas.
  std::vector<double> gates_m{0.12, 0.06, 0.03, 0.015};
  int iterations_per_gate{8};
  // Points taken per camera over all frames, evenly per frame: the pose has 6 unknowns, and a
  // few thousand points per frame average the noise far below the goal.
  int max_points{60000};
  double huber_sigmas{2.0};
  // Fewer paired points at the last gate than this: the camera does not see the robot.
  int min_points{300};
  // A pose sigma beyond these (1 sigma; rotation in degrees, translation in mm): the fit is
  // singular, the points do not determine the pose.
  double max_sigma_deg{0.2};
  double max_sigma_mm{3.0};
  void Validate(const std::string& source) const;
};

struct CameraCalibration {
  std::string camera;
  Eigen::Isometry3d X_BC{Eigen::Isometry3d::Identity()};
  Eigen::Isometry3d X_BC_start{Eigen::Isometry3d::Identity()};  // what the dataset said
  int frames{0};
  int points{0};              // paired at the last gate
  double residual_rms_mm{0};  // their signed distances' RMS (inside the Huber threshold)
  // One sigma of the correction: rotation about the camera's centre, about B's x, y, z
  // (degrees), and of its centre along B's x, y, z (mm).
  Eigen::Vector3d sigma_rotation_deg{Eigen::Vector3d::Zero()};
  Eigen::Vector3d sigma_translation_mm{Eigen::Vector3d::Zero()};
  double Rotation_deg() const;    // X_BC against X_BC_start: the angle of the correction
  double Translation_mm() const;  // and its centre's displacement
};

// Calibrates every camera of `frames` (the views of one rig, with the nominal X_BC as the
// start), frame k posed at q_rad[k] (all of the model's joints). InputError (source: the
// camera's name) when a camera sees no robot or its pose is not determined.
std::vector<CameraCalibration> CalibrateCameras(const robots::KinematicModel& model,
                                                const std::vector<Observation>& frames,
                                                const std::vector<Eigen::VectorXd>& q_rad,
                                                const CalibrationOptions& options = {});

}  // namespace cylpose::estimator
