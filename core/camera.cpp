#include "core/camera.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace cylpose {
namespace {

Eigen::Vector2d Distort(const std::array<double, 5>& d, const Eigen::Vector2d& xy) {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  return {x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x),
          y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y};
}

}  // namespace

void CameraIntrinsics::Validate(const std::string& source) const {
  auto positive = [&](double value, const char* field) {
    if (!(std::isfinite(value) && value > 0)) {
      std::ostringstream what;
      what << "must be > 0, got " << value;
      throw InputError(source, field, what.str());
    }
  };
  if (width_px <= 0 || width_px > 16384) {
    throw InputError(source, "width_px", "must be 1 to 16384, got " + std::to_string(width_px));
  }
  if (height_px <= 0 || height_px > 16384) {
    throw InputError(source, "height_px", "must be 1 to 16384, got " + std::to_string(height_px));
  }
  positive(fx_px, "fx_px");
  positive(fy_px, "fy_px");
  if (!std::isfinite(cx_px)) throw InputError(source, "cx_px", "must be finite");
  if (!std::isfinite(cy_px)) throw InputError(source, "cy_px", "must be finite");
  for (double d : distortion) {
    if (!std::isfinite(d)) throw InputError(source, "distortion", "must be finite");
  }
}

bool CameraIntrinsics::HasDistortion() const {
  for (double d : distortion) {
    if (d != 0) return true;
  }
  return false;
}

bool CameraIntrinsics::operator==(const CameraIntrinsics& o) const {
  return width_px == o.width_px && height_px == o.height_px && fx_px == o.fx_px &&
         fy_px == o.fy_px && cx_px == o.cx_px && cy_px == o.cy_px && distortion == o.distortion;
}

Eigen::Vector2d CameraIntrinsics::Undistort(double u_px, double v_px) const {
  const Eigen::Vector2d distorted((u_px - cx_px) / fx_px, (v_px - cy_px) / fy_px);
  if (!HasDistortion()) return distorted;
  // Fixed-point iteration, as OpenCV's undistortPoints: converges for the mild distortion of
  // depth cameras; 20 rounds reach double precision there.
  Eigen::Vector2d xy = distorted;
  for (int i = 0; i < 20; ++i) xy += distorted - Distort(distortion, xy);
  return xy;
}

Eigen::Vector2d CameraIntrinsics::Project(const Eigen::Vector3d& p_C) const {
  const Eigen::Vector2d xy = Distort(distortion, p_C.head<2>() / p_C.z());
  return {fx_px * xy.x() + cx_px, fy_px * xy.y() + cy_px};
}

CameraIntrinsics KinectV2Intrinsics() { return CameraIntrinsics{}; }

CameraIntrinsics KinectV1Intrinsics() {
  CameraIntrinsics k;
  k.width_px = 640;
  k.height_px = 480;
  k.fx_px = k.fy_px = 580.0;
  k.cx_px = 319.5;
  k.cy_px = 239.5;
  return k;
}

void CheckRigidTransform(const Eigen::Matrix4d& X, const std::string& source,
                         const std::string& field) {
  if (!X.allFinite()) throw InputError(source, field, "is not finite");
  if ((X.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    throw InputError(source, field, "last row must be 0 0 0 1");
  }
  const Eigen::Matrix3d R = X.topLeftCorner<3, 3>();
  const double orthonormality = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (orthonormality > 1e-6 || R.determinant() < 0) {
    std::ostringstream what;
    what << "is not a rigid transform (|R^T R - I| = " << orthonormality
         << ", det R = " << R.determinant() << ")";
    throw InputError(source, field, what.str());
  }
}

}  // namespace cylpose
