#pragma once
// Per-method results of an evaluation, their summary, the paper's comparison, gates, and the
// summary.json of DESIGN.md section 5.

#include <array>
#include <map>
#include <string>
#include <vector>

#include "core/joint_estimate.h"
#include "reports/csv.h"
#include "reports/plots.h"
#include "reports/scoring.h"
#include "scenarios/scenario.h"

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
  double frames_per_second{0};
  double ms_per_frame_median{0};
};

MethodSummary Summarize(const MethodResults& results);

// Each method's summary over the rows of errors.csv.
std::map<std::string, MethodSummary> SummarizeRows(const std::vector<ErrorRow>& rows);

// Every count-th frame starting at index (0 <= index < count): one job of an array of count.
struct Shard {
  int index{0};
  int count{1};
  bool Contains(int frame) const { return frame % count == index; }
};

// "i/N"; InputError naming `option` otherwise.
Shard ParseShard(const std::string& text, const std::string& option);

struct GateResult {
  scenarios::Gate gate;
  double value{0};
  bool passed{false};
};

// A gate's metric: "q1.mae_deg" ... "q6.<key>", "all.<key>", "wrist.<key>", "frames_per_second",
// "ms_per_frame_median"; keys as in summary.json. InputError naming the gate otherwise.
double MetricValue(const MethodSummary& summary, const std::string& metric,
                   const std::string& gate);

std::vector<GateResult> EvaluateGates(const std::vector<scenarios::Gate>& gates,
                                      const std::map<std::string, MethodSummary>& summaries);

// summary.json (q4-q6 and "wrist" only for methods of six joints), with the comparison of
// "original" (baseline) and "proposed" when both ran, and
// "shard": {"index", "count"} when `shard` is one of several, and "implementation" (fast or
// pcl_reference) when given.
std::string SummaryJson(const std::string& scenario, int frames,
                        const std::map<std::string, MethodSummary>& summaries,
                        const std::vector<GateResult>& gates, const Shard& shard = {},
                        const std::string& implementation = "");

// report.md: the per-joint tables of every method, the comparison beside the paper's figures,
// the gates, and the figures (PNG files in the same folder) embedded.
std::string ReportMarkdown(const std::string& scenario, int frames,
                           const std::map<std::string, MethodSummary>& summaries,
                           const std::vector<GateResult>& gates,
                           const std::vector<Plot>& figures = {});

}  // namespace cylpose::reports
