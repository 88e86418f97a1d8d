#pragma once
// The shipped UR5, parsed once per test binary, the paper's postures (wrist at rest), and the
// wrapped angle error.

#include <cmath>

#include <Eigen/Core>

#include "core/units.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"

namespace cylpose::testing {

inline const robots::KinematicModel& Ur5() {
  static const robots::KinematicModel model(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  return model;
}

// truth - estimate in degrees, wrapped to (-180, 180], as the scoring does.
inline double WrappedErrorDeg(double truth, double estimate) {
  double e = std::fmod(truth - estimate, 360.0);
  if (e > 180) e -= 360;
  if (e <= -180) e += 360;
  return e;
}

// (q1, q2, q3) in degrees with the wrist as in the paper's experiments: (-90, 0, 0).
inline Eigen::VectorXd Posture(double q1_deg, double q2_deg, double q3_deg) {
  Eigen::VectorXd q(6);
  q << DegToRad(q1_deg), DegToRad(q2_deg), DegToRad(q3_deg), DegToRad(-90), 0, 0;
  return q;
}

}  // namespace cylpose::testing
