#include "reports/overlay.h"

#include <cmath>
#include <cstdio>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/internal/png.h"

namespace cylpose::reports {

std::vector<std::uint8_t> OverlayPng(const View& view, const JointEstimate& estimate,
                                     const JointDeg& truth_deg, const std::string& caption) {
  const CameraIntrinsics& k = view.intrinsics;
  const int W = k.width_px, H = k.height_px;
  if (view.rgb.size() != static_cast<size_t>(3) * W * H) return {};
  cv::Mat image(H, W, CV_8UC3);  // BGR
  for (int i = 0; i < W * H; ++i) {
    for (int c = 0; c < 3; ++c) image.data[3 * i + c] = view.rgb[3 * i + 2 - c];
  }
  // Links 2, 3, 5 are painted blue, red, green; drawn in brighter tones of the same (BGR).
  const cv::Scalar colours[3] = {{255, 160, 60}, {60, 60, 255}, {60, 255, 60}};
  const Eigen::Isometry3d X_CB = view.X_BC.inverse();
  const auto pixel = [&](const Eigen::Vector3d& p_C) {
    const Eigen::Vector2d uv = k.Project(p_C);
    return cv::Point(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
  };
  for (int c = 0; c < 3; ++c) {
    const CylinderFit& fit = estimate.cylinders[kPaintedLinks[c]];
    if (!fit.valid) continue;
    const Eigen::Vector3d a = X_CB * fit.point_B;
    const Eigen::Vector3d b = X_CB * (fit.point_B + fit.length_m * fit.axis_B);
    if (a.z() <= 0.1 || b.z() <= 0.1) continue;  // behind or at the camera: not drawable
    const Eigen::Vector3d axis = (b - a).normalized();
    // Silhouette: the surface lines whose normal is perpendicular to the line of sight.
    Eigen::Vector3d side = axis.cross(0.5 * (a + b));
    if (side.norm() < 1e-9) continue;  // looking straight down the axis
    side = side.normalized() * fit.radius_m;
    cv::line(image, pixel(a), pixel(b), colours[c], 1, cv::LINE_AA);
    cv::line(image, pixel(a + side), pixel(b + side), colours[c], 2, cv::LINE_AA);
    cv::line(image, pixel(a - side), pixel(b - side), colours[c], 2, cv::LINE_AA);
  }
  char text[160];
  cv::putText(image, caption, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
              cv::LINE_AA);
  for (int j = 0; j < estimate.num_joints; ++j) {
    if (estimate.status[j] == JointStatus::kUnmeasurable) {
      std::snprintf(text, sizeof text, "q%d unmeasurable (true %.2f)", j + 1, truth_deg[j]);
    } else {
      std::snprintf(text, sizeof text, "q%d %.2f %s (true %.2f)", j + 1, estimate.q_deg[j],
                    ToString(estimate.status[j]), truth_deg[j]);
    }
    cv::putText(image, text, {8, 40 + 18 * j}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
                cv::LINE_AA);
  }
  return EncodePng({image.data, image.cols, image.rows, 3, 8, /*bgr=*/true});
}

}  // namespace cylpose::reports
