#include "harness/scenario_frames.h"

#include <algorithm>

#include "core/error.h"
#include "core/units.h"

namespace cylpose::harness {

simulator::SimulatorOptions SimulatorOptionsFor(const scenarios::Scenario& scenario, int threads) {
  if (threads < 1) throw InputError("--threads", "", "must be >= 1");
  simulator::SimulatorOptions options;
  options.scene = scenario.scene;
  options.calibration_error = scenario.calibration_error;
  options.seed = scenario.seed;
  options.threads = threads;
  return options;
}

int FramesToRun(const scenarios::Scenario& scenario, int max_frames) {
  return max_frames > 0 ? std::min(max_frames, scenario.num_frames()) : scenario.num_frames();
}

JointDeg TruthDeg(const simulator::RenderedFrame& frame) {
  JointDeg truth = kNoJointDeg;
  for (int j = 0; j < kMaxJoints && j < frame.truth.q_rad.size(); ++j) {
    truth[j] = RadToDeg(frame.truth.q_rad[j]);
  }
  return truth;
}

}  // namespace cylpose::harness
