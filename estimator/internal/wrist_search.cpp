#include <algorithm>
#include <utility>

#include "core/units.h"
#include "estimator/internal/model_fit_geometry.h"
#include "estimator/internal/pcl_stages.h"

namespace cylpose::estimator::model_fit {

void FitGeometry::NearWrist(const std::vector<FitPoint>& points, const Eigen::VectorXd& q,
                            std::vector<FitPoint>* near) const {
  std::vector<Eigen::Vector3d> axis, origin;
  model_.JointAxes(model_.LinkPoses(q), &axis, &origin);
  near->clear();
  for (const FitPoint& p : points) {
    if (p.paint == kUnpainted && (p.p_B - origin[4]).norm() < wrist_radius_m_) near->push_back(p);
  }
}

double FitGeometry::WristCost(const std::vector<FitPoint>& near, const Eigen::VectorXd& q) const {
  const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(model_.LinkPoses(q));
  double cost = 0;
  Eigen::Vector3d n_G;
  for (const FitPoint& p : near) {
    double d = 0;
    const int v = Nearest(wrist_visuals_, X_GB, p.p_B, &d);
    Distance(v, X_GB, p.p_B, &n_G);
    const double e = d / NormalSigma(p.p_B, p.eye_B, X_GB[v].linear().transpose() * n_G);
    cost += std::min(e * e, 9.0);
  }
  return cost;
}

std::vector<Eigen::VectorXd> FitGeometry::SearchWrist(const std::vector<FitPoint>& near,
                                                      const Eigen::VectorXd& q, int count) const {
  if (static_cast<int>(near.size()) < options_.min_informative_points) return {q};
  const double cap = options_.gates_m.front();
  const int n4 = options_.wrist_steps, n5 = std::max(1, options_.wrist_steps / 2);
  std::vector<double> cost(n4 * n5, 0.0);
  // The grid needs only the coarse shape of the cost: 64 of the points give it.
  const size_t stride = ThinningStride(near.size(), 64);
  auto cell = [&](int a, int b) {
    Eigen::VectorXd c = q;
    c[3] = -kPi + 2 * kPi * a / n4;
    c[4] = -kPi + 2 * kPi * b / n5;
    return Clamp(c);
  };
  for (int a = 0; a < n4; ++a) {
    for (int b = 0; b < n5; ++b) {
      const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(model_.LinkPoses(cell(a, b)));
      double sum = 0;
      for (size_t i = 0; i < near.size(); i += stride) {
        // Bounded by the cap: a visual whose box is beyond it is not sampled (d = cap then).
        double d = 0;
        Nearest(wrist_visuals_, X_GB, near[i].p_B, &d, cap);
        sum += d * d;
      }
      cost[a * n5 + b] = sum;
    }
  }
  std::vector<std::pair<double, int>> minima;
  for (int a = 0; a < n4; ++a) {
    for (int b = 0; b < n5; ++b) {
      bool lowest = true;
      for (int da = -1; da <= 1 && lowest; ++da) {
        for (int db = -1; db <= 1 && lowest; ++db) {
          if (da == 0 && db == 0) continue;
          const int k = ((a + da + n4) % n4) * n5 + (b + db + n5) % n5;
          lowest = cost[a * n5 + b] < cost[k] || (cost[a * n5 + b] == cost[k] && a * n5 + b < k);
        }
      }
      if (lowest) minima.push_back({cost[a * n5 + b], a * n5 + b});
    }
  }
  std::sort(minima.begin(), minima.end());
  std::vector<Eigen::VectorXd> starts;
  for (size_t m = 0; m < minima.size() && static_cast<int>(starts.size()) < count; ++m) {
    starts.push_back(cell(minima[m].second / n5, minima[m].second % n5));
  }
  return starts;
}

Eigen::VectorXd FitGeometry::ChooseWrist(const std::vector<Eigen::VectorXd>& starts, Workspace* w,
                                         bool* ambiguous) const {
  *ambiguous = false;
  if (starts.size() < 2) return starts.front();
  const std::vector<FitPoint>& near = w->near;  // Fit writes only the pairing buffers
  std::array<bool, kJoints> wrist{};
  wrist[3] = wrist[4] = true;
  std::vector<std::pair<double, Eigen::VectorXd>> fits;
  for (const Eigen::VectorXd& start : starts) {
    const Eigen::VectorXd q = Fit(near, start, w, &wrist, Gates::kAll, /*cameras=*/false).q_rad;
    fits.push_back({WristCost(near, q), q});
  }
  std::sort(fits.begin(), fits.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  const Eigen::VectorXd& best = fits.front().second;
  for (size_t k = 1; k < fits.size(); ++k) {
    const Eigen::VectorXd& alt = fits[k].second;
    const double apart =
        std::max(std::abs(WrapRad(alt[3] - best[3])), std::abs(WrapRad(alt[4] - best[4])));
    if (fits[k].first <= options_.wrist_ambiguity_ratio * fits.front().first &&
        RadToDeg(apart) > options_.wrist_ambiguity_deg) {
      *ambiguous = true;
    }
  }
  return best;
}

}  // namespace cylpose::estimator::model_fit
