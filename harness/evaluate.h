#pragma once
// `cylpose evaluate`, `reproduce` and `merge`: a scenario streamed through the simulator and the
// estimators into error rows, a journal and an evaluation folder (reports/evaluation.h).
//
// Steps of Evaluate, in order: load the robot and build each method's estimator; keep the gates
// of the methods that run; list this shard's frames and open the journal (finished frames of an
// interrupted run are kept with --resume); render and estimate the rest on `threads` workers,
// each with its own simulator, rendering and estimating whole frames (less waiting than
// splitting a frame), a frame's rows appended to the journal as it finishes; join the rows in
// frame order (the output does not depend on the thread count); render the overlay frame again
// (the same bytes: every draw comes from the seed); write the folder; remove the journal.
// A frame's clouds are dropped once it is scored: memory grows by one row per frame and method.

#include <filesystem>
#include <string>
#include <vector>

#include "estimator/estimator.h"
#include "harness/own_estimator.h"
#include "harness/run_status.h"
#include "reports/evaluation.h"
#include "reports/shard.h"
#include "scenarios/scenario.h"

namespace cylpose::harness {

struct EvaluateOptions {
  std::filesystem::path out_dir;
  // Built-in methods ("proposed", or "proposed/pcl_reference" for another implementation than
  // `implementation`); empty: the scenario's, unless own estimators are given and
  // `scenario_methods` is false (then none, and none of the scenario's gates either).
  std::vector<std::string> methods;
  bool scenario_methods{true};
  // Your own estimators, run after the built-in methods on every frame (harness/own_estimator.h).
  std::vector<OwnEstimator> own;
  // Gates beyond the scenario's (on own estimators, say), judged the same way.
  std::vector<reports::Gate> gates;
  int max_frames{0};  // the first N frames; 0: all
  int threads{2};     // frames rendered and estimated in parallel
  reports::Shard shard;
  estimator::Implementation implementation{estimator::Implementation::kFast};
  bool resume{false};  // finish an interrupted evaluation in out_dir
};

struct EvaluateOutcome {
  RunStatus status;                  // interrupted: nothing but the journal is written
  reports::EvaluationResult result;  // what summary.json says, when finished
};

// InputError for bad options (naming the option), a method the scenario cannot run, or a
// journal of another run.
EvaluateOutcome Evaluate(const scenarios::Scenario& scenario, const EvaluateOptions& options);

// `reproduce`: scenarios/paper_table1.yaml of the source tree into reports/paper_table1/,
// paper_table1_detailed.yaml (the detailed UR5) into reports/paper_table1_detailed/ and
// paper_lab.yaml (the lab world) into reports/paper_lab/, with PCL's stock stages as the paper
// ran them; the first's report.md ends with the three worlds side by side.
// Returns the first's outcome (or the one interrupted).
EvaluateOutcome Reproduce(const std::filesystem::path& source_dir, int threads);

// `merge`: the folders of evaluate --shard 0/N .. N-1/N written as one evaluation in out_dir.
reports::EvaluationResult MergeEvaluations(const std::vector<std::filesystem::path>& shard_dirs,
                                           const std::filesystem::path& out_dir);

}  // namespace cylpose::harness
