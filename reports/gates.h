#pragma once
// Gates: a threshold on one metric of one method's summary, judged after an evaluation (CI's
// accuracy and speed checks). A metric over nothing (no joint measured, no frame timed) is NaN
// and its gate fails, saying so; a count metric over nothing is 0, and the result says how many
// estimates it counted.

#include <map>
#include <string>
#include <vector>

#include "reports/summary.h"

namespace cylpose::reports {

struct Gate {
  std::string name;
  std::string method;
  std::string metric;  // e.g. "q1.mae_deg", "all.std_deg", "frames_per_second", "speedup"
  std::string op;      // "<=", "<", ">=", ">"
  double threshold{0};
  // With metric "speedup": the method timed against, in the same run on the same frames (e.g.
  // "proposed/pcl_reference"). The value is its ms_per_frame_median over `method`'s: both are
  // timed frame by frame on the same worker, so a machine that slows down slows both, and the
  // ratio holds where an absolute frames/s floor on a shared machine does not.
  std::string speedup_vs;

  bool operator==(const Gate&) const = default;
};

struct GateResult {
  Gate gate;
  double value{kNaN};  // NaN: a statistic over nothing
  int scored{0};       // estimates the metric is over (measured + compensated; frames timed)
  bool passed{false};
};

// Whether `metric` names a metric of a method of `num_joints` joints: "q1.<key>" ..
// "q<num_joints>.<key>", "all.<key>", "wrist.<key>" (six joints), "frames_per_second",
// "ms_per_frame_median", "speedup" (with a Gate::speedup_vs); keys as in summary.json.
bool IsMetric(const std::string& metric, int num_joints);
// What IsMetric accepts, for messages.
std::string MetricsHelp();
// "" when the gate's metric and speedup_vs go together (metric "speedup" exactly when
// speedup_vs names a method), else why not.
std::string SpeedupProblem(const Gate& gate);
// The metric as a person reads it: "q1.mae_deg", "speedup vs proposed/pcl_reference".
std::string MetricLabel(const Gate& gate);
// Whether `op` is one of "<=", "<", ">=", ">".
bool IsGateOp(const std::string& op);

// The metric's value (NaN over nothing) and how many estimates it is over; InputError naming
// the gate for an unknown metric, or a speedup without its reference (`reference`: the summary
// of gate.speedup_vs).
GateResult JudgeGate(const Gate& gate, const MethodSummary& summary,
                     const MethodSummary* reference = nullptr);

// Each gate judged on its method's summary; InputError naming the gate when its method (or the
// method of its speedup_vs) did not run or its metric is unknown.
std::vector<GateResult> EvaluateGates(const std::vector<Gate>& gates,
                                      const std::map<std::string, MethodSummary>& summaries);

// One line for a person: "pass name: method metric = value op threshold", "FAIL ... (nothing
// measured)" for a gate over nothing, and the count of estimates behind a count metric.
std::string GateLine(const GateResult& result);

}  // namespace cylpose::reports
