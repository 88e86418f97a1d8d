#include "simulator/occluder.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/error.h"

namespace cylpose::simulator {

void Occluder::Validate(const std::string& source) const {
  auto positive = [&](double value, const char* field) {
    if (!(std::isfinite(value) && value > 0)) {
      throw InputError(source, field, "must be a finite number > 0");
    }
  };
  switch (shape) {
    case OccluderShape::kBox:
      for (int i = 0; i < 3; ++i) positive(box_size_m[i], "size_m");
      break;
    case OccluderShape::kCylinder:
      positive(radius_m, "radius_m");
      positive(length_m, "length_m");
      break;
    case OccluderShape::kCapsule:
      positive(radius_m, "radius_m");
      if (!(std::isfinite(length_m) && length_m >= 0)) {
        throw InputError(source, "length_m", "must be a finite number >= 0");
      }
      break;
    case OccluderShape::kSphere:
      positive(radius_m, "radius_m");
      break;
  }
  if (!X_BO.matrix().allFinite()) throw InputError(source, "pose", "is not finite");
  if (!rgb.allFinite() || (rgb.array() < 0).any() || (rgb.array() > 1).any()) {
    throw InputError(source, "rgb", "must be 3 numbers in [0, 1]");
  }
}

Eigen::Isometry3d FeetFrame(double x, double y, double z, double yaw_rad) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

Occluder Upright(OccluderShape shape, const Eigen::Vector3d& base_B, double yaw_rad,
                 const Eigen::Vector3d& size_m, const Eigen::Vector3d& rgb) {
  Occluder o;
  o.shape = shape;
  const double h = size_m.z();
  if (shape == OccluderShape::kBox) {
    o.box_size_m = size_m;
  } else {
    o.radius_m = size_m.x() / 2;
    o.length_m = h;
  }
  o.X_BO = FeetFrame(base_B.x(), base_B.y(), base_B.z() + h / 2, yaw_rad);
  o.rgb = rgb;
  return o;
}

std::vector<Occluder> HumanOperator(const Eigen::Isometry3d& X_BF, double height_m) {
  return HumanOperator(X_BF, height_m, Eigen::Vector3d(0.45, 0.42, 0.38));
}

std::vector<Occluder> HumanOperator(const Eigen::Isometry3d& X_BF, double height_m,
                                    const Eigen::Vector3d& shirt) {
  const double s = height_m / 1.75;  // proportions of a 1.75 m person
  const Eigen::Vector3d skin(0.80, 0.62, 0.52), trousers(0.25, 0.25, 0.28);
  // A capsule from a to b (in F) of radius r.
  auto capsule = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r,
                     const Eigen::Vector3d& rgb) {
    Occluder o;
    o.shape = OccluderShape::kCapsule;
    o.radius_m = r * s;
    o.length_m = (b - a).norm() * s;
    Eigen::Isometry3d X_FO = Eigen::Isometry3d::Identity();
    X_FO.translation() = (a + b) / 2 * s;
    X_FO.linear() =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b - a).toRotationMatrix();
    o.X_BO = X_BF * X_FO;
    o.rgb = rgb;
    return o;
  };
  std::vector<Occluder> parts;
  parts.push_back(capsule({0, 0, 1.05}, {0, 0, 1.40}, 0.17, shirt));           // torso
  parts.push_back(capsule({0, 0.26, 1.42}, {0.05, 0.28, 1.12}, 0.05, shirt));  // upper arms
  parts.push_back(capsule({0, -0.26, 1.42}, {0.05, -0.28, 1.12}, 0.05, shirt));
  parts.push_back(capsule({0.05, 0.28, 1.12}, {0.32, 0.22, 1.05}, 0.04, skin));    // forearms,
  parts.push_back(capsule({0.05, -0.28, 1.12}, {0.32, -0.22, 1.05}, 0.04, skin));  // reaching
  parts.push_back(capsule({0, 0.10, 0.08}, {0, 0.10, 0.92}, 0.075, trousers));     // legs
  parts.push_back(capsule({0, -0.10, 0.08}, {0, -0.10, 0.92}, 0.075, trousers));
  Occluder head;
  head.shape = OccluderShape::kSphere;
  head.radius_m = 0.11 * s;
  head.X_BO = X_BF * Eigen::Translation3d(0, 0, 1.64 * s);
  head.rgb = skin;
  parts.push_back(head);
  return parts;
}

namespace {

// A capsule from a_B to b_B of radius r.
Occluder CapsuleBetween(const Eigen::Vector3d& a_B, const Eigen::Vector3d& b_B, double r,
                        const Eigen::Vector3d& rgb) {
  Occluder o;
  o.shape = OccluderShape::kCapsule;
  o.radius_m = r;
  o.length_m = (b_B - a_B).norm();
  o.X_BO.translation() = (a_B + b_B) / 2;
  if (o.length_m > 0) {
    o.X_BO.linear() =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b_B - a_B).toRotationMatrix();
  }
  o.rgb = rgb;
  return o;
}

}  // namespace

std::vector<Occluder> ReachingOperator(const Eigen::Isometry3d& X_BF, double height_m,
                                       const Eigen::Vector3d& shirt_rgb,
                                       const Eigen::Vector3d& hand_B) {
  const double s = height_m / 1.75;
  const Eigen::Vector3d skin(0.80, 0.62, 0.52);
  std::vector<Occluder> parts = HumanOperator(X_BF, height_m, shirt_rgb);
  const Eigen::Vector3d shoulder_B = X_BF * Eigen::Vector3d(0, -0.26 * s, 1.42 * s);
  const double upper = 0.31 * s, fore = 0.27 * s;
  Eigen::Vector3d to_hand = hand_B - shoulder_B;
  const double reach = std::min(to_hand.norm(), upper + fore);
  to_hand = to_hand.norm() > 0 ? to_hand.normalized() : X_BF.linear().col(0);
  const Eigen::Vector3d elbow_B = shoulder_B + upper * to_hand;
  const Eigen::Vector3d wrist_B = shoulder_B + std::max(reach, upper) * to_hand;
  parts[2] = CapsuleBetween(shoulder_B, elbow_B, 0.05 * s, shirt_rgb);  // the right arm
  parts[4] = CapsuleBetween(elbow_B, wrist_B, 0.04 * s, skin);
  Occluder hand;
  hand.shape = OccluderShape::kSphere;
  hand.radius_m = 0.05 * s;
  hand.X_BO = Eigen::Translation3d(wrist_B + 0.04 * s * to_hand) * Eigen::Isometry3d::Identity();
  hand.rgb = skin;
  parts.push_back(hand);
  return parts;
}

std::vector<Occluder> Table(const Eigen::Isometry3d& X_BF, const Eigen::Vector2d& size_m,
                            double height_m, const Eigen::Vector3d& rgb) {
  constexpr double kThickness = 0.04, kLeg = 0.05;
  std::vector<Occluder> parts;
  Occluder top;
  top.shape = OccluderShape::kBox;
  top.box_size_m = Eigen::Vector3d(size_m.x(), size_m.y(), kThickness);
  top.X_BO = X_BF * Eigen::Translation3d(0, 0, height_m - kThickness / 2);
  top.rgb = rgb;
  parts.push_back(top);
  const double leg_h = std::max(height_m - kThickness, 1e-3);
  for (const double sx : {-1.0, 1.0}) {
    for (const double sy : {-1.0, 1.0}) {
      Occluder leg;
      leg.shape = OccluderShape::kBox;
      leg.box_size_m = Eigen::Vector3d(kLeg, kLeg, leg_h);
      leg.X_BO = X_BF * Eigen::Translation3d(sx * (size_m.x() - kLeg) / 2,
                                             sy * (size_m.y() - kLeg) / 2, leg_h / 2);
      leg.rgb = rgb;
      parts.push_back(leg);
    }
  }
  return parts;
}

Eigen::Isometry3d InterpolatePath(const std::vector<Eigen::Isometry3d>& waypoints, double s) {
  if (waypoints.empty()) throw std::invalid_argument("InterpolatePath: no waypoints");
  if (waypoints.size() == 1 || !(s > 0)) return waypoints.front();
  const double x = std::min(s, 1.0) * static_cast<double>(waypoints.size() - 1);
  const size_t i = std::min(static_cast<size_t>(x), waypoints.size() - 2);
  const double t = x - static_cast<double>(i);
  const Eigen::Isometry3d& a = waypoints[i];
  const Eigen::Isometry3d& b = waypoints[i + 1];
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() =
      Eigen::Quaterniond(a.linear()).slerp(t, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  X.translation() = (1 - t) * a.translation() + t * b.translation();
  return X;
}

}  // namespace cylpose::simulator
