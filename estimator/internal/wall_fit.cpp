#include "estimator/internal/wall_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace cylpose::estimator {
namespace {

// Levenberg-Marquardt on sum f_i^2, f = |radial| - (r + s t): the axis moved in its normal
// plane (2) and turned (2), the radius and, for a cone (kCone), the slope (analytic Jacobian).
// Without the slope the problem is the cylinder's 5 parameters, solved as such.
template <bool kCone>
Cone RefineTemplate(Cone m, const std::vector<Eigen::Vector3f>& points,
                    const std::vector<int>& kept) {
  constexpr int kN = kCone ? 6 : 5;
  using Vec = Eigen::Matrix<double, kN, 1>;
  const auto cost = [&](const Cone& c) {
    double total = 0;
    for (int i : kept) total += std::pow(c.Residual(points[i]), 2);
    return total;
  };
  double current = cost(m), lambda = 1e-3;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::Vector3d u = m.axis.unitOrthogonal(), v = m.axis.cross(u);
    Eigen::Matrix<double, kN, kN> H = Eigen::Matrix<double, kN, kN>::Zero();
    Vec g = Vec::Zero();
    for (int i : kept) {
      const Eigen::Vector3d q = points[i].cast<double>() - m.point;
      const double t = q.dot(m.axis);
      const Eigen::Vector3d radial = q - t * m.axis;
      const double distance = radial.norm();
      if (distance <= 1e-12) continue;
      const Eigen::Vector3d e = radial / distance;
      // Turning the axis by a u changes t by a (q . u) and |radial| by -a t (e . u).
      Vec J;
      J.template head<5>() << -e.dot(u), -e.dot(v), -t * e.dot(u) - m.slope * q.dot(u),
          -t * e.dot(v) - m.slope * q.dot(v), -1.0;
      if constexpr (kCone) J[5] = -t;
      H += J * J.transpose();
      g += J * (distance - (m.radius + m.slope * t));
    }
    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      Eigen::Matrix<double, kN, kN> A = H;
      A.diagonal() *= 1 + lambda;
      const Vec step = A.ldlt().solve(-g);
      if (!step.allFinite()) return m;
      Cone next = m;
      next.point = m.point + step[0] * u + step[1] * v;
      next.axis = (m.axis + step[2] * u + step[3] * v).normalized();
      next.radius = m.radius + step[4];
      if constexpr (kCone) next.slope = m.slope + step[5];
      const double c = cost(next);
      if (c < current) {
        const bool converged = current - c < 1e-12 * (1 + current) || step.norm() < 1e-12;
        m = next;
        current = c;
        lambda = std::max(1e-9, lambda / 10);
        improved = true;
        if (converged) return m;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  return m;
}

}  // namespace

double Cone::Residual(const Eigen::Vector3f& p) const {
  const Eigen::Vector3d q = p.cast<double>() - point;
  const double t = q.dot(axis);
  return (q - t * axis).norm() - (radius + slope * t);
}

Cone Refine(const Cone& start, const std::vector<Eigen::Vector3f>& points,
            const std::vector<int>& kept, bool cone) {
  if (!cone) {
    Cone cylinder = start;
    cylinder.slope = 0;
    return RefineTemplate<false>(cylinder, points, kept);
  }
  return RefineTemplate<true>(start, points, kept);
}

CylinderFit FitToWall(const std::vector<Eigen::Vector3f>& points, const CylinderFit& start,
                      const WallFitOptions& options) {
  if (!start.valid || static_cast<int>(points.size()) < options.min_points) return start;
  Cone m;
  m.point = start.point_B;
  m.axis = start.axis_B.normalized();
  m.radius = start.radius_m;
  std::vector<int> kept;
  std::vector<double> magnitude;
  // Round 0's scale from the RANSAC inliers' slack: those within 5 cm, as PCL's tutorial keeps.
  double limit = 0.05;
  for (int round = 0; round < options.rounds; ++round) {
    magnitude.clear();
    for (const Eigen::Vector3f& p : points) {
      const double f = std::abs(m.Residual(p));
      if (f < limit) magnitude.push_back(f);
    }
    if (static_cast<int>(magnitude.size()) < options.min_points) return start;
    std::nth_element(magnitude.begin(), magnitude.begin() + magnitude.size() / 2, magnitude.end());
    const double sigma = 1.4826 * magnitude[magnitude.size() / 2];
    limit = std::max(options.trim_sigmas * sigma, options.min_trim_m);
    kept.clear();
    for (int i = 0; i < static_cast<int>(points.size()); ++i) {
      if (std::abs(m.Residual(points[i])) < limit) kept.push_back(i);
    }
    if (static_cast<int>(kept.size()) < options.min_points) return start;
    const Cone next = Refine(m, points, kept, options.cone);
    if (!(next.point.allFinite() && next.axis.allFinite() && std::isfinite(next.radius) &&
          std::isfinite(next.slope))) {
      return start;
    }
    m = next;
  }
  kept.clear();
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    if (std::abs(m.Residual(points[i])) < limit) kept.push_back(i);
  }
  if (static_cast<int>(kept.size()) < options.min_points) return start;
  if (options.cone) {
    // The slope is one parameter more: kept only where it explains the wall better than a
    // cylinder by more than that costs (Schwarz's criterion, n ln(RSS_cylinder / RSS_cone) >
    // ln n). A short housing seen from one side cannot tell a cone from a tilted cylinder, and a
    // free slope would turn the noise into tilt.
    Cone cylinder = m;
    cylinder.slope = 0;
    cylinder = Refine(cylinder, points, kept, false);
    double rss_cone = 0, rss_cylinder = 0;
    for (int i : kept) {
      rss_cone += std::pow(m.Residual(points[i]), 2);
      rss_cylinder += std::pow(cylinder.Residual(points[i]), 2);
    }
    const double n = static_cast<double>(kept.size());
    if (cylinder.axis.allFinite() && std::isfinite(cylinder.radius) && rss_cone > 0 &&
        n * std::log(rss_cylinder / rss_cone) <= std::log(n)) {
      m = cylinder;
    }
  }
  double t_min = std::numeric_limits<double>::infinity(), t_max = -t_min;
  for (int i : kept) {
    const double t = (points[i].cast<double>() - m.point).dot(m.axis);
    t_min = std::min(t_min, t);
    t_max = std::max(t_max, t);
  }
  CylinderFit out = start;
  // The axis keeps the sense the start had: the methods orient it afterwards from that.
  out.axis_B = m.axis.dot(start.axis_B) >= 0 ? m.axis : Eigen::Vector3d(-m.axis);
  const double t_lo = m.axis.dot(out.axis_B) > 0 ? t_min : -t_max;
  const Eigen::Vector3d on_axis = m.point;
  out.point_B = on_axis + t_lo * out.axis_B;
  out.length_m = t_max - t_min;
  out.radius_m = m.radius + m.slope * (t_min + t_max) / 2;
  out.inliers = static_cast<int>(kept.size());
  return out;
}

}  // namespace cylpose::estimator
