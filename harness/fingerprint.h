#pragma once
// What an evaluation run evaluates, as one line of JSON for its journal (harness/journal.h):
// resuming must continue the same run.

#include <string>
#include <vector>

#include "reports/shard.h"
#include "scenarios/scenario.h"

namespace cylpose::harness {

// The scenario's name, seed, frame count and postures (FNV-1a over their bytes), the methods,
// the implementation and the shard.
std::string RunFingerprint(const scenarios::Scenario& scenario, int num_frames,
                           const std::vector<std::string>& methods, const std::string& impl,
                           const reports::Shard& shard);

}  // namespace cylpose::harness
