#include "reports/gates.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "core/error.h"

namespace cylpose::reports {
namespace {

constexpr std::pair<const char*, double ErrorStats::*> kStatistics[] = {
    {"mean_deg", &ErrorStats::mean_deg},       {"mae_deg", &ErrorStats::mae_deg},
    {"std_deg", &ErrorStats::std_deg},         {"rmse_deg", &ErrorStats::rmse_deg},
    {"max_abs_deg", &ErrorStats::max_abs_deg}, {"p95_abs_deg", &ErrorStats::p95_abs_deg}};
constexpr std::pair<const char*, int ErrorStats::*> kCounts[] = {
    {"measured", &ErrorStats::measured},
    {"compensated", &ErrorStats::compensated},
    {"unmeasurable", &ErrorStats::unmeasurable},
    {"over_5_deg", &ErrorStats::over_5_deg}};

// The statistics a metric's scope names ("q2", "all", "wrist"), or null.
const ErrorStats* Scope(const MethodSummary& s, const std::string& scope) {
  if (scope == "all") return &s.all;
  if (scope == "wrist") return s.num_joints > kPaperJoints ? &s.wrist : nullptr;
  // "q1".."q<num_joints>" (at least the paper's three).
  if (scope.size() == 2 && scope[0] == 'q' && scope[1] >= '1' &&
      scope[1] < '1' + std::max(kPaperJoints, s.num_joints)) {
    return &s.joints[scope[1] - '1'];
  }
  return nullptr;
}

// Looks `metric` up in `s`; false for an unknown one.
bool Lookup(const MethodSummary& s, const std::string& metric, GateResult* out) {
  if (metric == "speedup") {  // JudgeGate divides by the reference's median
    out->value = s.ms_per_frame_median;
    out->scored = s.frames;
    return true;
  }
  if (metric == "frames_per_second" || metric == "ms_per_frame_median") {
    out->value = metric == "frames_per_second" ? s.frames_per_second : s.ms_per_frame_median;
    out->scored = s.frames;
    return true;
  }
  const size_t dot = metric.find('.');
  if (dot == std::string::npos) return false;
  const ErrorStats* stats = Scope(s, metric.substr(0, dot));
  if (stats == nullptr) return false;
  const std::string key = metric.substr(dot + 1);
  out->scored = stats->scored();
  for (const auto& [name, member] : kStatistics) {
    if (key == name) {
      out->value = stats->*member;
      return true;
    }
  }
  for (const auto& [name, member] : kCounts) {
    if (key == name) {
      out->value = stats->*member;
      return true;
    }
  }
  return false;
}

}  // namespace

bool IsMetric(const std::string& metric, int num_joints) {
  MethodSummary s;
  s.num_joints = num_joints;
  GateResult ignored;
  return Lookup(s, metric, &ignored);
}

std::string MetricsHelp() {
  std::string keys;
  for (const auto& [name, member] : kStatistics) keys.append(keys.empty() ? "" : "|").append(name);
  for (const auto& [name, member] : kCounts) keys.append("|").append(name);
  return "q1..q3|all, and q4..q6|wrist for six-joint methods, .<" + keys +
         ">, frames_per_second, ms_per_frame_median, speedup (with speedup_vs)";
}

std::string SpeedupProblem(const Gate& g) {
  if ((g.metric == "speedup") == !g.speedup_vs.empty()) return "";
  return "goes with metric speedup, and speedup with it";
}

std::string MetricLabel(const Gate& g) {
  return g.speedup_vs.empty() ? g.metric : g.metric + " vs " + g.speedup_vs;
}

bool IsGateOp(const std::string& op) { return op == "<=" || op == "<" || op == ">=" || op == ">"; }

GateResult JudgeGate(const Gate& g, const MethodSummary& summary, const MethodSummary* reference) {
  GateResult r;
  r.gate = g;
  if (!Lookup(summary, g.metric, &r)) {
    throw InputError("gate '" + g.name + "'", "metric",
                     "unknown metric '" + g.metric + "' (" + MetricsHelp() + ")");
  }
  if (const std::string problem = SpeedupProblem(g); !problem.empty()) {
    throw InputError("gate '" + g.name + "'", "speedup_vs", problem);
  }
  if (g.metric == "speedup") {
    if (reference == nullptr) {
      throw InputError("gate '" + g.name + "'", "speedup_vs",
                       "method '" + g.speedup_vs + "' was not run");
    }
    // NaN when either timed nothing; a reference faster than can be timed (0 ms) is no ratio.
    r.value = reference->ms_per_frame_median > 0 ? reference->ms_per_frame_median / r.value : kNaN;
    r.scored = std::min(summary.frames, reference->frames);
  }
  if (!IsGateOp(g.op)) {
    throw InputError("gate '" + g.name + "'", "op", "'" + g.op + "' is not <=, <, >= or >");
  }
  const double v = r.value, t = g.threshold;
  // NaN compares false every way: a gate over nothing fails whatever its direction.
  r.passed = g.op == "<=" ? v <= t : g.op == "<" ? v < t : g.op == ">=" ? v >= t : v > t;
  return r;
}

std::vector<GateResult> EvaluateGates(const std::vector<Gate>& gates,
                                      const std::map<std::string, MethodSummary>& summaries) {
  std::vector<GateResult> out;
  for (const Gate& g : gates) {
    const auto it = summaries.find(g.method);
    if (it == summaries.end()) {
      throw InputError("gate '" + g.name + "'", "method", "method '" + g.method + "' was not run");
    }
    const auto ref = g.speedup_vs.empty() ? summaries.end() : summaries.find(g.speedup_vs);
    out.push_back(JudgeGate(g, it->second, ref == summaries.end() ? nullptr : &ref->second));
  }
  return out;
}

std::string GateLine(const GateResult& r) {
  const Gate& g = r.gate;
  std::string line = std::string(r.passed ? "pass " : "FAIL ") + g.name + ": " + g.method + " " +
                     MetricLabel(g) + " = ";
  char number[64];
  if (std::isnan(r.value)) {
    line += "none";
  } else {
    std::snprintf(number, sizeof number, "%.6g", r.value);
    line += number;
  }
  std::snprintf(number, sizeof number, "%.6g", g.threshold);
  line += " " + g.op + " " + number;
  if (std::isnan(r.value)) {
    line += " (nothing measured: a statistic over no estimate)";
  } else if (g.metric.find('.') != std::string::npos) {
    line += " (over " + std::to_string(r.scored) + " estimates)";
  }
  return line;
}

}  // namespace cylpose::reports
