#include "reports/summary_json.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "reports/paper.h"

namespace cylpose::reports {
using nlohmann::ordered_json;

namespace {

// A number, or null for NaN (a statistic over nothing).
ordered_json Number(double x) { return std::isnan(x) ? ordered_json(nullptr) : ordered_json(x); }

ordered_json StatsJson(const ErrorStats& s) {
  ordered_json j;
  j["mean_deg"] = Number(s.mean_deg);
  j["mae_deg"] = Number(s.mae_deg);
  j["std_deg"] = Number(s.std_deg);
  j["rmse_deg"] = Number(s.rmse_deg);
  j["max_abs_deg"] = Number(s.max_abs_deg);
  j["p95_abs_deg"] = Number(s.p95_abs_deg);
  j["measured"] = s.measured;
  j["compensated"] = s.compensated;
  j["unmeasurable"] = s.unmeasurable;
  j["over_5_deg"] = s.over_5_deg;
  return j;
}

// A bin's joint: how well, and how often, the method answered.
ordered_json BinStatsJson(const ErrorStats& s) {
  const int asked = s.scored() + s.unmeasurable;
  return {{"mae_deg", Number(s.mae_deg)},
          {"std_deg", Number(s.std_deg)},
          {"scored", s.scored()},
          {"unmeasurable", s.unmeasurable},
          {"measured_share",
           asked > 0 ? Number(static_cast<double>(s.scored()) / asked) : ordered_json(nullptr)},
          {"over_5_deg", s.over_5_deg}};
}

}  // namespace

std::string SummaryJson(const std::string& scenario, int frames,
                        const std::map<std::string, MethodSummary>& summaries,
                        const std::vector<GateResult>& gates, const Shard& shard,
                        const std::string& implementation, const std::string& run,
                        const ReductionIntervals& intervals,
                        const std::map<std::string, std::vector<LinkOcclusion>>& by_occlusion) {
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
    m["frames_per_second"] = Number(s.frames_per_second);
    m["ms_per_frame_median"] = Number(s.ms_per_frame_median);
    if (s.cameras.frames > 0) {
      const CorrectionSummary& c = s.cameras;
      m["camera_corrections"] = {{"frames", c.frames},
                                 {"refused", c.refused},
                                 {"corrected", c.corrected},
                                 {"rotation_deg_median", Number(c.rotation_deg_median)},
                                 {"rotation_deg_max", Number(c.rotation_deg_max)},
                                 {"translation_mm_median", Number(c.translation_mm_median)},
                                 {"translation_mm_max", Number(c.translation_mm_max)}};
    }
    methods[name] = m;
  }
  root["methods"] = methods;
  if (summaries.count("original") && summaries.count("proposed")) {
    const MethodSummary& base = summaries.at("original");
    const MethodSummary& cand = summaries.at("proposed");
    ordered_json c;
    c["baseline"] = "original";
    c["candidate"] = "proposed";
    c["mae_reduction_pct"] = Number(ReductionPct(base.all.mae_deg, cand.all.mae_deg));
    c["mae_reduction_pct_ci95"] = {Number(intervals.mae_pct[0]), Number(intervals.mae_pct[1])};
    c["std_reduction_pct"] = Number(ReductionPct(base.all.std_deg, cand.all.std_deg));
    c["std_reduction_pct_ci95"] = {Number(intervals.std_pct[0]), Number(intervals.std_pct[1])};
    c["paper_mae_reduction_pct"] = kPaperMaeReductionPct;
    c["paper_std_reduction_pct"] = kPaperStdReductionPct;
    root["comparison"] = c;
  }
  if (!by_occlusion.empty()) {
    ordered_json occlusion = ordered_json::object();
    for (const auto& [method, links] : by_occlusion) {
      ordered_json per_link = ordered_json::object();
      for (const LinkOcclusion& l : links) {
        ordered_json bins = ordered_json::array();
        for (const OcclusionBin& b : l.bins) {
          ordered_json j;
          j["visible_fraction"] = {b.lo, b.hi};
          j["frames"] = b.frames;
          for (size_t q = 0; q < b.joints.size(); ++q) {
            j["q" + std::to_string(q + 1)] = BinStatsJson(b.joints[q]);
          }
          j["all"] = BinStatsJson(b.all);
          bins.push_back(j);
        }
        per_link["link" + std::to_string(l.link)] = bins;
      }
      occlusion[method] = per_link;
    }
    root["by_occlusion"] = occlusion;
  }
  ordered_json g = ordered_json::array();
  bool passed = true;
  for (const GateResult& r : gates) {
    ordered_json j;
    j["name"] = r.gate.name;
    j["metric"] = r.gate.metric;
    j["method"] = r.gate.method;
    if (!r.gate.speedup_vs.empty()) j["speedup_vs"] = r.gate.speedup_vs;
    j["op"] = r.gate.op;
    j["threshold"] = r.gate.threshold;
    j["value"] = Number(r.value);
    j["scored"] = r.scored;
    j["passed"] = r.passed;
    g.push_back(j);
    passed = passed && r.passed;
  }
  root["gates"] = g;
  root["passed"] = passed;
  if (!run.empty()) root["run"] = ordered_json::parse(run);
  return root.dump(2) + "\n";
}

}  // namespace cylpose::reports
