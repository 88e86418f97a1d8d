#include "reports/plots.h"

#include <cmath>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "tests/support/estimates.h"
#include "tests/support/temp_dir.h"

namespace cylpose::reports {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TestDir;

TEST(Plots, TheScriptDrawsEveryPlotAndCountsWhatFallsOutside) {
  std::vector<ErrorRow> rows;
  // q1 swept over 10 frames with errors of 0.1; one gross failure of 90 degrees at frame 9.
  for (int f = 0; f < 10; ++f) {
    rows.push_back(MakeErrorRow(f, "proposed", {f * 10.0, -90, 0},
                                testing::MeasuredAndCompensated(f * 10.0 - 0.1, -90.1, 0.1, 5),
                                100 * f, 1));
  }
  rows.back().estimate.q_deg[0] = 0;  // truth 90
  std::vector<Plot> plots;
  const std::string script = PlotScript("/out", rows, &plots);
  ASSERT_EQ(plots.size(), 5u);
  for (const Plot& p : plots) EXPECT_THAT(script, HasSubstr("'/out/" + p.file + ".tmp'"));
  // 1.5 x the 99th percentile of |e| (0.1 for 29 of 30 estimates): the 90 is left out, counted.
  EXPECT_THAT(plots[0].caption, HasSubstr("(frames of its sweep); 1 points beyond +-0.2 deg"));
  EXPECT_THAT(plots[3].caption, HasSubstr("1 estimates beyond +-0.2 deg"));
  EXPECT_THAT(script, HasSubstr("set arrow 1 from 500"));
}

// gnuplot's enhanced text would print model_fit as "model" with a subscript "f".
TEST(Plots, NamesPrintAsWritten) {
  const std::vector<ErrorRow> rows = {MakeErrorRow(
      0, "model_fit", {0, -90, 0}, testing::MeasuredAndCompensated(0.1, -90, 0, 5), 100, 0)};
  std::vector<Plot> plots;
  const std::string script = PlotScript("/out", rows, &plots);
  EXPECT_THAT(script, HasSubstr("set terminal pngcairo noenhanced"));
  EXPECT_THAT(script, HasSubstr("title 'model_fit'"));
}

}  // namespace
}  // namespace cylpose::reports
