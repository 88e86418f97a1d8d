#pragma once
// `cylpose estimate` and `cylpose score`: a dataset directory (rendered or recorded) estimated
// frame by frame into estimates.csv, and any estimator's estimates.csv scored against the
// dataset's truth.

#include <filesystem>
#include <string>
#include <vector>

#include "estimator/estimator.h"

namespace cylpose::harness {

struct EstimateOptions {
  estimator::Method method{estimator::Method::kProposed};
  estimator::Implementation implementation{estimator::Implementation::kFast};
  std::filesystem::path out{"estimates.csv"};
  // A frame whose clouds cannot be read is bad input (InputError, nothing written), unless set:
  // then it is named on stderr, skipped and counted (a recording's dropped frames).
  bool skip_bad_frames{false};
  // The robot model_fit fits and whose dimensions the paper's methods use; empty: the shipped
  // UR5.
  std::filesystem::path robot_urdf;
  // The rig to use instead of the dataset's cameras.json (one written by `calibrate`); empty:
  // the dataset's.
  std::filesystem::path cameras_json;
  // model_fit's camera refinement and the rig's stated calibration uncertainty.
  estimator::CameraRefinement cameras;
  // model_fit with refinement only: the rig taken as static and its corrections carried from
  // frame to frame in dataset order (estimator/rig_tracker.h).
  bool track_cameras{false};
};

struct EstimateOutcome {
  int frames{0};   // frames in the dataset
  int skipped{0};  // of those, unreadable and skipped
  // With track_cameras: the tracked rig after the last frame (per camera the correction's
  // rotation in deg and centre shift in mm relative to the dataset's rig) and the resets.
  std::vector<double> tracked_rotation_deg, tracked_translation_mm;
  int tracker_resets{0};
};

EstimateOutcome EstimateDataset(const std::filesystem::path& dataset_dir,
                                const EstimateOptions& options);

// summary.json of `estimates_csv` scored under the name `method` against the truth in the
// dataset's frames.csv; a frame with truth but no estimate counts as unmeasurable, an estimate
// of a frame without truth is an InputError.
std::string ScoreEstimates(const std::filesystem::path& dataset_dir,
                           const std::filesystem::path& estimates_csv, const std::string& method);

}  // namespace cylpose::harness
