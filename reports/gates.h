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
  std::string metric;  // e.g. "q1.mae_deg", "all.std_deg", "frames_per_second"
  std::string op;      // "<=", "<", ">=", ">"
  double threshold{0};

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
// "ms_per_frame_median"; keys as in summary.json.
bool IsMetric(const std::string& metric, int num_joints);
// What IsMetric accepts, for messages.
std::string MetricsHelp();
// Whether `op` is one of "<=", "<", ">=", ">".
bool IsGateOp(const std::string& op);

// The metric's value (NaN over nothing) and how many estimates it is over; InputError naming
// the gate for an unknown metric.
GateResult JudgeGate(const Gate& gate, const MethodSummary& summary);

// Each gate judged on its method's summary; InputError naming the gate when its method did not
// run or its metric is unknown.
std::vector<GateResult> EvaluateGates(const std::vector<Gate>& gates,
                                      const std::map<std::string, MethodSummary>& summaries);

// One line for a person: "pass name: method metric = value op threshold", "FAIL ... (nothing
// measured)" for a gate over nothing, and the count of estimates behind a count metric.
std::string GateLine(const GateResult& result);

}  // namespace cylpose::reports
