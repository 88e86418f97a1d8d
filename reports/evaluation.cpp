#include "reports/evaluation.h"

#include <algorithm>
#include <fstream>
#include <future>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/files.h"
#include "reports/report_markdown.h"
#include "reports/run_identity.h"
#include "reports/summary_json.h"

namespace cylpose::reports {
namespace fs = std::filesystem;
namespace {

struct ShardFolder {
  std::string scenario;
  std::string implementation;
  Shard shard;
  std::vector<Gate> gates;
  std::string run;  // "run" as JSON text, empty without
};

// summary.json of a shard: its scenario, shard and gate definitions.
ShardFolder ReadShardSummary(const fs::path& path) {
  const std::string name = path.string();
  std::ifstream file(path);
  if (!file) throw InputError(name, "", "file not found");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(file);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name, "", std::string("not valid JSON: ") + e.what());
  }
  ShardFolder out;
  try {
    out.scenario = j.at("scenario").get<std::string>();
    out.implementation = j.value("implementation", std::string("fast"));
    if (j.contains("shard")) {
      out.shard.index = j.at("shard").at("index").get<int>();
      out.shard.count = j.at("shard").at("count").get<int>();
    }
    for (const auto& g : j.at("gates")) {
      Gate gate;
      gate.name = g.at("name").get<std::string>();
      gate.method = g.at("method").get<std::string>();
      gate.metric = g.at("metric").get<std::string>();
      gate.op = g.at("op").get<std::string>();
      gate.threshold = g.at("threshold").get<double>();
      gate.speedup_vs = g.value("speedup_vs", std::string());
      out.gates.push_back(gate);
    }
    if (j.contains("run")) out.run = j.at("run").dump();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name, "", std::string("not an evaluation's summary: ") + e.what());
  }
  if (out.shard.count < 1 || out.shard.index < 0 || out.shard.index >= out.shard.count) {
    throw InputError(name, "shard", "index must be 0 to count - 1");
  }
  return out;
}

}  // namespace

int OverlayFrame(const std::vector<ErrorRow>& rows) {
  int best = -1, best_points = 0;
  for (const ErrorRow& r : rows) {
    if (best < 0 || r.link2_visible_points < best_points ||
        (r.link2_visible_points == best_points && r.frame < best)) {
      best = r.frame;
      best_points = r.link2_visible_points;
    }
  }
  return best;
}

EvaluationResult WriteEvaluation(const fs::path& dir, const Evaluation& e) {
  fs::create_directories(dir);
  // gnuplot draws while errors.csv is written and the statistics are computed (about 0.01 s and
  // 0.05 s of 543 frames' rows, bootstrap and sorting, once serial before and after the plots).
  std::future<std::vector<Plot>> drawn =
      std::async(std::launch::async, [&] { return DrawPlots(dir, e.rows, e.plot_processes); });
  std::string csv = ErrorsCsvHeader() + "\n";
  for (const ErrorRow& r : e.rows) csv += ErrorsCsvRow(r) + "\n";
  WriteFileAtomically(dir / "errors.csv", csv);
  const std::map<std::string, MethodSummary> summaries = SummarizeRows(e.rows);
  const std::vector<GateResult> gates = EvaluateGates(e.gates, summaries);
  const ReductionIntervals intervals = BootstrapReductions(e.rows, "original", "proposed");
  const std::string summary_json =
      SummaryJson(e.scenario, e.frames, summaries, gates, e.shard, e.implementation, e.run,
                  intervals, ByOcclusion(e.rows));
  std::vector<Plot> figures = drawn.get();
  const std::vector<std::uint8_t> overlay_png = e.overlay_later ? e.overlay_later() : e.overlay_png;
  const fs::path overlay = dir / "overlay.png";
  std::error_code ignored;
  fs::remove(overlay, ignored);
  if (!overlay_png.empty()) {
    WriteFileAtomically(overlay, std::string(overlay_png.begin(), overlay_png.end()));
    figures.push_back(
        {"overlay.png", "Frame " + std::to_string(OverlayFrame(e.rows)) +
                            " (the fewest link 2 points), camera 1, with the fitted cylinders"});
  }
  WriteFileAtomically(dir / "summary.json", summary_json);
  WriteFileAtomically(dir / "report.md",
                      ReportMarkdown(e.scenario + " (" + e.implementation + ")", e.frames,
                                     summaries, gates, figures, intervals));
  return {summaries, gates, intervals};
}

Evaluation MergeShards(const std::vector<fs::path>& dirs) {
  if (dirs.empty()) throw InputError("merge", "", "no shard folders given");
  Evaluation merged;
  std::set<std::pair<int, std::string>> seen;
  std::set<std::string> first_methods;
  std::vector<int> shard_index(dirs.size());
  int count = 0;
  std::set<int> indices;
  for (size_t d = 0; d < dirs.size(); ++d) {
    const fs::path summary = dirs[d] / "summary.json";
    const ShardFolder s = ReadShardSummary(summary);
    if (d == 0) {
      merged.scenario = s.scenario;
      merged.implementation = s.implementation;
      merged.gates = s.gates;
      merged.run = s.run;
      count = s.shard.count;
    } else if (s.scenario != merged.scenario) {
      throw InputError(
          summary.string(), "scenario",
          "'" + s.scenario + "', but " + dirs[0].string() + " is '" + merged.scenario + "'");
    } else if (s.shard.count != count) {
      throw InputError(
          summary.string(), "shard.count",
          std::to_string(s.shard.count) + ", but the first shard's is " + std::to_string(count));
    } else if (s.implementation != merged.implementation) {
      throw InputError(
          summary.string(), "implementation",
          "'" + s.implementation + "', but the first shard's is '" + merged.implementation + "'");
    } else if (s.gates != merged.gates) {
      throw InputError(summary.string(), "gates", "differ from the first shard's");
    } else if (const JsonDifference d = FirstJsonDifference(s.run, merged.run); d.differs) {
      throw InputError(summary.string(), d.path.empty() ? "run" : "run." + d.path,
                       "another run than the first shard's: " + d.here + " here, " + d.there +
                           " in " + dirs[0].string());
    }
    shard_index[d] = s.shard.index;
    if (!indices.insert(s.shard.index).second) {
      throw InputError(summary.string(), "shard.index",
                       "shard " + std::to_string(s.shard.index) + " given twice");
    }
    const fs::path errors = dirs[d] / "errors.csv";
    std::set<std::string> methods;
    for (ErrorRow& r : ReadErrors(errors)) {
      if (!s.shard.Contains(r.frame)) {
        throw InputError(errors.string(), "frame",
                         "frame " + std::to_string(r.frame) + " is not in shard " +
                             std::to_string(s.shard.index) + "/" + std::to_string(count));
      }
      if (!seen.insert({r.frame, r.method}).second) {
        throw InputError(errors.string(), "frame",
                         "frame " + std::to_string(r.frame) + " of " + r.method + " twice");
      }
      methods.insert(r.method);
      merged.rows.push_back(std::move(r));
    }
    if (d == 0) {
      first_methods = methods;
    } else if (!methods.empty() && !first_methods.empty() && methods != first_methods) {
      throw InputError(errors.string(), "method", "other methods than the first shard's");
    }
  }
  for (int i = 0; i < count; ++i) {
    if (!indices.count(i)) {
      throw InputError("merge", "shard",
                       "shard " + std::to_string(i) + "/" + std::to_string(count) + " missing");
    }
  }
  // By frame; within a frame the methods keep the order the shards ran them in.
  std::stable_sort(merged.rows.begin(), merged.rows.end(),
                   [](const ErrorRow& a, const ErrorRow& b) { return a.frame < b.frame; });
  std::set<int> frames;
  for (const ErrorRow& r : merged.rows) frames.insert(r.frame);
  merged.frames = static_cast<int>(frames.size());

  const int overlay = OverlayFrame(merged.rows);
  for (size_t d = 0; d < dirs.size(); ++d) {
    if (overlay >= 0 && shard_index[d] == overlay % count && fs::exists(dirs[d] / "overlay.png")) {
      const std::string png = ReadFileBytes(dirs[d] / "overlay.png");
      merged.overlay_png.assign(png.begin(), png.end());
    }
  }
  return merged;
}

}  // namespace cylpose::reports
