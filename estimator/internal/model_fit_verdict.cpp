#include <algorithm>
#include <cstdio>
#include <string>

#include "core/units.h"
#include "estimator/internal/model_fit_geometry.h"

namespace cylpose::estimator::model_fit {

Verdict FitGeometry::Judge(const std::vector<FitPoint>& points, const FitResult& fit,
                           Workspace* w) const {
  JointEstimate out;
  out.num_joints = kJoints;
  const Residuals& r = w->r;
  const int n = static_cast<int>(w->p_B.size());
  // A fit that leaves many of a paint's points off its link has found the wrong posture (a
  // start too far off, which the covariance cannot tell): nothing is measured.
  std::array<int, 4> collected{};
  for (const FitPoint& p : points) ++collected[p.paint];
  for (int paint = 0; paint < kUnpainted; ++paint) {
    if (collected[paint] < options_.min_informative_points ||
        w->paired[paint] >= options_.min_paired_fraction * collected[paint]) {
      continue;
    }
    const char* names[3] = {"blue", "red", "green"};
    char text[160];
    std::snprintf(text, sizeof text,
                  "the fit pairs %d of %d %s points with their link (at least %.0f %% needed)",
                  w->paired[paint], collected[paint], names[paint],
                  100 * options_.min_paired_fraction);
    out.note = text;
    return {out, true};
  }
  // The distances, in noise sigmas, spread as the noise model says when the model explains
  // the cloud; much wider, the views disagree (a calibration error) or the model is not the
  // robot, and positions through the chain would turn that into angle errors of degrees.
  if (n > 0) {
    std::vector<double>& e = w->scratch;
    e.resize(n);
    for (int i = 0; i < n; ++i) e[i] = std::abs(r.d[i] / r.sigma[i]);
    std::nth_element(e.begin(), e.begin() + n / 2, e.end());
    const double spread = 1.4826 * e[n / 2];
    if (spread > options_.max_spread_sigmas) {
      char text[160];
      std::snprintf(text, sizeof text,
                    "the points lie %.2f noise sigmas from the model (robust spread; at most "
                    "%.2f): the views disagree with each other or with the model",
                    spread, options_.max_spread_sigmas);
      out.note = text;
      return {out, true};
    }
  }
  for (int j = 0; j < kJoints; ++j) {
    const double sigma_deg = RadToDeg(fit.sigma_rad[j]);
    if (fit.informative[j] >= options_.min_informative_points &&
        sigma_deg <= options_.max_sigma_deg) {
      out.q_deg[j] = RadToDeg(fit.q_rad[j]);
      out.sigma_deg[j] = sigma_deg;
      out.status[j] = JointStatus::kMeasured;
      continue;
    }
    if (!out.note.empty()) out.note += "; ";
    out.note += "q" + std::to_string(j + 1) + ": ";
    if (fit.informative[j] < options_.min_informative_points) {
      out.note += std::to_string(fit.informative[j]) + " points move with it";
    } else {
      char text[64];
      std::snprintf(text, sizeof text, "sigma %.2g deg", sigma_deg);
      out.note += text;
    }
  }
  return {out, false};
}

}  // namespace cylpose::estimator::model_fit
