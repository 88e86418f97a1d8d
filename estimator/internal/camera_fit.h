#pragma once
// One camera's pose from its points on the posed robot: Gauss-Newton on a 6-DoF correction (a
// rotation about the camera's centre and a translation), re-pairing each point with the
// nearest surface of its paint (static visuals included) every iteration, Huber-weighted
// signed distances in depth-noise sigmas. `calibrate`'s solver (many frames, known joints);
// model_fit's per-frame camera refinement (issue 18) is not built on it yet: see README.
// Internal to estimator/.

#include <limits>
#include <vector>

#include <Eigen/Geometry>

#include "estimator/internal/model_fit_geometry.h"

namespace cylpose::estimator::model_fit {

// The rotation whose vector (axis times angle, radians) is w: the exponential map.
inline Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  return angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                   : Eigen::Matrix3d::Identity();
}

// The left increment (w, t) about the centre e as an isometry of B: p -> R(w) (p - e) + e + t.
inline Eigen::Isometry3d IncrementAbout(const Eigen::Matrix<double, 6, 1>& xi,
                                        const Eigen::Vector3d& e) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = RotationFromVector(xi.head<3>());
  T.translation() = e + xi.tail<3>() - T.linear() * e;
  return T;
}

// A camera's left increment (w, t) about its centre e moves a point p it saw to
// R(w) (p - e) + e + t; the signed distance d along the surface normal n then changes by
// d(d) / d(w, t) = ((p - e) x n, n) at w = 0.
inline Eigen::Matrix<double, 6, 1> CameraJacobian(const Eigen::Vector3d& p,
                                                  const Eigen::Vector3d& e,
                                                  const Eigen::Vector3d& n) {
  Eigen::Matrix<double, 6, 1> J;
  J.head<3>() = (p - e).cross(n);
  J.tail<3>() = n;
  return J;
}

struct CameraPoint {
  Eigen::Vector3d p_C;  // in the camera's frame
  int frame{0};         // index into the X_GB list
  int paint{kUnpainted};
};

struct CameraFitOptions {
  std::vector<double> gates_m;
  int iterations_per_gate{8};
  double huber_sigmas{2.0};
  int min_points{6};
};

struct CameraFit {
  Eigen::Isometry3d X_BC{Eigen::Isometry3d::Identity()};
  int paired{0};             // at the last gate
  double residual_rms_m{0};  // of the paired points inside the Huber threshold
  Eigen::Matrix<double, 6, 6> covariance{Eigen::Matrix<double, 6, 6>::Constant(
      std::numeric_limits<double>::infinity())};  // (rotation, translation), rad and m
};

// From X_BC_start, the pose that best explains `points` at frames' X_GB.
CameraFit FitCameraPose(const FitGeometry& geometry, const std::vector<CameraPoint>& points,
                        const std::vector<std::vector<Eigen::Isometry3d>>& X_GB,
                        const Eigen::Isometry3d& X_BC_start, const CameraFitOptions& options);

}  // namespace cylpose::estimator::model_fit
