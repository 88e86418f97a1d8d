#include "reports/report_markdown.h"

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

TEST(ReportMarkdown, WritesADashForAStatisticOverNothing) {
  const std::map<std::string, MethodSummary> s = {{"original", testing::BlindSummary(2)},
                                                  {"proposed", testing::BlindSummary(2)}};
  const std::string md = ReportMarkdown("x", 2, s, {});
  EXPECT_THAT(md, HasSubstr("## proposed (200.0 frames/s, median 5.0 ms per frame)"));
  EXPECT_THAT(md, HasSubstr("| all | - | - | - | - | - | - | 0 | 0 | 6 |"));
  EXPECT_THAT(md, HasSubstr("| MAE reduction | - % | 27.97 % |"));
  EXPECT_EQ(md.find("nan"), std::string::npos);
}

TEST(ComparisonLine, PutsTheReductionsBesideThePapers) {
  MethodResults a, b;
  a.Add({0, 0, 0}, testing::PaperEstimate(2, 0, 0, 10));
  a.Add({0, 0, 0}, testing::PaperEstimate(-2, 0, 0, 10));
  b.Add({0, 0, 0}, testing::PaperEstimate(1, 0, 0, 20));
  b.Add({0, 0, 0}, testing::PaperEstimate(-1, 0, 0, 20));
  EXPECT_EQ(ComparisonLine({{"proposed", Summarize(b)}}), "");
  // MAE 4/6 -> 2/6; std over {2, 0, 0, -2, 0, 0}: sqrt(8/5) -> sqrt(2/5).
  EXPECT_EQ(ComparisonLine({{"original", Summarize(a)}, {"proposed", Summarize(b)}}),
            "proposed vs original: MAE 0.667 -> 0.333 deg (50.00 % reduction; paper 27.97 %), "
            "std 1.265 -> 0.632 deg (50.00 % reduction; paper 54.21 %)");
}

}  // namespace
}  // namespace cylpose::reports
