#pragma once
// Summaries for the reports' tests.

#include "reports/summary.h"
#include "tests/support/estimates.h"

namespace cylpose::testing {

// Every joint of `frames` frames unmeasurable: a method that saw nothing.
inline reports::MethodSummary BlindSummary(int frames) {
  reports::MethodResults r;
  const JointStatus u = JointStatus::kUnmeasurable;
  for (int f = 0; f < frames; ++f) r.Add({0, -90, 0}, PaperEstimate(0, 0, 0, 5, {u, u, u}));
  return reports::Summarize(r);
}

}  // namespace cylpose::testing
