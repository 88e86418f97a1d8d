#pragma once
// Scoring: pure functions of arrays (BOP toolkit style). Error = truth - estimate in degrees,
// wrapped to (-180, 180]. Statistics are over the joints an estimator answered (measured or
// compensated); unmeasurable ones are counted, not scored.

#include <vector>

#include "core/joint_estimate.h"

namespace cylpose::reports {

// x wrapped to (-180, 180].
double WrapDeg(double x_deg);

struct ErrorStats {
  double mean_deg{0};  // signed mean
  double mae_deg{0};   // mean |e|
  double std_deg{0};   // sample standard deviation (n - 1) of the signed error; 0 if n < 2
  double rmse_deg{0};
  double max_abs_deg{0};
  double p95_abs_deg{0};  // 95th percentile of |e|, linear interpolation between order statistics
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

// 100 (baseline - candidate) / baseline; 0 when the baseline is 0.
double ReductionPct(double baseline, double candidate);

}  // namespace cylpose::reports
