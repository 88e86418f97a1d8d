#pragma once
// Your own estimator, evaluated by the harness beside the built-in methods and scored into the
// same errors.csv, summary.json, report.md and gates: the small public interface that
// examples/own_estimator (C++, through find_package(cylpose)) and the Python module's
// evaluate(estimator=...) plug into.

#include <functional>
#include <string>

#include "core/joint_estimate.h"
#include "core/observation.h"

namespace cylpose::harness {

struct OwnEstimator {
  // Its rows' method name: letters, digits, '_' and '-', not a built-in method's.
  std::string name;
  // q1 .. q<num_joints> are scored: 3 (the paper's joints) or 6.
  int num_joints{kPaperJoints};
  // What the estimator is, for evaluate --resume and merge, which refuse a journal or shards of
  // another run: give a version or a hash of its code and parameters.
  std::string identity;
  // One frame's q1..q6 in degrees (UR controller angles); NaN where it cannot tell (that joint
  // is unmeasurable) and beyond num_joints. Called from evaluate's worker threads, several at
  // once when threads > 1, with the frame's index. A throw, an infinite angle or an angle beyond
  // num_joints stops the evaluation: InputError("estimator <name>", "frame <f>", why).
  std::function<JointDeg(const Observation& observation, int frame)> estimate;

  // InputError naming the field.
  void Validate() const;
};

// What `own.estimate` gives for one frame, as a JointEstimate: angles measured or unmeasurable,
// times.total_ms the call's wall time. InputError as said above.
JointEstimate EstimateWith(const OwnEstimator& own, const Observation& observation, int frame);

}  // namespace cylpose::harness
