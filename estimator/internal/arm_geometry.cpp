#include "estimator/internal/arm_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "core/paper_link.h"
#include "robots/kinematic_model.h"
#include "robots/robot_description.h"

namespace cylpose::estimator::internal {

namespace {

// A surface's area-weighted moments: its area, each triangle's, its mean and its second moment
// about the mean (each triangle's exact one: area / 12 (a a' + b b' + c c' + s s'),
// s = a + b + c), so that neither the tessellation's density nor long wall triangles weigh in.
struct SurfaceMoments {
  double total{0};
  std::vector<double> area;
  Eigen::Vector3d mean{Eigen::Vector3d::Zero()};
  Eigen::Matrix3d scatter{Eigen::Matrix3d::Zero()};
};

SurfaceMoments MomentsOf(const Triangles& triangles) {
  SurfaceMoments m;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const auto& [a, b, c] : triangles) {
    const double A = (b - a).cross(c - a).norm() / 2;
    const Eigen::Vector3d sum = a + b + c;
    m.area.push_back(A);
    m.total += A;
    first += A * sum / 3;
    second += A / 12 *
              (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
  }
  if (m.total > 0) {
    m.mean = first / m.total;
    m.scatter = second / m.total - m.mean * m.mean.transpose();
  }
  return m;
}

}  // namespace

// A painted mesh part's radius: the area-weighted median distance of its triangles' centroids
// from its principal axis, the largest eigenvector of the surface's second moment (each
// triangle's exact one: area / 12 (a a' + b b' + c c' + s s'), s = a + b + c, about the mean),
// so that neither the tessellation's density nor long wall triangles weigh in. 0 for no area.
double RadiusAboutPrincipalAxis(const Triangles& triangles) {
  const SurfaceMoments m = MomentsOf(triangles);
  if (!(m.total > 0)) return 0;
  const double total = m.total;
  const Eigen::Vector3d& mean = m.mean;
  const std::vector<double>& area = m.area;
  const Eigen::Vector3d axis =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(m.scatter).eigenvectors().col(2);
  std::vector<std::pair<double, double>> r;  // (radius, area)
  for (size_t i = 0; i < triangles.size(); ++i) {
    const auto& [a, b, c] = triangles[i];
    const Eigen::Vector3d d = (a + b + c) / 3 - mean;
    r.push_back({(d - d.dot(axis) * axis).norm(), area[i]});
  }
  std::sort(r.begin(), r.end());
  double below = 0;
  for (const auto& [radius, A] : r) {
    below += A;
    if (below >= total / 2) return radius;
  }
  return r.back().first;
}

namespace {

// A painted part's axis in B: a point on it, its direction, and the part's extent along it from
// that point.
struct PartLine {
  Eigen::Vector3d point{Eigen::Vector3d::Zero()};
  Eigen::Vector3d dir{Eigen::Vector3d::Zero()};
  double lo{0}, hi{0};
  bool valid{false};
};

// The principal axis (as RadiusAboutPrincipalAxis takes it) of triangles in B, spanning their
// vertices.
PartLine PrincipalLine(const Triangles& triangles) {
  PartLine out;
  const SurfaceMoments m = MomentsOf(triangles);
  if (!(m.total > 0)) return out;
  out.point = m.mean;
  out.dir = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(m.scatter).eigenvectors().col(2);
  out.lo = std::numeric_limits<double>::infinity();
  out.hi = -out.lo;
  for (const auto& t : triangles) {
    for (const Eigen::Vector3d& v : t) {
      const double s = (v - out.point).dot(out.dir);
      out.lo = std::min(out.lo, s);
      out.hi = std::max(out.hi, s);
    }
  }
  out.valid = true;
  return out;
}

// The line through `line` oriented by `towards` (its direction made to point that way), its
// extent measured from the foot of `p` on it; the distance of p from it in *offset.
PartLine FromFoot(PartLine line, const Eigen::Vector3d& p, const Eigen::Vector3d& towards,
                  double* offset) {
  if (line.dir.dot(towards) < 0) {
    line.dir = -line.dir;
    std::swap(line.lo, line.hi);
    line.lo = -line.lo;
    line.hi = -line.hi;
  }
  const double s = (p - line.point).dot(line.dir);
  const Eigen::Vector3d foot = line.point + s * line.dir;
  *offset = (p - foot).norm();
  line.point = foot;
  line.lo -= s;
  line.hi -= s;
  return line;
}

}  // namespace

// The arm's geometry for the reach gate and the kinematic check (EstimatorOptions::arm), from
// the model at q = 0; `known` false when the arm is not of the shape they assume.
ArmGeometry ArmGeometryOf(const robots::KinematicModel& model,
                          const std::vector<Eigen::Isometry3d>& X_BL,
                          const std::vector<Eigen::Vector3d>& axis,
                          const std::vector<Eigen::Vector3d>& origin) {
  ArmGeometry arm;
  if (model.num_joints() < 3) return arm;
  // S: where the joint-2 axis meets the joint-1 axis (closest points of the two lines).
  const Eigen::Vector3d a1 = axis[0].normalized(), a2 = axis[1].normalized();
  const Eigen::Vector3d w = origin[0] - origin[1];
  const double b = a1.dot(a2), denom = 1 - b * b;
  if (denom < 1e-6) return arm;
  const double t1 = (b * a2.dot(w) - a1.dot(w)) / denom, t2 = (a2.dot(w) - b * a1.dot(w)) / denom;
  const Eigen::Vector3d on1 = origin[0] + t1 * a1, on2 = origin[1] + t2 * a2;
  if ((on1 - on2).norm() > 1e-3) return arm;
  const Eigen::Vector3d S = on2, E = origin[2];
  std::array<Triangles, 3> triangles;
  std::array<PartLine, 3> cylinder;
  std::array<double, 3> reach{0, 0, 0};
  for (const robots::ModelVisual& mv : model.visuals()) {
    const Eigen::Isometry3d X_BG = X_BL[mv.link] * mv.visual.X_LG;
    for (const robots::VisualPart& part : robots::PartsOf(mv.visual)) {
      const int c = PaintIndex(part.paper_link);
      if (c < 0) continue;
      // Link 2 moves with q1 alone, link 3 with q1 and q2, link 5 with q1 to q3.
      for (int j = c + 1; j < model.num_joints(); ++j) {
        if (model.MovedBy(mv.link, j)) return arm;
      }
      for (const Eigen::Vector3d& corner : robots::BoundsCorners(mv.visual)) {
        const Eigen::Vector3d p = X_BG * corner;
        reach[c] = std::max(reach[c], c < 2 ? (p - S).norm() : (E - S).norm() + (p - E).norm());
      }
      if (mv.visual.type == robots::ShapeType::kCylinder) {
        cylinder[c] = {X_BG.translation(), X_BG.linear().col(2), -mv.visual.length_m / 2,
                       mv.visual.length_m / 2, true};
      } else if (mv.visual.type == robots::ShapeType::kMesh && mv.visual.mesh) {
        const robots::TriangleMesh& mesh = *mv.visual.mesh;
        for (int t : part.triangles) {
          std::array<Eigen::Vector3d, 3> tri;
          for (int k = 0; k < 3; ++k) {
            tri[k] = X_BG * mesh.vertices_G_m[mesh.triangles[t][k]].cast<double>();
          }
          triangles[c].push_back(tri);
        }
      }
    }
  }
  std::array<PartLine, 3> line;
  for (int c = 0; c < 3; ++c) {
    line[c] = cylinder[c].valid ? cylinder[c] : PrincipalLine(triangles[c]);
    if (!line[c].valid || !(reach[c] > 0)) return arm;
  }
  const PartLine l3 = FromFoot(line[1], S, E - S, &arm.link3_offset_m);
  Eigen::Vector3d z1 = a2;
  if (z1.dot(l3.point - S) < 0) z1 = -z1;
  const Eigen::Vector3d e = E - l3.point;
  arm.elbow_in_arm_m = {e.dot(l3.dir), e.dot(z1), e.dot(l3.dir.cross(z1))};
  const PartLine l5 = FromFoot(line[2], E, line[2].point - E, &arm.link5_offset_m);
  arm.link3_range_m[0] = l3.lo;
  arm.link3_range_m[1] = l3.hi;
  arm.link5_range_m[0] = l5.lo;
  arm.link5_range_m[1] = l5.hi;
  arm.shoulder_m = S;
  for (int c = 0; c < 3; ++c) arm.reach_m[c] = reach[c];
  arm.known = true;
  return arm;
}

bool FitsTheArm(const CylinderFit& fit, const Eigen::Vector3d& p, double offset,
                const double range[2], double tolerance_m, double slack_m) {
  const double s = (p - fit.point_B).dot(fit.axis_B);
  const double from = -s, to = fit.length_m - s;  // the fitted part, from the foot of p
  return std::abs((p - (fit.point_B + s * fit.axis_B)).norm() - offset) <= tolerance_m &&
         from >= range[0] - slack_m && to <= range[1] + slack_m;
}

Eigen::Vector3d PlaceElbow(const ArmGeometry& arm, const CylinderFit& link3,
                           const Eigen::Vector3d& z1) {
  const Eigen::Vector3d& S = arm.shoulder_m;
  const Eigen::Vector3d foot3 =
      link3.point_B + (S - link3.point_B).dot(link3.axis_B) * link3.axis_B;
  const Eigen::Vector3d& e = arm.elbow_in_arm_m;
  return foot3 + e.x() * link3.axis_B + e.y() * z1 + e.z() * link3.axis_B.cross(z1);
}

}  // namespace cylpose::estimator::internal
