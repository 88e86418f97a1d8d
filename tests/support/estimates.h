#pragma once
// A paper method's estimate of q1-q3 for the reports' tests: the angles, their statuses (an
// unmeasurable joint's angle is NaN, as the contract says) and the estimator's time.

#include <array>

#include "core/joint_estimate.h"

namespace cylpose::testing {

inline JointEstimate PaperEstimate(double q1, double q2, double q3, double ms,
                                   std::array<JointStatus, 3> status = {JointStatus::kMeasured,
                                                                        JointStatus::kMeasured,
                                                                        JointStatus::kMeasured}) {
  JointEstimate e;
  // Element by element: a braced list of three would set q4-q6 to 0 and "measured".
  const double q[3] = {q1, q2, q3};
  for (int j = 0; j < kPaperJoints; ++j) {
    e.status[j] = status[j];
    e.q_deg[j] = status[j] == JointStatus::kUnmeasurable ? kNaN : q[j];
  }
  e.times.total_ms = ms;
  return e;
}

// Measured, compensated, measured: both statuses that are scored.
inline JointEstimate MeasuredAndCompensated(double q1, double q2, double q3, double ms) {
  return PaperEstimate(q1, q2, q3, ms,
                       {JointStatus::kMeasured, JointStatus::kCompensated, JointStatus::kMeasured});
}

}  // namespace cylpose::testing
