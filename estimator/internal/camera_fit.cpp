#include "estimator/internal/camera_fit.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace cylpose::estimator::model_fit {
namespace {

// The 6 x 6 normal equations of one Gauss-Newton step over the paired points at X_BC.
struct Normal {
  Eigen::Matrix<double, 6, 6> H{Eigen::Matrix<double, 6, 6>::Zero()};
  Eigen::Matrix<double, 6, 1> g{Eigen::Matrix<double, 6, 1>::Zero()};
  double weighted_sq{0};   // sum of w r^2, r in noise sigmas
  double inlier_sq_m2{0};  // sum of d^2 over the points inside the Huber threshold
  int inliers{0};
  int paired{0};
};

Normal Accumulate(const FitGeometry& geometry, const std::vector<CameraPoint>& points,
                  const std::vector<std::vector<Eigen::Isometry3d>>& X_GB,
                  const Eigen::Isometry3d& X_BC, double gate_m, double huber) {
  Normal out;
  const Eigen::Vector3d eye = X_BC.translation();
  FitGeometry::Sample sample;
  double d = 0;
  for (const CameraPoint& p : points) {
    const Eigen::Vector3d p_B = X_BC * p.p_C;
    const int v = geometry.Nearest(geometry.SurfacesOfPaint(p.paint), X_GB[p.frame], p_B, &d,
                                   gate_m, &sample);
    if (v < 0) continue;
    const Eigen::Vector3d n_B = X_GB[p.frame][v].linear().transpose() * sample.n_G;
    const double sigma = geometry.NormalSigma(p_B, eye, n_B);
    const double r = sample.d / sigma;
    const double w = std::abs(r) <= huber ? 1.0 : huber / std::abs(r);
    const Eigen::Matrix<double, 6, 1> J = CameraJacobian(p_B, eye, n_B) / sigma;
    out.H.noalias() += w * J * J.transpose();
    out.g.noalias() += w * r * J;
    out.weighted_sq += w * r * r;
    ++out.paired;
    if (std::abs(r) <= huber) {
      out.inlier_sq_m2 += sample.d * sample.d;
      ++out.inliers;
    }
  }
  return out;
}

Eigen::Isometry3d Apply(const Eigen::Isometry3d& X_BC, const Eigen::Matrix<double, 6, 1>& step) {
  Eigen::Isometry3d out = X_BC;
  out.linear() = RotationFromVector(step.head<3>()) * X_BC.linear();
  out.translation() += step.tail<3>();
  return out;
}

}  // namespace

CameraFit FitCameraPose(const FitGeometry& geometry, const std::vector<CameraPoint>& points,
                        const std::vector<std::vector<Eigen::Isometry3d>>& X_GB,
                        const Eigen::Isometry3d& X_BC_start, const CameraFitOptions& options) {
  CameraFit out;
  out.X_BC = X_BC_start;
  Normal last;
  for (double gate : options.gates_m) {
    for (int it = 0; it < options.iterations_per_gate; ++it) {
      last = Accumulate(geometry, points, X_GB, out.X_BC, gate, options.huber_sigmas);
      if (last.paired < options.min_points) break;
      const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(last.H);
      if (ldlt.info() != Eigen::Success) break;
      const Eigen::Matrix<double, 6, 1> step = -ldlt.solve(last.g);
      if (!step.allFinite()) break;
      out.X_BC = Apply(out.X_BC, step);
      // Converged: a step of 1e-4 degrees and 1e-3 mm is far inside any sigma.
      if (step.head<3>().norm() < 2e-6 && step.tail<3>().norm() < 1e-6) break;
    }
  }
  last = Accumulate(geometry, points, X_GB, out.X_BC, options.gates_m.back(), options.huber_sigmas);
  out.paired = last.paired;
  out.residual_rms_m = std::sqrt(last.inlier_sq_m2 / std::max(1, last.inliers));
  // s^2 H^-1, H and s^2 from the robustified residuals in noise sigmas.
  const double s2 = last.weighted_sq / std::max(1, last.paired - 6);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(last.H);
  if (eigen.eigenvalues().minCoeff() > 0) out.covariance = s2 * last.H.inverse();
  return out;
}

}  // namespace cylpose::estimator::model_fit
