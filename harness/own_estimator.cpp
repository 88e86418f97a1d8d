#include "harness/own_estimator.h"

#include <cctype>
#include <chrono>
#include <cmath>
#include <exception>

#include "core/error.h"

namespace cylpose::harness {

void OwnEstimator::Validate() const {
  const std::string source = "estimator '" + name + "'";
  if (name.empty()) throw InputError("estimator", "name", "must not be empty");
  for (const char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') {
      throw InputError(source, "name", "letters, digits, '_' and '-' only");
    }
  }
  for (const char* builtin : {"original", "proposed", "model_fit"}) {
    if (name == builtin) throw InputError(source, "name", "is a built-in method's");
  }
  if (num_joints != kPaperJoints && num_joints != kMaxJoints) {
    throw InputError(source, "num_joints", "must be 3 or 6");
  }
  if (!estimate) throw InputError(source, "estimate", "no function given");
}

JointEstimate EstimateWith(const OwnEstimator& own, const Observation& observation, int frame) {
  const std::string source = "estimator '" + own.name + "'";
  const std::string field = "frame " + std::to_string(frame);
  JointEstimate e;
  e.num_joints = own.num_joints;
  const auto start = std::chrono::steady_clock::now();
  JointDeg q;
  try {
    q = own.estimate(observation, frame);
  } catch (const InputError& error) {
    throw;  // already names its source (a Python estimator's bad return value)
  } catch (const std::exception& error) {
    throw InputError(source, field, std::string("threw: ") + error.what());
  } catch (...) {
    throw InputError(source, field, "threw something that is not a std::exception");
  }
  e.times.total_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  for (int j = 0; j < kMaxJoints; ++j) {
    const std::string joint = "q" + std::to_string(j + 1);
    if (std::isinf(q[j])) throw InputError(source, field, joint + " is infinite");
    if (j >= own.num_joints) {
      if (!std::isnan(q[j])) {
        throw InputError(source, field,
                         joint + " given, but the estimator estimates " +
                             std::to_string(own.num_joints) + " joints (NaN beyond them)");
      }
      continue;
    }
    if (std::isnan(q[j])) continue;
    e.q_deg[j] = q[j];
    e.status[j] = JointStatus::kMeasured;
  }
  return e;
}

}  // namespace cylpose::harness
