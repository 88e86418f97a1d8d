#pragma once
// What a rig of RGB-D cameras delivers for one frame: exactly what the estimator sees, whether
// the frame was rendered by the simulator or recorded by real Kinects.
//
// PCL is only forward-declared here; code that touches the clouds includes <pcl/point_cloud.h>
// and <pcl/point_types.h> itself.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/camera.h"

namespace pcl {
struct PointXYZRGB;
template <typename PointT>
class PointCloud;
}  // namespace pcl

namespace cylpose {

using CloudXYZRGB = pcl::PointCloud<pcl::PointXYZRGB>;

struct View {
  std::string camera_name;
  CameraIntrinsics intrinsics;
  // The camera's pose as calibrated (what a real rig knows), not necessarily the true one.
  Eigen::Isometry3d X_BC{Eigen::Isometry3d::Identity()};
  // How uncertain X_BC is, where the caller knows better than the estimator's stated
  // uncertainty (a rig tracked over a sequence, estimator/rig_tracker.h): the covariance of a
  // correction (rotation vector in rad, then the camera centre's shift in m, in B) about the
  // camera's centre. Zero (the default): not given.
  Eigen::Matrix<double, 6, 6> X_BC_covariance{Eigen::Matrix<double, 6, 6>::Zero()};
  // Organized width x height cloud in the camera frame C; NaN where there is no return.
  std::shared_ptr<CloudXYZRGB> cloud;
  // Row-major images on the same grid: z-depth in millimetres (0 = no return) and 8-bit RGB.
  // Either may be empty for a recording that has only the cloud.
  std::vector<std::uint16_t> depth_mm;
  std::vector<std::uint8_t> rgb;  // 3 bytes per pixel
};

struct Observation {
  std::vector<View> views;
};

}  // namespace cylpose
