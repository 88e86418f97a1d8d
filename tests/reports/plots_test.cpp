#include "reports/plots.h"

#include <cmath>
#include <fstream>
#include <sstream>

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

// With visible fractions a plot per link that has them, its series each method's bins: here
// link 3's, the MAE of bin 0.3-0.4 (two frames of 0.1 and 0.3 deg on q1) at 35 %.
TEST(Plots, APlotPerLinkAgainstItsVisibleFraction) {
  std::vector<ErrorRow> rows;
  for (int f = 0; f < 2; ++f) {
    PerLinkFraction fraction = NoFractions();
    fraction[3] = 0.3 + 0.05 * f;
    rows.push_back(MakeErrorRow(f, "proposed", {10, -90, 0},
                                testing::MeasuredAndCompensated(10 - 0.1 - 0.2 * f, -90, 0, 5), 0,
                                0, fraction));
  }
  std::vector<Plot> plots;
  const std::string script = PlotScript("/out", rows, &plots);
  ASSERT_EQ(plots.size(), 6u);
  EXPECT_EQ(plots[5].file, "error_vs_link3_visibility.png");
  EXPECT_THAT(plots[5].caption, HasSubstr("link 3's visible fraction"));
  // q1-q3 pooled: errors 0.1, 0, 0, 0.3, 0, 0 over 6: MAE 0.0666...; all answered.
  EXPECT_THAT(script, HasSubstr("$o3_0m << EOD\n35 0.0666666"));
  EXPECT_THAT(script, HasSubstr("$o3_0s << EOD\n35 100\n"));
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

// A part's script is the whole script without the other parts' plots' output and plot lines:
// every setting before each plot is the whole script's, and each plot is drawn by one part.
TEST(Plots, PartsDrawEachPlotOnceWithTheWholeScriptsSettings) {
  std::vector<ErrorRow> rows;
  for (int f = 0; f < 10; ++f) {
    PerLinkFraction fraction = NoFractions();
    fraction[3] = 0.1 * f;
    rows.push_back(MakeErrorRow(f, "proposed", {f * 10.0, -90, 0},
                                testing::MeasuredAndCompensated(f * 10.0 - 0.1, -90.1, 0.1, 5),
                                100 * f, 1, fraction));
  }
  std::vector<Plot> plots;
  const std::string whole = PlotScript("/out", rows, &plots);
  ASSERT_EQ(plots.size(), 6u);
  const auto lines = [](const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
  };
  const std::vector<std::string> all = lines(whole);
  for (int parts : {2, 3, 4}) {
    std::vector<int> drawn(plots.size(), 0);
    for (int part = 0; part < parts; ++part) {
      std::vector<Plot> same;
      const std::string script = PlotScript("/out", rows, &same, part, parts);
      ASSERT_EQ(same.size(), plots.size());
      // The whole script's lines, the other parts' "set output" and "plot" lines left out.
      std::vector<std::string> want;
      int plot = -1;
      bool mine = false;
      for (const std::string& line : all) {
        if (line.rfind("set output ", 0) == 0) {
          mine = ++plot % parts == part;
          if (mine) ++drawn[plot];
        }
        const bool draws = line.rfind("set output ", 0) == 0 || line.rfind("plot ", 0) == 0;
        if (!draws || mine) want.push_back(line);
      }
      EXPECT_EQ(lines(script), want) << part << " of " << parts;
    }
    EXPECT_EQ(drawn, std::vector<int>(plots.size(), 1)) << parts << " parts";
  }
}

}  // namespace
}  // namespace cylpose::reports
