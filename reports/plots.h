#pragma once
// The evaluation's plots, drawn by gnuplot (pngcairo) from a generated script:
//   error_vs_q1.png .. error_vs_q3.png  signed error of each joint against its true angle, one
//                                       series per method (the paper's Figs 13-15; frames of
//                                       that joint's sweep when the scenario sweeps it)
//   error_histogram.png                 signed error pooled over q1-q3, per method
//   error_vs_link2_points.png           |q1 error| against link 2's visible points, with the
//                                       500-point compensation threshold (the paper's Fig 9)
//   error_vs_link<N>_visibility.png     per paper link whose visible fraction the rows know:
//                                       each method's q1-q3 MAE and share answered in bins of
//                                       it (reports/by_occlusion.h)

#include <filesystem>
#include <string>
#include <vector>

#include "reports/csv.h"

namespace cylpose::reports {

struct Plot {
  std::string file;     // PNG file name inside the folder
  std::string caption;  // one line for report.md
};

// The gnuplot script that draws the plots of `rows` into `dir` (file names as above), and what
// each shows (all of them, whatever the part). Pure: the data is inline, so the script alone
// redraws them. Of `parts` scripts, part k draws plots k, k + parts, ... with the settings the
// whole script gives each: together they draw the same files, byte for byte.
std::string PlotScript(const std::filesystem::path& dir, const std::vector<ErrorRow>& rows,
                       std::vector<Plot>* plots, int part = 0, int parts = 1);

// Runs the script through `gnuplot` (each PNG written under a temporary name, then renamed), in
// up to `processes` parts at once. Returns the plots drawn; when gnuplot is missing or fails,
// says so on stderr and returns none: plots are a convenience, the figures are in summary.json.
std::vector<Plot> DrawPlots(const std::filesystem::path& dir, const std::vector<ErrorRow>& rows,
                            int processes = 1);

}  // namespace cylpose::reports
