#include "reports/summary.h"

#include <algorithm>
#include <cstdio>
#include <numeric>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace cylpose::reports {
using nlohmann::ordered_json;

void MethodResults::Add(const JointDeg& truth, const JointEstimate& e) {
  num_joints = std::max(num_joints, e.num_joints);
  for (int j = 0; j < kMaxJoints; ++j) {
    truth_deg[j].push_back(truth[j]);
    estimate_deg[j].push_back(e.q_deg[j]);
    status[j].push_back(e.status[j]);
  }
  ms.push_back(e.times.total_ms);
}

namespace {

// Joints [first, last) pooled.
ErrorStats Pooled(const MethodResults& r, int first, int last) {
  std::vector<double> truth, estimate;
  std::vector<JointStatus> status;
  for (int j = first; j < last; ++j) {
    truth.insert(truth.end(), r.truth_deg[j].begin(), r.truth_deg[j].end());
    estimate.insert(estimate.end(), r.estimate_deg[j].begin(), r.estimate_deg[j].end());
    status.insert(status.end(), r.status[j].begin(), r.status[j].end());
  }
  return ScoreJoint(truth, estimate, status);
}

}  // namespace

MethodSummary Summarize(const MethodResults& r) {
  MethodSummary s;
  s.num_joints = r.num_joints;
  for (int j = 0; j < r.num_joints; ++j) {
    s.joints[j] = ScoreJoint(r.truth_deg[j], r.estimate_deg[j], r.status[j]);
  }
  s.all = Pooled(r, 0, kPaperJoints);
  if (r.num_joints > kPaperJoints) s.wrist = Pooled(r, kPaperJoints, r.num_joints);
  if (!r.ms.empty()) {
    const double total = std::accumulate(r.ms.begin(), r.ms.end(), 0.0);
    s.frames_per_second = total > 0 ? 1000.0 * static_cast<double>(r.ms.size()) / total : 0;
    std::vector<double> sorted = r.ms;
    std::sort(sorted.begin(), sorted.end());
    const size_t n = sorted.size();
    s.ms_per_frame_median = n % 2 ? sorted[n / 2] : (sorted[n / 2 - 1] + sorted[n / 2]) / 2;
  }
  return s;
}

std::map<std::string, MethodSummary> SummarizeRows(const std::vector<ErrorRow>& rows) {
  std::map<std::string, MethodResults> results;
  for (const ErrorRow& r : rows) results[r.method].Add(r.truth_deg, r.estimate);
  std::map<std::string, MethodSummary> out;
  for (const auto& [name, r] : results) out[name] = Summarize(r);
  return out;
}

Shard ParseShard(const std::string& text, const std::string& option) {
  Shard s;
  int used = 0;
  if (std::sscanf(text.c_str(), "%d/%d%n", &s.index, &s.count, &used) != 2 ||
      used != static_cast<int>(text.size()) || s.count < 1 || s.index < 0 || s.index >= s.count) {
    throw InputError(option, "", "'" + text + "' is not i/N with 0 <= i < N");
  }
  return s;
}

namespace {

ordered_json StatsJson(const ErrorStats& s) {
  ordered_json j;
  j["mean_deg"] = s.mean_deg;
  j["mae_deg"] = s.mae_deg;
  j["std_deg"] = s.std_deg;
  j["rmse_deg"] = s.rmse_deg;
  j["max_abs_deg"] = s.max_abs_deg;
  j["p95_abs_deg"] = s.p95_abs_deg;
  j["measured"] = s.measured;
  j["compensated"] = s.compensated;
  j["unmeasurable"] = s.unmeasurable;
  j["over_5_deg"] = s.over_5_deg;
  return j;
}

}  // namespace

double MetricValue(const MethodSummary& s, const std::string& metric, const std::string& gate) {
  if (metric == "frames_per_second") return s.frames_per_second;
  if (metric == "ms_per_frame_median") return s.ms_per_frame_median;
  const size_t dot = metric.find('.');
  const std::string scope = metric.substr(0, dot),
                    key = dot == std::string::npos ? "" : metric.substr(dot + 1);
  const ErrorStats* stats = nullptr;
  if (scope == "q1") stats = &s.joints[0];
  if (scope == "q2") stats = &s.joints[1];
  if (scope == "q3") stats = &s.joints[2];
  for (int j = kPaperJoints; j < s.num_joints; ++j) {
    if (scope == "q" + std::to_string(j + 1)) stats = &s.joints[j];
  }
  if (scope == "all") stats = &s.all;
  if (scope == "wrist" && s.num_joints > kPaperJoints) stats = &s.wrist;
  if (stats != nullptr) {
    const ordered_json j = StatsJson(*stats);
    if (j.contains(key)) return j.at(key).get<double>();
  }
  throw InputError(
      "gate '" + gate + "'", "metric",
      "unknown metric '" + metric +
          "' (q1..q3|all, and q4..q6|wrist for six-joint methods, "
          ".<mean_deg|mae_deg|std_deg|rmse_deg|max_abs_deg|"
          "p95_abs_deg|measured|compensated|unmeasurable|over_5_deg>, frames_per_second, "
          "ms_per_frame_median)");
}

std::vector<GateResult> EvaluateGates(const std::vector<scenarios::Gate>& gates,
                                      const std::map<std::string, MethodSummary>& summaries) {
  std::vector<GateResult> out;
  for (const scenarios::Gate& g : gates) {
    const auto it = summaries.find(g.method);
    if (it == summaries.end()) {
      throw InputError("gate '" + g.name + "'", "method", "method '" + g.method + "' was not run");
    }
    GateResult r;
    r.gate = g;
    r.value = MetricValue(it->second, g.metric, g.name);
    const double t = g.threshold;
    r.passed = g.op == "<="   ? r.value <= t
               : g.op == "<"  ? r.value < t
               : g.op == ">=" ? r.value >= t
                              : r.value > t;
    out.push_back(r);
  }
  return out;
}

std::string SummaryJson(const std::string& scenario, int frames,
                        const std::map<std::string, MethodSummary>& summaries,
                        const std::vector<GateResult>& gates, const Shard& shard,
                        const std::string& implementation) {
  ordered_json root;
  root["scenario"] = scenario;
  root["frames"] = frames;
  if (!implementation.empty()) root["implementation"] = implementation;
  if (shard.count > 1) root["shard"] = {{"index", shard.index}, {"count", shard.count}};
  ordered_json methods = ordered_json::object();
  for (const auto& [name, s] : summaries) {
    ordered_json m;
    ordered_json joints;
    joints["q1"] = StatsJson(s.joints[0]);
    joints["q2"] = StatsJson(s.joints[1]);
    joints["q3"] = StatsJson(s.joints[2]);
    for (int j = kPaperJoints; j < s.num_joints; ++j) {
      joints["q" + std::to_string(j + 1)] = StatsJson(s.joints[j]);
    }
    m["joints"] = joints;
    m["all"] = StatsJson(s.all);
    if (s.num_joints > kPaperJoints) m["wrist"] = StatsJson(s.wrist);
    m["frames_per_second"] = s.frames_per_second;
    m["ms_per_frame_median"] = s.ms_per_frame_median;
    methods[name] = m;
  }
  root["methods"] = methods;
  if (summaries.count("original") && summaries.count("proposed")) {
    const MethodSummary& base = summaries.at("original");
    const MethodSummary& cand = summaries.at("proposed");
    ordered_json c;
    c["baseline"] = "original";
    c["candidate"] = "proposed";
    c["mae_reduction_pct"] = ReductionPct(base.all.mae_deg, cand.all.mae_deg);
    c["std_reduction_pct"] = ReductionPct(base.all.std_deg, cand.all.std_deg);
    c["paper_mae_reduction_pct"] = 27.97;
    c["paper_std_reduction_pct"] = 54.21;
    root["comparison"] = c;
  }
  ordered_json g = ordered_json::array();
  bool passed = true;
  for (const GateResult& r : gates) {
    ordered_json j;
    j["name"] = r.gate.name;
    j["metric"] = r.gate.metric;
    j["method"] = r.gate.method;
    j["op"] = r.gate.op;
    j["threshold"] = r.gate.threshold;
    j["value"] = r.value;
    j["passed"] = r.passed;
    g.push_back(j);
    passed = passed && r.passed;
  }
  root["gates"] = g;
  root["passed"] = passed;
  return root.dump(2) + "\n";
}

std::string ReportMarkdown(const std::string& scenario, int frames,
                           const std::map<std::string, MethodSummary>& summaries,
                           const std::vector<GateResult>& gates, const std::vector<Plot>& figures) {
  char line[512];
  std::string md = "# " + scenario + "\n\n" + std::to_string(frames) +
                   " frames. Error = truth - estimate, degrees, wrapped to (-180, 180]; std is the "
                   "sample standard deviation (n - 1) of the signed error.\n\n";
  for (const auto& [name, s] : summaries) {
    std::snprintf(line, sizeof line, "## %s (%.1f frames/s, median %.1f ms per frame)\n\n",
                  name.c_str(), s.frames_per_second, s.ms_per_frame_median);
    md += line;
    md +=
        "| joint | mean | MAE | std | RMSE | max abs | p95 abs | measured | compensated | "
        "unmeasurable |\n";
    md += "|---|---|---|---|---|---|---|---|---|---|\n";
    std::vector<std::pair<std::string, const ErrorStats*>> table;
    for (int j = 0; j < s.num_joints; ++j)
      table.push_back({"q" + std::to_string(j + 1), &s.joints[j]});
    table.insert(table.begin() + kPaperJoints, {"all", &s.all});
    if (s.num_joints > kPaperJoints) table.push_back({"wrist", &s.wrist});
    for (const auto& [row_name, stats] : table) {
      const ErrorStats& e = *stats;
      std::snprintf(line, sizeof line,
                    "| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %d | %d | %d |\n",
                    row_name.c_str(), e.mean_deg, e.mae_deg, e.std_deg, e.rmse_deg, e.max_abs_deg,
                    e.p95_abs_deg, e.measured, e.compensated, e.unmeasurable);
      md += line;
    }
    md += "\n";
  }
  if (summaries.count("original") && summaries.count("proposed")) {
    const MethodSummary& b = summaries.at("original");
    const MethodSummary& c = summaries.at("proposed");
    md += "## Proposed against original\n\n| | ours | paper |\n|---|---|---|\n";
    std::snprintf(
        line, sizeof line,
        "| MAE reduction | %.2f %% | 27.97 %% |\n| std reduction | %.2f %% | 54.21 %% |\n",
        ReductionPct(b.all.mae_deg, c.all.mae_deg), ReductionPct(b.all.std_deg, c.all.std_deg));
    md += line;
    std::snprintf(
        line, sizeof line,
        "| speed, original -> proposed | %.1f -> %.1f frames/s | about 6 -> 5 frames/s |\n\n",
        b.frames_per_second, c.frames_per_second);
    md += line;
  }
  if (summaries.count("proposed") && summaries.count("model_fit")) {
    const MethodSummary& p = summaries.at("proposed");
    const MethodSummary& m = summaries.at("model_fit");
    md +=
        "## model_fit against proposed\n\n| joint | proposed MAE | model_fit MAE | ratio |\n"
        "|---|---|---|---|\n";
    for (int j = 0; j <= kPaperJoints; ++j) {
      const ErrorStats& a = j < kPaperJoints ? p.joints[j] : p.all;
      const ErrorStats& b = j < kPaperJoints ? m.joints[j] : m.all;
      const std::string name = j < kPaperJoints ? "q" + std::to_string(j + 1) : "all";
      std::snprintf(line, sizeof line, "| %s | %.3f | %.3f | %.2fx |\n", name.c_str(), a.mae_deg,
                    b.mae_deg, b.mae_deg > 0 ? a.mae_deg / b.mae_deg : 0.0);
      md += line;
    }
    md += "\n";
  }
  if (!gates.empty()) {
    md +=
        "## Gates\n\n| gate | method | metric | value | threshold | result "
        "|\n|---|---|---|---|---|---|\n";
    for (const GateResult& g : gates) {
      std::snprintf(line, sizeof line, "| %s | %s | %s | %.4g | %s %.4g | %s |\n",
                    g.gate.name.c_str(), g.gate.method.c_str(), g.gate.metric.c_str(), g.value,
                    g.gate.op.c_str(), g.gate.threshold, g.passed ? "pass" : "FAIL");
      md += line;
    }
    md += "\n";
  }
  if (!figures.empty()) md += "## Figures\n\n";
  for (const Plot& f : figures) md += "![" + f.file + "](" + f.file + ")\n\n" + f.caption + "\n\n";
  return md;
}

}  // namespace cylpose::reports
