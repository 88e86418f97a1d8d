#include "reports/by_occlusion.h"

#include <algorithm>
#include <cmath>

#include "reports/summary.h"

namespace cylpose::reports {

std::map<std::string, std::vector<LinkOcclusion>> ByOcclusion(const std::vector<ErrorRow>& rows,
                                                              int num_bins) {
  std::map<std::string, std::vector<LinkOcclusion>> out;
  std::map<std::string, std::vector<const ErrorRow*>> by_method;
  for (const ErrorRow& r : rows) by_method[r.method].push_back(&r);
  for (const auto& [method, method_rows] : by_method) {
    for (int link = 1; link <= kNumPaperLinks; ++link) {
      std::vector<MethodResults> bins(num_bins);
      bool known = false;
      for (const ErrorRow* r : method_rows) {
        const double v = r->visible_fraction[link];
        if (!std::isfinite(v)) continue;
        known = true;
        const int b = std::clamp(static_cast<int>(std::floor(v * num_bins)), 0, num_bins - 1);
        bins[b].Add(r->truth_deg, r->estimate);
      }
      if (!known) continue;
      LinkOcclusion l;
      l.link = link;
      for (int b = 0; b < num_bins; ++b) {
        OcclusionBin bin;
        bin.lo = static_cast<double>(b) / num_bins;
        bin.hi = static_cast<double>(b + 1) / num_bins;
        bin.frames = static_cast<int>(bins[b].ms.size());
        const MethodSummary s = Summarize(bins[b]);
        // A bin without rows has no estimate to size it: the method's joints from any row.
        const int joints = bin.frames > 0 ? s.num_joints : method_rows.front()->estimate.num_joints;
        bin.joints.assign(s.joints.begin(), s.joints.begin() + joints);
        bin.all = s.all;
        l.bins.push_back(bin);
      }
      out[method].push_back(l);
    }
  }
  return out;
}

}  // namespace cylpose::reports
