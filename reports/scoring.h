#pragma once
// Scoring: pure functions of arrays (BOP toolkit style). Error = truth - estimate in degrees,
// wrapped to (-180, 180]. Statistics are over the joints an estimator answered (measured or
// compensated); unmeasurable ones are counted, not scored. A statistic over nothing is no
// number: NaN here, null in summary.json, "-" in report.md, and a gate on it fails.

#include <vector>

#include "core/joint_estimate.h"

namespace cylpose::reports {

// x wrapped to (-180, 180].
double WrapDeg(double x_deg);

struct ErrorStats {
  double mean_deg{kNaN};  // signed mean
  double mae_deg{kNaN};   // mean |e|
  double std_deg{kNaN};   // sample standard deviation (n - 1) of the signed error; NaN if n < 2
  double rmse_deg{kNaN};
  double max_abs_deg{kNaN};
  double p95_abs_deg{kNaN};  // 95th percentile of |e|, linear interpolation between order statistics
  int measured{0};
  int compensated{0};
  int unmeasurable{0};
  int over_5_deg{0};  // scored joints with |e| > 5 degrees: gross errors

  int scored() const { return measured + compensated; }
};

// One joint: truth, estimates and statuses of the same length. An unmeasurable entry's estimate
// is ignored (it is NaN by contract).
ErrorStats ScoreJoint(const std::vector<double>& truth_deg, const std::vector<double>& estimate_deg,
                      const std::vector<JointStatus>& status);

// 100 (baseline - candidate) / baseline; NaN when the baseline is 0 or either is NaN.
double ReductionPct(double baseline, double candidate);

}  // namespace cylpose::reports
