#include "reports/scoring.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cylpose::reports {

double WrapDeg(double x) {
  double y = std::fmod(x, 360.0);  // (-360, 360)
  if (y <= -180.0) y += 360.0;
  if (y > 180.0) y -= 360.0;
  return y;
}

ErrorStats ScoreJoint(const std::vector<double>& truth, const std::vector<double>& estimate,
                      const std::vector<JointStatus>& status) {
  if (truth.size() != estimate.size() || truth.size() != status.size()) {
    throw std::invalid_argument("ScoreJoint: truth, estimate and status differ in length");
  }
  ErrorStats s;
  std::vector<double> errors;
  for (size_t i = 0; i < truth.size(); ++i) {
    switch (status[i]) {
      case JointStatus::kUnmeasurable:
        ++s.unmeasurable;
        continue;
      case JointStatus::kMeasured:
        ++s.measured;
        break;
      case JointStatus::kCompensated:
        ++s.compensated;
        break;
    }
    errors.push_back(WrapDeg(truth[i] - estimate[i]));
  }
  const double n = static_cast<double>(errors.size());
  if (errors.empty()) return s;
  double sum = 0, sum_abs = 0, sum_sq = 0, max_abs = 0;
  for (double e : errors) {
    sum += e;
    sum_abs += std::abs(e);
    sum_sq += e * e;
    max_abs = std::max(max_abs, std::abs(e));
    if (std::abs(e) > 5) ++s.over_5_deg;
  }
  s.max_abs_deg = max_abs;
  s.mean_deg = sum / n;
  s.mae_deg = sum_abs / n;
  s.rmse_deg = std::sqrt(sum_sq / n);
  if (errors.size() >= 2) {
    double ss = 0;
    for (double e : errors) ss += (e - s.mean_deg) * (e - s.mean_deg);
    s.std_deg = std::sqrt(ss / (n - 1));
  }
  std::vector<double> abs_errors(errors.size());
  std::transform(errors.begin(), errors.end(), abs_errors.begin(),
                 [](double e) { return std::abs(e); });
  std::sort(abs_errors.begin(), abs_errors.end());
  const double rank = 0.95 * (n - 1);
  const size_t lo = static_cast<size_t>(std::floor(rank));
  const size_t hi = std::min(lo + 1, abs_errors.size() - 1);
  s.p95_abs_deg =
      abs_errors[lo] + (rank - static_cast<double>(lo)) * (abs_errors[hi] - abs_errors[lo]);
  return s;
}

double ReductionPct(double baseline, double candidate) {
  return baseline == 0 ? kNaN : 100.0 * (baseline - candidate) / baseline;
}

}  // namespace cylpose::reports
