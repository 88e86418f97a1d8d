#pragma once
// An evaluation's output folder (DESIGN.md section 5): errors.csv, summary.json, report.md and
// the plots, written from its rows; and the merge of shards' folders into one.

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <cstdint>

#include "reports/bootstrap.h"
#include "reports/csv.h"
#include "reports/gates.h"
#include "reports/shard.h"
#include "reports/summary.h"

namespace cylpose::reports {

struct Evaluation {
  std::string scenario;
  int frames{0};                       // frames evaluated (each has one row per method)
  std::string implementation{"fast"};  // of the estimator stages: fast or pcl_reference
  Shard shard;
  std::vector<Gate> gates;
  // What the run evaluates (harness/fingerprint.h), a JSON object; empty when unknown (rows
  // scored from a CSV).
  std::string run;
  std::vector<ErrorRow> rows;  // by frame, then in the order the methods ran
  // overlay.png's bytes (OverlayPng of OverlayFrame(rows)); empty for none. Or, when set,
  // overlay_later gives them, called once the plots are drawn: a caller that renders the
  // overlay does so while gnuplot draws.
  std::vector<std::uint8_t> overlay_png;
  std::function<std::vector<std::uint8_t>()> overlay_later;
  // gnuplot processes the plots may be drawn by at once (evaluate's --threads).
  int plot_processes{1};
};

// The frame an overlay shows: the one with the fewest link 2 visible points, the earliest of
// those; -1 without rows.
int OverlayFrame(const std::vector<ErrorRow>& rows);

struct EvaluationResult {
  std::map<std::string, MethodSummary> summaries;
  std::vector<GateResult> gates;
  ReductionIntervals intervals;  // of proposed against original
};

// Writes errors.csv, the plots, overlay.png (when the evaluation has one; an older one is
// removed), summary.json and report.md into `dir` (created if missing), each file atomically,
// and returns what summary.json says.
EvaluationResult WriteEvaluation(const std::filesystem::path& dir, const Evaluation& e);

// Reads shards' output folders (summary.json for scenario, shard and gates; errors.csv for the
// rows) and checks they are shards 0..N-1 of one scenario, each once, with the same methods and
// gates and the same run description ("run", compared key by key: the first difference is named).
// The result is the evaluation an unsharded run gives, timing aside. The overlay is
// read from the shard that holds OverlayFrame() of the merged rows.
Evaluation MergeShards(const std::vector<std::filesystem::path>& dirs);

}  // namespace cylpose::reports
