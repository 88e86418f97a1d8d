#pragma once
// A scenario's occlusion targets made concrete before any frame is rendered: for every frame with
// a target, the occluders simulator::DrawOcclusion keeps, so that render and evaluate put the
// same occluders in the same frame, and a band out of reach stops the run before anything is
// written.

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "robots/kinematic_model.h"
#include "scenarios/scenario.h"
#include "simulator/occluder.h"

namespace cylpose::harness {

class OcclusionPlan {
 public:
  struct Frame {
    int target{-1};  // the target met, an index into Scenario::occlusion; -1: no target
    int skipped{0};  // targets passed before it, out of reach (unreachable: next)
    int draws{0};    // over every target tried
    int exact_checks{0};
    double visible_fraction{0};
    double occluded_fraction{0};
  };

  // The plan of frames [0, num_frames) on `threads` workers (one Simulator each); the occluders
  // do not depend on the thread count. A target not met in a frame within its max_tries draws
  // is an InputError naming the target's band (the lowest such frame). Stops early, the plan
  // unfinished, on SIGINT or SIGTERM (harness/interrupt.h): the caller checks InterruptSignal().
  OcclusionPlan(const scenarios::Scenario& scenario, const robots::KinematicModel& model,
                int num_frames, int threads);

  // The occluders of a frame: the scenario's (OccludersAt) and the drawn ones.
  std::vector<simulator::Occluder> OccludersAt(int frame) const;
  bool empty() const { return frames_.empty(); }
  const std::vector<Frame>& frames() const { return frames_; }

  // occlusion.json: per target the frames that met it (and of them, those that came from another
  // target out of their reach), draws, acceptance rate (frames over draws) and the achieved
  // measure's range and histogram (ten bins over the band), then every frame's record.
  std::string Json() const;
  // One line per target for the terminal, then the draws over all and the time the plan took.
  std::string Summary() const;

 private:
  // One target's frames, as occlusion.json and the terminal give them.
  struct TargetStats {
    int frames{0}, passed{0};  // passed: of the frames, those that came from another target
    long long draws{0}, exact{0};
    double lo{std::numeric_limits<double>::infinity()};
    double hi{-std::numeric_limits<double>::infinity()};
    double sum{0};
    std::vector<int> histogram = std::vector<int>(10, 0);
  };
  std::vector<TargetStats> Stats() const;

  const scenarios::Scenario* scenario_;
  std::vector<Frame> frames_;  // empty without targets
  std::vector<std::vector<simulator::Occluder>> occluders_;
  double seconds_{0};  // wall time of the planning (the terminal's, never occlusion.json's)
  int threads_{1};
};

}  // namespace cylpose::harness
