#pragma once
// report.md: the per-joint tables of every method ("-" for a statistic over nothing), the
// comparison beside the paper's figures, the gates, and the figures (PNG files in the same
// folder) embedded.

#include <map>
#include <string>
#include <vector>

#include "reports/gates.h"
#include "reports/plots.h"
#include "reports/summary.h"

namespace cylpose::reports {

std::string ReportMarkdown(const std::string& scenario, int frames,
                           const std::map<std::string, MethodSummary>& summaries,
                           const std::vector<GateResult>& gates,
                           const std::vector<Plot>& figures = {});

// One line for the terminal: proposed against original beside the paper's reductions; empty
// unless both ran.
std::string ComparisonLine(const std::map<std::string, MethodSummary>& summaries);

}  // namespace cylpose::reports
