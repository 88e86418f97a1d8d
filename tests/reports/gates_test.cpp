#include "reports/gates.h"

#include <array>
#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "tests/support/estimates.h"
#include "tests/support/summaries.h"

namespace cylpose::reports {
namespace {
using ::testing::HasSubstr;

TEST(Gates, CompareTheNamedMetricAndRejectUnknownOnes) {
  MethodResults r;
  r.Add({0, 0, 0}, testing::PaperEstimate(1, 0, 0, 10));
  const std::map<std::string, MethodSummary> s = {{"proposed", Summarize(r)}};
  const auto results = EvaluateGates({{"tight", "proposed", "q1.mae_deg", "<", 0.5, {}},
                                      {"loose", "proposed", "all.max_abs_deg", "<=", 1, {}},
                                      {"speed", "proposed", "frames_per_second", ">=", 50, {}}},
                                     s);
  ASSERT_EQ(results.size(), 3u);
  EXPECT_FALSE(results[0].passed);
  EXPECT_DOUBLE_EQ(results[0].value, 1.0);
  EXPECT_TRUE(results[1].passed);
  EXPECT_TRUE(results[2].passed);  // 100 frames/s
  EXPECT_THROW(EvaluateGates({{"g", "proposed", "q4.mae_deg", "<", 1, {}}}, s), InputError);
  EXPECT_THROW(EvaluateGates({{"g", "original", "q1.mae_deg", "<", 1, {}}}, s), InputError);
}

// Each comparison at, just below and just above its threshold: a strict comparison read as a
// loose one (or the other way, or a direction swapped) changes one of these 12 verdicts.
TEST(Gates, EachComparisonAtItsThresholdAndBesideIt) {
  MethodResults r;
  r.Add({0, 0, 0}, testing::PaperEstimate(1, 0, 0, 10));  // q1 error 1 deg
  const std::map<std::string, MethodSummary> s = {{"m", Summarize(r)}};
  const std::map<std::string, std::array<bool, 3>> expected = {
      // passes with the threshold at 1 - 1e-9, 1, 1 + 1e-9
      {"<", {false, false, true}},
      {"<=", {false, true, true}},
      {">", {true, false, false}},
      {">=", {true, true, false}}};
  for (const auto& [op, verdicts] : expected) {
    const double thresholds[3] = {1 - 1e-9, 1, 1 + 1e-9};
    for (int k = 0; k < 3; ++k) {
      const auto result = EvaluateGates({{"g", "m", "q1.mae_deg", op, thresholds[k], {}}}, s);
      EXPECT_DOUBLE_EQ(result[0].value, 1.0);
      EXPECT_EQ(result[0].passed, verdicts[k]) << "1 " << op << " " << thresholds[k];
    }
  }
}

// The defect this guards: a method that measured nothing passed "all.mae_deg <= 0.5" (its MAE
// was written as 0). A statistic over nothing is NaN and fails every comparison.
TEST(Gates, AStatisticOverNothingFailsWhicheverWayItPoints) {
  const std::map<std::string, MethodSummary> s = {{"m", testing::BlindSummary(4)}};
  for (const char* op : {"<=", "<", ">=", ">"}) {
    for (const char* metric : {"all.mae_deg", "q2.std_deg", "q1.p95_abs_deg", "all.mean_deg"}) {
      const auto r = EvaluateGates({{"g", "m", metric, op, 0.5, {}}}, s);
      EXPECT_FALSE(r[0].passed) << metric << " " << op;
      EXPECT_TRUE(std::isnan(r[0].value));
      EXPECT_EQ(r[0].scored, 0);
      EXPECT_THAT(GateLine(r[0]), HasSubstr("FAIL g: m " + std::string(metric) + " = none"));
      EXPECT_THAT(GateLine(r[0]), HasSubstr("nothing measured"));
    }
  }
  // Speed over no frame: no number either.
  EXPECT_FALSE(EvaluateGates({{"g", "m", "frames_per_second", ">=", 0, {}}},
                             {{"m", Summarize(MethodResults{})}})[0]
                   .passed);
}

// Counts over nothing are 0, not missing: "unmeasurable <= 0" fails on a blind method, and
// "over_5_deg <= 0" passes but says that it counted no estimate.
TEST(Gates, ACountOverNothingIsZeroAndSaysHowManyItCounted) {
  const std::map<std::string, MethodSummary> s = {{"m", testing::BlindSummary(4)}};
  const auto r = EvaluateGates({{"gross", "m", "all.over_5_deg", "<=", 0, {}},
                                {"coverage", "m", "all.unmeasurable", "<=", 0, {}},
                                {"some", "m", "all.measured", ">", 0, {}}},
                               s);
  EXPECT_TRUE(r[0].passed);
  EXPECT_EQ(r[0].value, 0);
  EXPECT_THAT(GateLine(r[0]), HasSubstr("(over 0 estimates)"));
  EXPECT_FALSE(r[1].passed);
  EXPECT_EQ(r[1].value, 12);
  EXPECT_FALSE(r[2].passed);
}

TEST(IsMetric, KnowsTheWristOnlyForSixJoints) {
  EXPECT_TRUE(IsMetric("q3.mae_deg", 3));
  EXPECT_TRUE(IsMetric("all.over_5_deg", 3));
  EXPECT_TRUE(IsMetric("frames_per_second", 3));
  EXPECT_FALSE(IsMetric("q4.mae_deg", 3));
  EXPECT_FALSE(IsMetric("wrist.mae_deg", 3));
  EXPECT_TRUE(IsMetric("q6.mae_deg", 6));
  EXPECT_TRUE(IsMetric("wrist.mae_deg", 6));
  EXPECT_FALSE(IsMetric("q7.mae_deg", 6));
  EXPECT_FALSE(IsMetric("all.mae", 3));
  EXPECT_FALSE(IsMetric("q1", 3));
}

}  // namespace
}  // namespace cylpose::reports
