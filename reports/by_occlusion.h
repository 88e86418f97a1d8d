#pragma once
// Accuracy against occlusion (the paper's Fig 9, q1 against link 2's points, generalised): each
// method's joints scored within bins of each paper link's visible fraction (errors.csv's
// link<N>_visible_fraction), so that how a method degrades as any link is hidden is one table
// (summary.json's "by_occlusion") and one plot per link (report.md).

#include <map>
#include <string>
#include <vector>

#include "reports/csv.h"
#include "reports/scoring.h"

namespace cylpose::reports {

struct OcclusionBin {
  double lo{0}, hi{0};  // visible fraction in [lo, hi); the last bin includes 1
  int frames{0};
  std::vector<ErrorStats> joints;  // q1 .. q<num_joints> of the method
  ErrorStats all;                  // q1-q3 pooled (the paper's joints)
};

struct LinkOcclusion {
  int link{0};  // paper link number, 1-8
  std::vector<OcclusionBin> bins;
};

// Per method (in name order), per paper link whose fraction some row of that method knows (in
// link order), `num_bins` bins of equal width over [0, 1]. Rows without fractions add nothing;
// an empty map when no row has any.
std::map<std::string, std::vector<LinkOcclusion>> ByOcclusion(const std::vector<ErrorRow>& rows,
                                                              int num_bins = 10);

}  // namespace cylpose::reports
