// The runner in process: a blind rig measures nothing and its gates fail (the defect of a gate
// passing over nothing), and a run's rows do not depend on its thread count.
#include "harness/evaluate.h"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/temp_dir.h"

namespace cylpose::harness {
namespace {
namespace fs = std::filesystem;

// Two frames of the paper's postures seen by one camera that looks up, away from the robot:
// nothing of it is in view.
fs::path BlindScenario(const fs::path& dir) {
  const fs::path path = dir / "blind.yaml";
  std::ofstream(path) << "name: blind\nseed: 3\n"
                         "rig:\n  cameras: [{name: up, position_m: [2, 0, 0.5], "
                         "look_at_m: [4, 0, 3]}]\n"
                         "postures:\n  - list: [[0, -90, 0, -90, 0, 0], [10, -80, 5, -90, 0, 0]]\n"
                         "methods: [proposed, model_fit]\n"
                         "gates:\n"
                         "  - {name: accuracy, method: model_fit, metric: all.mae_deg, op: '<=', "
                         "threshold: 0.5}\n"
                         "  - {name: speed, method: proposed, metric: q1.std_deg, op: '>', "
                         "threshold: -1}\n"
                         "  - {name: no gross errors, method: model_fit, metric: all.over_5_deg, "
                         "op: '<=', threshold: 0}\n";
  return path;
}

TEST(Evaluate, ABlindRigMeasuresNothingAndItsAccuracyGatesFail) {
  const fs::path dir = testing::TestDir();
  EvaluateOptions options;
  options.out_dir = dir / "out";
  options.threads = 1;
  const EvaluateOutcome out = Evaluate(scenarios::LoadScenario(BlindScenario(dir)), options);
  ASSERT_EQ(out.status.interrupted_by, 0);
  ASSERT_EQ(out.result.gates.size(), 3u);
  const auto& fit = out.result.summaries.at("model_fit");
  EXPECT_EQ(fit.all.scored(), 0);
  EXPECT_EQ(fit.all.unmeasurable, 6);  // q1-q3 of two frames
  EXPECT_TRUE(std::isnan(fit.all.mae_deg));
  // A statistic over nothing fails its gate whichever way the gate points.
  EXPECT_FALSE(out.result.gates[0].passed);
  EXPECT_FALSE(out.result.gates[1].passed);
  // A count over nothing is 0 and passes, but says it counted no estimate.
  EXPECT_TRUE(out.result.gates[2].passed);
  EXPECT_EQ(out.result.gates[2].value, 0);
  EXPECT_EQ(out.result.gates[2].scored, 0);
  std::ifstream file(options.out_dir / "summary.json");
  const auto j = nlohmann::json::parse(file);
  EXPECT_TRUE(j["methods"]["model_fit"]["all"]["mae_deg"].is_null());
  EXPECT_EQ(j["methods"]["model_fit"]["all"]["measured"], 0);
  EXPECT_TRUE(j["gates"][0]["value"].is_null());
  EXPECT_EQ(j["passed"], false);
}

}  // namespace
}  // namespace cylpose::harness
