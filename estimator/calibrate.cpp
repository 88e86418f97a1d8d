#include "estimator/calibrate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/units.h"
#include "estimator/internal/camera_fit.h"
#include "estimator/internal/pcl_stages.h"
#include "robots/kinematic_model.h"

namespace cylpose::estimator {
namespace {

using model_fit::CameraPoint;
using model_fit::FitGeometry;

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
    const Eigen::Matrix3f R = result.X_BC_start.linear().cast<float>();
    const Eigen::Vector3f t = result.X_BC_start.translation().cast<float>();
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
    model_fit::CameraFitOptions fit;
    fit.gates_m = options.gates_m;
    fit.iterations_per_gate = options.iterations_per_gate;
    fit.huber_sigmas = options.huber_sigmas;
    fit.min_points = options.min_points;
    const model_fit::CameraFit pose =
        model_fit::FitCameraPose(geometry, points, X_GB, result.X_BC_start, fit);
    if (pose.paired < options.min_points) {
      char text[200];
      std::snprintf(text, sizeof text,
                    "sees no robot: %d of its %zu points in the crop box lie within %.0f mm of "
                    "the posed model (at least %d needed)",
                    pose.paired, points.size(), 1e3 * options.gates_m.back(), options.min_points);
      throw InputError(name, "", text);
    }
    result.X_BC = pose.X_BC;
    result.points = pose.paired;
    result.residual_rms_mm = 1e3 * pose.residual_rms_m;
    for (int k = 0; k < 3; ++k) {
      result.sigma_rotation_deg[k] = RadToDeg(std::sqrt(std::max(0.0, pose.covariance(k, k))));
      result.sigma_translation_mm[k] =
          1e3 * std::sqrt(std::max(0.0, pose.covariance(3 + k, 3 + k)));
    }
    const double worst_deg = result.sigma_rotation_deg.maxCoeff(),
                 worst_mm = result.sigma_translation_mm.maxCoeff();
    if (!(worst_deg <= options.max_sigma_deg && worst_mm <= options.max_sigma_mm)) {
      char text[240];
      std::snprintf(text, sizeof text,
                    "its pose is not determined by its %d points on the robot (sigma %.3f deg, "
                    "%.2f mm; at most %.3f deg and %.2f mm): the view needs more of the robot, "
                    "or more postures",
                    pose.paired, worst_deg, worst_mm, options.max_sigma_deg, options.max_sigma_mm);
      throw InputError(name, "", text);
    }
    out.push_back(result);
  }
  return out;
}

}  // namespace cylpose::estimator
