#pragma once
// summary.json (DESIGN.md section 5): every method's statistics (null over nothing), the paper's
// comparison and the gates.

#include <map>
#include <string>
#include <vector>

#include "reports/bootstrap.h"
#include "reports/by_occlusion.h"
#include "reports/gates.h"
#include "reports/shard.h"
#include "reports/summary.h"

namespace cylpose::reports {

// q4-q6 and "wrist" only for methods of six joints; the comparison of "original" (baseline)
// and "proposed" when both ran; "shard": {"index", "count"} when `shard` is one of several, and
// "implementation" (fast or pcl_reference) when given; "run", last, the run's description
// (a JSON object, reports/run_identity.h) when given. The comparison's intervals
// (mae_reduction_pct_ci95, std_reduction_pct_ci95: [low, high], null where none) are
// `intervals` (reports/bootstrap.h). "by_occlusion" (reports/by_occlusion.h) when given: per
// method, per link, the bins of its visible fraction, each with its frames and per joint (and
// q1-q3 pooled as "all") mae_deg, std_deg, scored, unmeasurable, measured_share, over_5_deg.
std::string SummaryJson(const std::string& scenario, int frames,
                        const std::map<std::string, MethodSummary>& summaries,
                        const std::vector<GateResult>& gates, const Shard& shard = {},
                        const std::string& implementation = "", const std::string& run = "",
                        const ReductionIntervals& intervals = {},
                        const std::map<std::string, std::vector<LinkOcclusion>>& by_occlusion = {});

}  // namespace cylpose::reports
