#include "reports/summary_json.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "tests/support/estimates.h"
#include "tests/support/summaries.h"

namespace cylpose::reports {
namespace {

TEST(SummaryJson, HasTheContractsKeysAndTheComparison) {
  MethodResults a, b;
  a.Add({0, 0, 0}, testing::PaperEstimate(2, 0, 0, 10));
  a.Add({0, 0, 0}, testing::PaperEstimate(-2, 0, 0, 10));
  b.Add({0, 0, 0}, testing::PaperEstimate(1, 0, 0, 20));
  b.Add({0, 0, 0}, testing::PaperEstimate(-1, 0, 0, 20));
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

TEST(SummaryJson, AStatisticOverNothingIsNull) {
  const std::map<std::string, MethodSummary> s = {{"original", testing::BlindSummary(2)},
                                                  {"proposed", testing::BlindSummary(2)}};
  const auto gates = EvaluateGates({{"g", "proposed", "all.mae_deg", "<=", 1, {}}}, s);
  const auto j = nlohmann::json::parse(SummaryJson("x", 2, s, gates));
  const auto& all = j["methods"]["proposed"]["all"];
  for (const char* k : {"mean_deg", "mae_deg", "std_deg", "rmse_deg", "max_abs_deg", "p95_abs_deg"})
    EXPECT_TRUE(all[k].is_null()) << k;
  EXPECT_EQ(all["measured"], 0);
  EXPECT_EQ(all["compensated"], 0);
  EXPECT_EQ(all["unmeasurable"], 6);
  EXPECT_TRUE(j["comparison"]["mae_reduction_pct"].is_null());
  // No interval given (nothing to resample): [null, null], not a made-up range.
  ASSERT_EQ(j["comparison"]["mae_reduction_pct_ci95"].size(), 2u);
  EXPECT_TRUE(j["comparison"]["mae_reduction_pct_ci95"][0].is_null());
  EXPECT_TRUE(j["comparison"]["std_reduction_pct_ci95"][1].is_null());
  EXPECT_TRUE(j["gates"][0]["value"].is_null());
  EXPECT_EQ(j["gates"][0]["passed"], false);
  EXPECT_EQ(j["passed"], false);
}

}  // namespace
}  // namespace cylpose::reports
