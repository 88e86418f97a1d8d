#include "reports/report_markdown.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "reports/paper.h"

namespace cylpose::reports {

namespace {

// A figure with `decimals` decimals, "-" for NaN (a statistic over nothing).
std::string Fixed(double x, int decimals) {
  if (std::isnan(x)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, x);
  return text;
}

}  // namespace

std::string WorldsMarkdown(const std::vector<NamedEvaluation>& worlds) {
  std::string md =
      "## The same sweep in each world\n\nq1-q3 pooled, degrees.\n\n| method | world | MAE | std "
      "| p95 abs | max abs | measured or compensated |\n|---|---|---|---|---|---|---|\n";
  std::vector<std::string> methods;
  for (const NamedEvaluation& w : worlds) {
    for (const auto& [name, s] : w.result->summaries) {
      if (std::find(methods.begin(), methods.end(), name) == methods.end()) methods.push_back(name);
    }
  }
  for (const std::string& method : methods) {
    for (const NamedEvaluation& w : worlds) {
      const auto it = w.result->summaries.find(method);
      if (it == w.result->summaries.end()) continue;
      const ErrorStats& e = it->second.all;
      const int answered = e.measured + e.compensated, total = answered + e.unmeasurable;
      md += "| " + method + " | " + w.name + " | " + Fixed(e.mae_deg, 3) + " | " +
            Fixed(e.std_deg, 3) + " | " + Fixed(e.p95_abs_deg, 3) + " | " +
            Fixed(e.max_abs_deg, 3) + " | " + std::to_string(answered) + " of " +
            std::to_string(total) + " |\n";
    }
  }
  md +=
      "\nReductions of proposed against original, with their 95 % intervals (a bootstrap over "
      "frames).\n\n| reduction | paper |";
  for (const NamedEvaluation& w : worlds) md += " " + w.name + " |";
  md += "\n|---|---|";
  for (size_t i = 0; i < worlds.size(); ++i) md += "---|";
  md += "\n";
  for (int k = 0; k < 2; ++k) {
    md += std::string(k == 0 ? "| MAE |" : "| std |") + " " +
          Fixed(k == 0 ? kPaperMaeReductionPct : kPaperStdReductionPct, 2) + " % |";
    for (const NamedEvaluation& w : worlds) {
      const auto& summaries = w.result->summaries;
      double pct = kNaN;
      if (summaries.count("original") && summaries.count("proposed")) {
        const ErrorStats& b = summaries.at("original").all;
        const ErrorStats& c = summaries.at("proposed").all;
        pct = k == 0 ? ReductionPct(b.mae_deg, c.mae_deg) : ReductionPct(b.std_deg, c.std_deg);
      }
      const std::array<double, 2>& ci =
          k == 0 ? w.result->intervals.mae_pct : w.result->intervals.std_pct;
      md += " " + Fixed(pct, 2) + " %";
      if (std::isfinite(ci[0]) && std::isfinite(ci[1]))
        md += " (" + Fixed(ci[0], 2) + " to " + Fixed(ci[1], 2) + ")";
      md += " |";
    }
    md += "\n";
  }
  return md + "\n";
}

std::string ReportMarkdown(const std::string& scenario, int frames,
                           const std::map<std::string, MethodSummary>& summaries,
                           const std::vector<GateResult>& gates, const std::vector<Plot>& figures,
                           const ReductionIntervals& intervals) {
  char line[512];
  std::string md = "# " + scenario + "\n\n" + std::to_string(frames) +
                   " frames. Error = truth - estimate, degrees, wrapped to (-180, 180]; std is the "
                   "sample standard deviation (n - 1) of the signed error.\n\n";
  for (const auto& [name, s] : summaries) {
    md += "## " + name + " (" + Fixed(s.frames_per_second, 1) + " frames/s, median " +
          Fixed(s.ms_per_frame_median, 1) + " ms per frame)\n\n";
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
      md += "| " + row_name;
      for (double x : {e.mean_deg, e.mae_deg, e.std_deg, e.rmse_deg, e.max_abs_deg, e.p95_abs_deg})
        md += " | " + Fixed(x, 3);
      for (int n : {e.measured, e.compensated, e.unmeasurable}) md += " | " + std::to_string(n);
      md += " |\n";
    }
    md += "\n";
  }
  if (summaries.count("original") && summaries.count("proposed")) {
    const MethodSummary& b = summaries.at("original");
    const MethodSummary& c = summaries.at("proposed");
    auto interval = [](const std::array<double, 2>& ci) {  // none when none was computed
      if (!std::isfinite(ci[0]) || !std::isfinite(ci[1])) return std::string();
      return " (95 % interval " + Fixed(ci[0], 2) + " to " + Fixed(ci[1], 2) + ")";
    };
    md += "## Proposed against original\n\n| | ours | paper |\n|---|---|---|\n";
    md += "| MAE reduction | " + Fixed(ReductionPct(b.all.mae_deg, c.all.mae_deg), 2) + " %" +
          interval(intervals.mae_pct) + " | " + Fixed(kPaperMaeReductionPct, 2) + " % |\n";
    md += "| std reduction | " + Fixed(ReductionPct(b.all.std_deg, c.all.std_deg), 2) + " %" +
          interval(intervals.std_pct) + " | " + Fixed(kPaperStdReductionPct, 2) + " % |\n";
    md += "| speed, original -> proposed | " + Fixed(b.frames_per_second, 1) + " -> " +
          Fixed(c.frames_per_second, 1) + " frames/s | " + kPaperSpeed + " |\n\n";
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
      md += "| " + name + " | " + Fixed(a.mae_deg, 3) + " | " + Fixed(b.mae_deg, 3) + " | " +
            (b.mae_deg > 0 ? Fixed(a.mae_deg / b.mae_deg, 2) + "x" : "-") + " |\n";
    }
    md += "\n";
  }
  if (!gates.empty()) {
    md +=
        "## Gates\n\n| gate | method | metric | value | threshold | result "
        "|\n|---|---|---|---|---|---|\n";
    for (const GateResult& g : gates) {
      char value[32];
      if (std::isnan(g.value)) {
        std::snprintf(value, sizeof value, "-");
      } else {
        std::snprintf(value, sizeof value, "%.4g", g.value);
      }
      std::snprintf(line, sizeof line, "| %s | %s | %s | %s | %s %.4g | %s |\n",
                    g.gate.name.c_str(), g.gate.method.c_str(), MetricLabel(g.gate).c_str(), value,
                    g.gate.op.c_str(), g.gate.threshold, g.passed ? "pass" : "FAIL");
      md += line;
    }
    md += "\n";
  }
  if (!figures.empty()) md += "## Figures\n\n";
  for (const Plot& f : figures) md += "![" + f.file + "](" + f.file + ")\n\n" + f.caption + "\n\n";
  return md;
}

std::string ComparisonLine(const std::map<std::string, MethodSummary>& summaries) {
  if (!summaries.count("original") || !summaries.count("proposed")) return "";
  const ErrorStats& b = summaries.at("original").all;
  const ErrorStats& c = summaries.at("proposed").all;
  return "proposed vs original: MAE " + Fixed(b.mae_deg, 3) + " -> " + Fixed(c.mae_deg, 3) +
         " deg (" + Fixed(ReductionPct(b.mae_deg, c.mae_deg), 2) + " % reduction; paper " +
         Fixed(kPaperMaeReductionPct, 2) + " %), std " + Fixed(b.std_deg, 3) + " -> " +
         Fixed(c.std_deg, 3) + " deg (" + Fixed(ReductionPct(b.std_deg, c.std_deg), 2) +
         " % reduction; paper " + Fixed(kPaperStdReductionPct, 2) + " %)";
}

}  // namespace cylpose::reports
