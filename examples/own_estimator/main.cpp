// Your own estimator in cylpose's harness: the scenario is rendered, your function gets each
// frame's observation (the clouds of the calibrated cameras), and its angles are scored beside
// the built-in methods into the same summary.json, errors.csv, report.md and gates.
//
//   own_estimator SCENARIO.yaml OUT_DIR [FRAMES]
//
// The estimator here is the paper's proposed method with its own choice of one parameter (a
// stricter outlier filter), a variant a user would try; any function of the observation works.
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "core/error.h"
#include "estimator/estimator.h"
#include "harness/evaluate.h"
#include "harness/own_estimator.h"
#include "reports/gates.h"
#include "scenarios/scenario.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: own_estimator SCENARIO.yaml OUT_DIR [FRAMES]\n";
    return 2;
  }
  try {
    const cylpose::scenarios::Scenario scenario = cylpose::scenarios::LoadScenario(argv[1]);

    cylpose::estimator::EstimatorOptions options =
        cylpose::estimator::EstimatorOptions::ForMethod(cylpose::estimator::Method::kProposed);
    options.outlier_alpha = 0.5;  // drop more of each cluster's far points

    cylpose::harness::OwnEstimator mine;
    mine.name = "strict_filter";
    mine.identity = "proposed, outlier_alpha 0.5";
    mine.estimate = [options](const cylpose::Observation& observation, int /*frame*/) {
      // NaN where it cannot tell: those joints are counted as unmeasurable, never scored.
      return cylpose::estimator::Estimate(observation, options).q_deg;
    };

    cylpose::harness::EvaluateOptions evaluate;
    evaluate.out_dir = argv[2];
    evaluate.max_frames = argc > 3 ? std::atoi(argv[3]) : 0;
    evaluate.methods = {"proposed"};  // the built-in method beside it
    evaluate.own = {mine};
    evaluate.gates = {{"strict_filter accuracy", "strict_filter", "all.mae_deg", "<=", 1.0, ""},
                      {"strict_filter coverage", "strict_filter", "all.unmeasurable", "<=", 0, ""}};
    const cylpose::harness::EvaluateOutcome out = cylpose::harness::Evaluate(scenario, evaluate);

    int failed = 0;
    for (const cylpose::reports::GateResult& g : out.result.gates) {
      std::cout << cylpose::reports::GateLine(g) << "\n";
      failed += g.passed ? 0 : 1;
    }
    const auto& s = out.result.summaries.at("strict_filter");
    std::printf("strict_filter: q1-q3 MAE %.4f deg over %d joints; proposed %.4f deg\n",
                s.all.mae_deg, s.all.scored(), out.result.summaries.at("proposed").all.mae_deg);
    return failed > 0 ? 1 : 0;
  } catch (const cylpose::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
}
