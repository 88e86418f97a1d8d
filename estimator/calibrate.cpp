#include "estimator/calibrate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/units.h"
#include "estimator/internal/model_fit_geometry.h"
#include "estimator/internal/pcl_stages.h"
#include "robots/kinematic_model.h"

namespace cylpose::estimator {
namespace {

using model_fit::FitGeometry;
using model_fit::kUnpainted;

struct CameraPoint {
  Eigen::Vector3d p_C;
  int frame{0};
  int paint{kUnpainted};
};

// The 6 x 6 normal equations of one Gauss-Newton step over the paired points at X_BC, and what
// the step's statistics need.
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
    // A left increment about the camera's centre: p' = p + w x (p - eye) + t, so
    // d(distance) / d(w, t) = ((p - eye) x n, n).
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = (p_B - eye).cross(n_B) / sigma;
    J.tail<3>() = n_B / sigma;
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
  const double angle = step.head<3>().norm();
  if (angle > 0) {
    out.linear() =
        Eigen::AngleAxisd(angle, step.head<3>() / angle).toRotationMatrix() * X_BC.linear();
  }
  out.translation() += step.tail<3>();
  return out;
}

std::string Fixed(double x, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, x);
  return text;
}

}  // namespace

void CalibrationOptions::Validate(const std::string& source) const {
  if (gates_m.empty()) throw InputError(source, "gates_m", "needs at least one gate");
  for (double g : gates_m) {
    if (!(g > 0 && std::isfinite(g))) throw InputError(source, "gates_m", "must be finite and > 0");
  }
  if (iterations_per_gate < 1) throw InputError(source, "iterations_per_gate", "must be >= 1");
  if (max_points < 100) throw InputError(source, "max_points", "must be >= 100");
  if (!(huber_sigmas > 0 && std::isfinite(huber_sigmas)))
    throw InputError(source, "huber_sigmas", "must be finite and > 0");
  if (min_points < 6) throw InputError(source, "min_points", "must be >= 6");
  if (!(max_sigma_deg > 0) || !(max_sigma_mm > 0))
    throw InputError(source, "max_sigma", "must be > 0");
}

double CameraCalibration::Rotation_deg() const {
  return RadToDeg(Eigen::AngleAxisd(X_BC.linear() * X_BC_start.linear().transpose()).angle());
}

double CameraCalibration::Translation_mm() const {
  return 1e3 * (X_BC.translation() - X_BC_start.translation()).norm();
}

std::vector<CameraCalibration> CalibrateCameras(const robots::KinematicModel& model,
                                                const std::vector<Observation>& frames,
                                                const std::vector<Eigen::VectorXd>& q_rad,
                                                const CalibrationOptions& options) {
  options.Validate("calibration options");
  if (frames.empty()) throw InputError("calibration", "frames", "no frames to calibrate from");
  if (q_rad.size() != frames.size()) {
    throw std::invalid_argument("CalibrateCameras: one joint vector per frame");
  }
  ModelFitOptions fit_options;
  fit_options.start = EstimatorOptions::ForRobot(Method::kProposed, Implementation::kFast, model);
  const FitGeometry geometry(model, fit_options);
  std::vector<std::vector<Eigen::Isometry3d>> X_GB;
  for (const Eigen::VectorXd& q : q_rad) {
    model.CheckJointVector(q);
    X_GB.push_back(geometry.GeometryFromBase(model.LinkPoses(q)));
  }
  const EstimatorOptions& o = fit_options.start;
  const Eigen::Vector3f lo = o.crop_min_m.cast<float>(), hi = o.crop_max_m.cast<float>();
  const size_t num_cameras = frames.front().views.size();
  std::vector<CameraCalibration> out;
  for (size_t c = 0; c < num_cameras; ++c) {
    const std::string& name = frames.front().views[c].camera_name;
    CameraCalibration result;
    result.camera = name;
    result.X_BC_start = frames.front().views[c].X_BC;
    result.X_BC = result.X_BC_start;
    const Eigen::Matrix3f R = result.X_BC.linear().cast<float>();
    const Eigen::Vector3f t = result.X_BC.translation().cast<float>();
    // Each frame's returns in the crop box, thinned evenly to its share of max_points.
    std::vector<CameraPoint> points;
    const int per_frame = std::max(1, options.max_points / static_cast<int>(frames.size()));
    for (size_t f = 0; f < frames.size(); ++f) {
      if (frames[f].views.size() != num_cameras || frames[f].views[c].camera_name != name) {
        throw InputError(name, "", "frame " + std::to_string(f) + " has other cameras");
      }
      const View& view = frames[f].views[c];
      if (!view.cloud) continue;
      ++result.frames;
      std::vector<CameraPoint> in_box;
      for (const pcl::PointXYZRGB& p : view.cloud->points) {
        if (!IsReturn(p)) continue;
        if (!InBox(R * p.getVector3fMap() + t, lo, hi)) continue;
        in_box.push_back({p.getVector3fMap().cast<double>(), static_cast<int>(f),
                          model_fit::PaintClass(ClassifyColour(p.r, p.g, p.b, o.colour))});
      }
      const size_t stride = ThinningStride(in_box.size(), per_frame);
      for (size_t i = 0; i < in_box.size(); i += stride) points.push_back(in_box[i]);
    }
    Normal last;
    for (double gate : options.gates_m) {
      for (int it = 0; it < options.iterations_per_gate; ++it) {
        last = Accumulate(geometry, points, X_GB, result.X_BC, gate, options.huber_sigmas);
        if (last.paired < options.min_points) break;
        const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(last.H);
        if (ldlt.info() != Eigen::Success) break;
        const Eigen::Matrix<double, 6, 1> step = -ldlt.solve(last.g);
        if (!step.allFinite()) break;
        result.X_BC = Apply(result.X_BC, step);
        // Converged: a step of 1e-4 degrees and 1e-3 mm is far inside any sigma.
        if (step.head<3>().norm() < DegToRad(1e-4) && step.tail<3>().norm() < 1e-6) break;
      }
    }
    last = Accumulate(geometry, points, X_GB, result.X_BC, options.gates_m.back(),
                      options.huber_sigmas);
    if (last.paired < options.min_points) {
      throw InputError(name, "",
                       "sees no robot: " + std::to_string(last.paired) + " of its " +
                           std::to_string(points.size()) + " points in the crop box lie within " +
                           Fixed(1e3 * options.gates_m.back(), 0) +
                           " mm of the posed model (at least " +
                           std::to_string(options.min_points) + " needed)");
    }
    result.points = last.paired;
    result.residual_rms_mm = 1e3 * std::sqrt(last.inlier_sq_m2 / std::max(1, last.inliers));
    // The covariance s^2 H^-1, H and s^2 from the robustified residuals in noise sigmas.
    const double s2 = last.weighted_sq / std::max(1, last.paired - 6);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(last.H);
    const double smallest = eigen.eigenvalues().minCoeff();
    Eigen::Matrix<double, 6, 6> cov =
        Eigen::Matrix<double, 6, 6>::Constant(std::numeric_limits<double>::infinity());
    if (smallest > 0) cov = s2 * last.H.inverse();
    for (int k = 0; k < 3; ++k) {
      result.sigma_rotation_deg[k] = RadToDeg(std::sqrt(std::max(0.0, cov(k, k))));
      result.sigma_translation_mm[k] = 1e3 * std::sqrt(std::max(0.0, cov(3 + k, 3 + k)));
    }
    const double worst_deg = result.sigma_rotation_deg.maxCoeff(),
                 worst_mm = result.sigma_translation_mm.maxCoeff();
    if (!(worst_deg <= options.max_sigma_deg && worst_mm <= options.max_sigma_mm)) {
      throw InputError(name, "",
                       "its pose is not determined by its " + std::to_string(last.paired) +
                           " points on the robot (sigma " + Fixed(worst_deg, 3) + " deg, " +
                           Fixed(worst_mm, 2) + " mm; at most " + Fixed(options.max_sigma_deg, 3) +
                           " deg and " + Fixed(options.max_sigma_mm, 2) +
                           " mm): the view needs more of the robot, or more postures");
    }
    out.push_back(result);
  }
  return out;
}

}  // namespace cylpose::estimator
