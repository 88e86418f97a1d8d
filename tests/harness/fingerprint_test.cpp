#include "harness/fingerprint.h"

#include <gtest/gtest.h>

namespace cylpose::harness {
namespace {

TEST(RunFingerprint, ChangesWithWhatTheRunEvaluates) {
  scenarios::Scenario s =
      scenarios::LoadScenario(std::string(CYLPOSE_SOURCE_DIR) + "/scenarios/smoke.yaml");
  const std::vector<std::string> methods{"original", "proposed"};
  const std::string base = RunFingerprint(s, 20, methods, "fast", {});
  EXPECT_EQ(base, RunFingerprint(s, 20, methods, "fast", {}));  // a function of its inputs
  EXPECT_NE(base, RunFingerprint(s, 19, methods, "fast", {}));
  EXPECT_NE(base, RunFingerprint(s, 20, {"proposed"}, "fast", {}));
  EXPECT_NE(base, RunFingerprint(s, 20, methods, "pcl_reference", {}));
  EXPECT_NE(base, RunFingerprint(s, 20, methods, "fast", {1, 2}));
  scenarios::Scenario moved = s;
  moved.postures_rad[7][2] += 1e-9;
  EXPECT_NE(base, RunFingerprint(moved, 20, methods, "fast", {}));
  moved = s;
  moved.seed += 1;
  EXPECT_NE(base, RunFingerprint(moved, 20, methods, "fast", {}));
}

}  // namespace
}  // namespace cylpose::harness
