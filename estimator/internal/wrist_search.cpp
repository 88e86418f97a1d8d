#include <algorithm>
#include <limits>
#include <utility>

#include "core/units.h"
#include "estimator/internal/model_fit_blocks.h"
#include "estimator/internal/model_fit_geometry.h"
#include "estimator/internal/pcl_stages.h"

namespace cylpose::estimator::model_fit {

namespace {

// p as its camera's current correction moves it (marked corrected: camera -1).
FitPoint CorrectedPoint(FitPoint p, const Workspace& w) {
  if (p.camera >= 0 && p.camera < static_cast<int>(w.cameras.size())) {
    const Eigen::Isometry3d& T = w.cameras[p.camera].T;
    p.p_B = T * p.p_B;
    p.eye_B = T * p.eye_B;
    p.camera = -1;
  }
  return p;
}

}  // namespace

void FitGeometry::NearWrist(const Eigen::VectorXd& q, Workspace* w) const {
  std::vector<Eigen::Vector3d> axis, origin;
  model_.JointAxes(model_.LinkPoses(q), &axis, &origin);
  const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(
      model_.LinkPoses(Eigen::VectorXd::Zero(kJoints)));  // static visuals: any posture
  std::vector<FitPoint>& raw = w->near_uncorrected;
  raw.clear();
  for (size_t i = 0; i < w->unpainted.size(); ++i) {
    const FitPoint p = w->Unpainted(i);
    double d = 0;
    if ((CorrectedPoint(p, *w).p_B - origin[4]).norm() < wrist_radius_m_ &&
        Nearest(static_visuals_, X_GB, p.p_B, &d, options_.static_margin_m) < 0) {
      raw.push_back(p);
    }
  }
  const size_t stride = ThinningStride(raw.size(), options_.max_unpainted_points);
  size_t kept = 0;
  for (size_t i = 0; i < raw.size(); i += stride) raw[kept++] = raw[i];
  raw.resize(kept);
  // The search and the choice between its starts need the wrist's shape, not its noise
  // averaged over every point (the whole fit does that): 256 of them, taken evenly.
  w->near.clear();
  const size_t every = ThinningStride(raw.size(), 256);
  for (size_t i = 0; i < raw.size(); i += every) w->near.push_back(CorrectedPoint(raw[i], *w));
}

void FitGeometry::WithWrist(const Eigen::VectorXd& q, Workspace* w,
                            std::vector<FitPoint>* fit) const {
  const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(model_.LinkPoses(q));
  auto on_wrist = [&](const FitPoint& p) {
    double d = 0;
    return p.paint == kUnpainted && Nearest(wrist_visuals_, X_GB, CorrectedPoint(p, *w).p_B, &d,
                                            options_.gates_m.back()) >= 0;
  };
  fit->clear();
  std::vector<FitPoint>& dense = w->on_wrist;
  dense.clear();
  for (const FitPoint& p : w->near_uncorrected) {
    if (on_wrist(p)) dense.push_back(p);
  }
  // A wrist that explains too few of the points around it (the paints' min_paired_fraction)
  // has been fitted to something else, an operator beside it: its points then keep Collect's
  // thinning, and weigh on q1-q3 no more than before.
  if (dense.size() < options_.min_paired_fraction * w->near_uncorrected.size()) {
    *fit = w->points;
    return;
  }
  const size_t moving = w->points.size() - w->num_anchors;
  for (size_t i = 0; i < moving; ++i) {
    if (!on_wrist(w->points[i])) fit->push_back(w->points[i]);
  }
  fit->insert(fit->end(), dense.begin(), dense.end());
  fit->insert(fit->end(), w->points.begin() + static_cast<std::ptrdiff_t>(moving), w->points.end());
}

double FitGeometry::WristCost(const std::vector<FitPoint>& near, const Eigen::VectorXd& q) const {
  const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(model_.LinkPoses(q));
  double cost = 0;
  for (const FitPoint& p : near) {
    double d = 0;
    Sample nearest;
    const int v =
        Nearest(wrist_visuals_, X_GB, p.p_B, &d, std::numeric_limits<double>::infinity(), &nearest);
    if (v < 0) {  // no wrist surface to measure it from: the cap
      cost += 9.0;
      continue;
    }
    const double e = d / NormalSigma(p.p_B, p.eye_B, X_GB[v].linear().transpose() * nearest.n_G);
    cost += std::min(e * e, 9.0);
  }
  return cost;
}

std::vector<Eigen::VectorXd> FitGeometry::SearchWrist(const std::vector<FitPoint>& near,
                                                      const Eigen::VectorXd& q,
                                                      int alternatives) const {
  if (static_cast<int>(near.size()) < options_.min_informative_points) return {q};
  const double cap = options_.gates_m.front();
  const int n4 = options_.wrist_steps, n5 = std::max(1, options_.wrist_steps / 2);
  std::vector<double> cost(n4 * n5, 0.0);
  // The grid needs only the coarse shape of the cost: 64 of the points give it, by coordinate,
  // padded to whole lanes with copies of the last (Pair's passes).
  const size_t stride = ThinningStride(near.size(), 64);
  std::vector<double> px, py, pz;
  for (size_t i = 0; i < near.size(); i += stride) {
    px.push_back(near[i].p_B.x());
    py.push_back(near[i].p_B.y());
    pz.push_back(near[i].p_B.z());
  }
  const size_t used = px.size();
  while (px.size() % Blocks::kLanes != 0) {
    px.push_back(px.back());
    py.push_back(py.back());
    pz.push_back(pz.back());
  }
  std::vector<double> best(px.size());
  auto cell = [&](int a, int b) {
    Eigen::VectorXd c = q;
    c[3] = -kPi + 2 * kPi * a / n4;
    c[4] = -kPi + 2 * kPi * b / n5;
    return Clamp(c);
  };
  std::vector<Eigen::Isometry3d> X_BL;
  for (int a = 0; a < n4; ++a) {
    for (int b = 0; b < n5; ++b) {
      // Along a row of the grid only q5 changes: the links it moves alone are posed again.
      if (b == 0) {
        X_BL = model_.LinkPoses(cell(a, b));
      } else {
        model_.UpdateLinkPoses(cell(a, b), 4, &X_BL);
      }
      const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(X_BL);
      // Each point's distance to the nearest wrist surface, as Nearest bounded by the cap gives
      // it (the cap when none is nearer).
      std::fill(best.begin(), best.end(), cap);
      for (const int v : wrist_visuals_) {
        NearestPass(SurfaceAt(v, X_GB[v]), px.data(), py.data(), pz.data(), 0, px.size(), v,
                    best.data(), nullptr);
      }
      double sum = 0;
      for (size_t k = 0; k < used; ++k) sum += best[k] * best[k];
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
  // The best, then per joint the best minima at least two cells in that joint from every start
  // taken: the alternatives that would make it ambiguous. (The next-best minima overall would
  // often all lie in the best one's valley along a joint the points do not fix.)
  std::vector<int> taken{minima.front().second};
  const int cells[2] = {n4, n5};
  for (int j = 0; j < 2; ++j) {
    int added = 0;
    for (size_t m = 1; m < minima.size() && added < alternatives; ++m) {
      const int k = minima[m].second;
      bool apart = true;
      for (const int t : taken) {
        const int a = j == 0 ? k / n5 - t / n5 : k % n5 - t % n5;
        const int wrapped = std::min((a + cells[j]) % cells[j], (cells[j] - a) % cells[j]);
        apart = apart && wrapped >= 2;
      }
      if (!apart) continue;
      taken.push_back(k);
      ++added;
    }
  }
  std::vector<Eigen::VectorXd> starts;
  for (const int k : taken) starts.push_back(cell(k / n5, k % n5));
  return starts;
}

Eigen::VectorXd FitGeometry::ChooseWrist(const std::vector<Eigen::VectorXd>& starts, Workspace* w,
                                         std::array<bool, 2>* ambiguous) const {
  *ambiguous = {false, false};
  if (starts.size() < 2) return starts.front();
  const std::vector<FitPoint>& near = w->near;  // Fit writes only the pairing buffers
  std::array<bool, kJoints> wrist{};
  wrist[3] = wrist[4] = true;
  std::vector<std::pair<double, Eigen::VectorXd>> fits;
  for (const Eigen::VectorXd& start : starts) {
    const Eigen::VectorXd q =
        Fit(near, start, w, &wrist, Gates::kAllPosture, /*cameras=*/false).q_rad;
    fits.push_back({WristCost(near, q), q});
  }
  auto by_cost = [](const auto& a, const auto& b) { return a.first < b.first; };
  std::sort(fits.begin(), fits.end(), by_cost);
  const Eigen::VectorXd best = fits.front().second;
  const double best_cost = fits.front().first;
  // An alternative that explains the points as well makes each joint it puts elsewhere ambiguous.
  auto rival = [&](const Eigen::VectorXd& q) {
    for (int j = 0; j < 2; ++j) {
      const double apart = std::abs(WrapRad(q[3 + j] - best[3 + j]));
      (*ambiguous)[j] = (*ambiguous)[j] || RadToDeg(apart) > options_.wrist_ambiguity_deg;
    }
  };
  for (size_t k = 1; k < fits.size(); ++k) {
    if (fits[k].first <= options_.wrist_ambiguity_ratio * best_cost) rival(fits[k].second);
  }
  // The grid's other minima lie two cells or more away; a second minimum within a cell (a wrist
  // whose third housing is hidden fits q5 and q5 - 32 deg alike: occlusion_heavy_detailed's
  // frame 37) is looked for by fitting again from the best moved a cell each way in each joint.
  // Such a fit often stops where it started, the points that would bring it back beyond the
  // gates, and the points that do not move with the joint make its cost look near the best's:
  // so it makes the joint ambiguous only when its cost is statistically indistinguishable from
  // the best's (the costs are chi-square-like sums in noise sigmas; a difference below the 99.9 %
  // quantile of chi-square with 2 degrees of freedom, 13.8, doubled as the camera test's is).
  constexpr double kIndistinguishable = 2 * 13.8;
  const double step[2] = {2 * kPi / options_.wrist_steps,
                          2 * kPi / std::max(1, options_.wrist_steps / 2)};
  for (int j = 0; j < 2; ++j) {
    for (const double sign : {-1.0, 1.0}) {
      Eigen::VectorXd start = best;
      start[3 + j] = WrapRad(start[3 + j] + sign * step[j]);
      const Eigen::VectorXd q =
          Fit(near, Clamp(start), w, &wrist, Gates::kAllPosture, /*cameras=*/false).q_rad;
      if (WristCost(near, q) - best_cost <= kIndistinguishable) rival(q);
    }
  }
  return best;
}

}  // namespace cylpose::estimator::model_fit
