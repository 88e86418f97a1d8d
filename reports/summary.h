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

  void Add(const JointDeg& truth, const JointEstimate& estimate);
};

struct MethodSummary {
  int num_joints{kPaperJoints};  // joints q1..q<num_joints> are scored
  std::array<ErrorStats, kMaxJoints> joints;
  ErrorStats all;    // pooled over q1-q3, the paper's joints: comparable across methods
  ErrorStats wrist;  // pooled over q4-q6, for methods of six joints
  int frames{0};     // frames timed
  double frames_per_second{kNaN};  // NaN without a frame (or without a measurable time)
  double ms_per_frame_median{kNaN};
};

MethodSummary Summarize(const MethodResults& results);

// Each method's summary over the rows of errors.csv.
std::map<std::string, MethodSummary> SummarizeRows(const std::vector<ErrorRow>& rows);

}  // namespace cylpose::reports
