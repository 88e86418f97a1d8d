#pragma once
// Per-method results of an evaluation and their summary (the figures of summary.json).

#include <array>
#include <map>
#include <string>
#include <vector>

#include "core/joint_estimate.h"
#include "reports/csv.h"
#include "reports/scoring.h"

namespace cylpose::reports {

// What one method produced over the frames, in frame order.
struct MethodResults {
  int num_joints{kPaperJoints};  // the most any added estimate had
  std::array<std::vector<double>, kMaxJoints> truth_deg, estimate_deg;
  std::array<std::vector<JointStatus>, kMaxJoints> status;
  std::vector<double> ms;  // estimator time per frame
  // With camera refinement: each frame's largest camera correction (JointEstimate's
  // camera_rotation_deg / camera_translation_mm; NaN without).
  std::vector<double> camera_rotation_deg, camera_translation_mm;

  void Add(const JointDeg& truth, const JointEstimate& estimate);
};

// The camera corrections of a method that refines the rig (summary.json's
// "camera_corrections"): over the frames it refined, how many measured through a correction,
// and the median and largest of those corrections (NaN when there was none).
struct CorrectionSummary {
  int frames{0};     // frames with refinement (a finite correction, 0 when judged calibrated)
  int refused{0};    // of those, frames whose corrections were refused (nothing measured)
  int corrected{0};  // of those, frames measured through a correction
  double rotation_deg_median{kNaN}, rotation_deg_max{kNaN};
  double translation_mm_median{kNaN}, translation_mm_max{kNaN};
};

struct MethodSummary {
  int num_joints{kPaperJoints};  // joints q1..q<num_joints> are scored
  std::array<ErrorStats, kMaxJoints> joints;
  ErrorStats all;    // pooled over q1-q3, the paper's joints: comparable across methods
  ErrorStats wrist;  // pooled over q4-q6, for methods of six joints
  int frames{0};     // frames timed
  double frames_per_second{kNaN};  // NaN without a frame (or without a measurable time)
  double ms_per_frame_median{kNaN};
  CorrectionSummary cameras;
};

MethodSummary Summarize(const MethodResults& results);

// Each method's summary over the rows of errors.csv.
std::map<std::string, MethodSummary> SummarizeRows(const std::vector<ErrorRow>& rows);

}  // namespace cylpose::reports
