#pragma once
// What a run evaluates, as one JSON object (harness/fingerprint.h builds it): an evaluation's
// summary.json keeps it under "run", and resuming (harness/journal.h) and merging
// (reports/evaluation.h) compare two of them before writing anything.

#include <string>

namespace cylpose::reports {

struct JsonDifference {
  bool differs{false};
  std::string path;         // like rig.cameras[0].noise.axial_scale; empty: the whole texts
  std::string here, there;  // the two values as JSON, shortened; "nothing" where one is missing
  // "PATH is HERE, not THERE" ("the run is ..." for the whole; empty when nothing differs).
  std::string Describe() const;
};

// The first difference between two JSON texts, depth first in key order. Text that is not JSON
// differs as a whole.
JsonDifference FirstJsonDifference(const std::string& here, const std::string& there);

}  // namespace cylpose::reports
