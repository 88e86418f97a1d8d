#pragma once
// A static rig's calibration carried from frame to frame (issue 18): a Kalman filter per camera
// on its 6-DoF correction about the rig's stated pose, fed by model_fit's per-frame camera
// refinement. Before a frame, Prepare() gives each view the tracked pose and its covariance
// (View::X_BC_covariance), so that the frame's fit starts from what the earlier frames found,
// with a prior as tight as they made it; after it, Update() fuses the frame's own evidence
// (the fit's information about the correction less the prior it was given) into the state.
// Causal and sequential: frame k uses frames 0..k-1 only, so `cylpose estimate` over a
// recording gives the same bytes as a live run would.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/joint_estimate.h"
#include "core/observation.h"

namespace cylpose::estimator {

struct RigTrackerOptions {
  // The stated calibration uncertainty (one sigma per camera of the rotation about its centre
  // and of the centre's position per axis): the state's covariance at the start and after a
  // reset.
  double rotation_deg{1.0};
  double translation_mm{10.0};
  // The random walk the rig is allowed between frames (process noise, one sigma per frame). A
  // tripod nobody touches does not move; this only keeps the filter from freezing: after
  // 10,000 frames it allows 0.1 deg / 1 mm.
  double drift_deg_per_frame{0.001};
  double drift_mm_per_frame{0.01};
  // Each frame's information about the corrections is divided by this before it is fused: the
  // fits' covariances are smaller than the frame-to-frame scatter of their corrections (model
  // and pairing errors that the noise model leaves out, correlated within a frame).
  double information_divisor{4.0};
  // After this many frames in a row without a correction (a rejected fit, e.g. a rig that moved
  // beyond the tracked uncertainty), the covariance goes back to the stated one.
  int reset_after{3};
  void Validate(const std::string& source) const;
};

// How large a correction (X_BC = correction * stated) is: its rotation and how far it moves
// the camera's centre.
struct CorrectionSize {
  double rotation_deg{0};
  double shift_mm{0};
};
CorrectionSize SizeOf(const Eigen::Isometry3d& correction, const Eigen::Isometry3d& stated_X_BC);

class RigTracker {
 public:
  // One camera per view of the observations to come, at its stated pose.
  RigTracker(const std::vector<Eigen::Isometry3d>& stated_X_BC, RigTrackerOptions options);

  // The views' X_BC and X_BC_covariance from the tracked state (one time step predicted).
  // Throws std::invalid_argument when the observation has another number of views.
  void Prepare(Observation* observation);
  // The frame's estimate fused (its camera_corrections, relative to the poses Prepare gave);
  // its camera_rotation_deg / camera_translation_mm become the total correction of the rig the
  // frame was measured through (tracked, then the frame's own if the fit kept it) relative to
  // the stated rig.
  void Update(JointEstimate* estimate);

  // Per camera, the tracked correction relative to the stated pose, and its size.
  const std::vector<Eigen::Isometry3d>& corrections() const { return correction_; }
  CorrectionSize TrackedSize(size_t camera) const {
    return SizeOf(correction_.at(camera), stated_.at(camera));
  }
  // Per camera, the tracked covariance (rotation vector rad, centre shift m).
  const std::vector<Eigen::Matrix<double, 6, 6>>& covariances() const { return covariance_; }
  int resets() const { return resets_; }

 private:
  RigTrackerOptions options_;
  std::vector<Eigen::Isometry3d> stated_;
  std::vector<Eigen::Isometry3d> correction_;  // X_BC = correction * stated
  std::vector<Eigen::Matrix<double, 6, 6>> covariance_;
  Eigen::Matrix<double, 6, 6> initial_, drift_;
  int misses_{0}, resets_{0};
};

}  // namespace cylpose::estimator
