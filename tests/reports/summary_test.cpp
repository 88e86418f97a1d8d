#include "reports/summary.h"

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace cylpose::reports {
namespace {

JointEstimate Estimate(double q1, double q2, double q3, double ms,
                       JointStatus s1 = JointStatus::kMeasured) {
  JointEstimate e;
  // Element by element: a braced list of three would set q4-q6 to 0 and "measured".
  e.q_deg[0] = q1;
  e.q_deg[1] = q2;
  e.q_deg[2] = q3;
  e.status[0] = s1;
  e.status[1] = e.status[2] = JointStatus::kMeasured;
  if (s1 == JointStatus::kUnmeasurable) e.q_deg[0] = std::nan("");
  e.times.total_ms = ms;
  return e;
}

TEST(Summarize, PoolsJointsAndTimesTheEstimator) {
  MethodResults r;
  r.Add({0, -90, 0}, Estimate(1, -90, 0, 10));
  r.Add({10, -80, 5}, Estimate(8, -81, 5, 30));
  r.Add({20, -70, 10}, Estimate(0, -70, 11, 20, JointStatus::kUnmeasurable));
  const MethodSummary s = Summarize(r);
  EXPECT_EQ(s.joints[0].scored(), 2);
  EXPECT_EQ(s.joints[0].unmeasurable, 1);
  EXPECT_DOUBLE_EQ(s.joints[0].mae_deg, 1.5);  // |0 - 1|, |10 - 8|
  EXPECT_EQ(s.all.scored(), 8);
  // Pooled errors: q1 {-1, 2}, q2 {0, 1, 0}, q3 {0, 0, -1}: |e| sums to 5 over 8.
  EXPECT_DOUBLE_EQ(s.all.mae_deg, 5.0 / 8);
  EXPECT_DOUBLE_EQ(s.ms_per_frame_median, 20);
  EXPECT_DOUBLE_EQ(s.frames_per_second, 1000.0 * 3 / 60);
}

TEST(Gates, CompareTheNamedMetricAndRejectUnknownOnes) {
  MethodResults r;
  r.Add({0, 0, 0}, Estimate(1, 0, 0, 10));
  const std::map<std::string, MethodSummary> s = {{"proposed", Summarize(r)}};
  const auto results = EvaluateGates({{"tight", "proposed", "q1.mae_deg", "<", 0.5},
                                      {"loose", "proposed", "all.max_abs_deg", "<=", 1},
                                      {"speed", "proposed", "frames_per_second", ">=", 50}},
                                     s);
  ASSERT_EQ(results.size(), 3u);
  EXPECT_FALSE(results[0].passed);
  EXPECT_DOUBLE_EQ(results[0].value, 1.0);
  EXPECT_TRUE(results[1].passed);
  EXPECT_TRUE(results[2].passed);  // 100 frames/s
  EXPECT_THROW(EvaluateGates({{"g", "proposed", "q4.mae_deg", "<", 1}}, s), InputError);
  EXPECT_THROW(EvaluateGates({{"g", "original", "q1.mae_deg", "<", 1}}, s), InputError);
}

TEST(SummaryJson, HasTheContractsKeysAndTheComparison) {
  MethodResults a, b;
  a.Add({0, 0, 0}, Estimate(2, 0, 0, 10));
  a.Add({0, 0, 0}, Estimate(-2, 0, 0, 10));
  b.Add({0, 0, 0}, Estimate(1, 0, 0, 20));
  b.Add({0, 0, 0}, Estimate(-1, 0, 0, 20));
  const std::map<std::string, MethodSummary> s = {{"original", Summarize(a)},
                                                  {"proposed", Summarize(b)}};
  const auto j = nlohmann::json::parse(SummaryJson("x", 2, s, {}));
  EXPECT_EQ(j["scenario"], "x");
  EXPECT_EQ(j["frames"], 2);
  for (const char* m : {"original", "proposed"}) {
    for (const char* q : {"q1", "q2", "q3"}) {
      for (const char* k : {"mean_deg", "mae_deg", "std_deg", "rmse_deg", "max_abs_deg",
                            "p95_abs_deg", "measured", "compensated", "unmeasurable"}) {
        EXPECT_TRUE(j["methods"][m]["joints"][q].contains(k)) << m << " " << q << " " << k;
        EXPECT_TRUE(j["methods"][m]["all"].contains(k));
      }
    }
    EXPECT_TRUE(j["methods"][m].contains("frames_per_second"));
    EXPECT_TRUE(j["methods"][m].contains("ms_per_frame_median"));
  }
  // Pooled MAE 4/6 vs 2/6: a 50 % reduction; std likewise.
  EXPECT_DOUBLE_EQ(j["comparison"]["mae_reduction_pct"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(j["comparison"]["std_reduction_pct"].get<double>(), 50.0);
  EXPECT_EQ(j["comparison"]["paper_mae_reduction_pct"], 27.97);
  EXPECT_EQ(j["comparison"]["paper_std_reduction_pct"], 54.21);
  EXPECT_TRUE(j["gates"].is_array());
  EXPECT_EQ(j["passed"], true);
}

}  // namespace
}  // namespace cylpose::reports
