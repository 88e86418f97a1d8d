#pragma once
// A depth camera's intrinsics and pose. Pixel (u, v) has its centre at integer coordinates; the
// optical frame C is OpenCV's (x right, y down, z forward). X_BC is the camera's pose in the base
// frame B (base from camera).

#include <array>
#include <string>

#include <Eigen/Geometry>

namespace cylpose {

struct CameraIntrinsics {
  int width_px{512};
  int height_px{424};
  double fx_px{365.5};
  double fy_px{365.5};
  double cx_px{254.9};
  double cy_px{205.4};
  // OpenCV's (k1, k2, p1, p2, k3); all zero for an ideal pinhole.
  std::array<double, 5> distortion{};

  // Throws InputError(source, "<field>", ...) naming the first bad field.
  void Validate(const std::string& source) const;
  bool HasDistortion() const;
  bool operator==(const CameraIntrinsics& other) const;
  int num_pixels() const { return width_px * height_px; }

  // Normalized image coordinates (x/z, y/z) of the ray through pixel (u, v), distortion removed.
  Eigen::Vector2d Undistort(double u_px, double v_px) const;
  // Pixel of a point in C (z > 0), distortion applied.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_C) const;
};

// Kinect v2 depth camera (DESIGN.md section 4): 512 x 424, 70.6 x 60 degrees.
CameraIntrinsics KinectV2Intrinsics();
// Kinect v1 depth camera: 640 x 480, fx ~ 580.
CameraIntrinsics KinectV1Intrinsics();

// Throws InputError(source, field, ...) unless X is finite with an orthonormal, right-handed
// rotation (to 1e-6) and a last row of (0, 0, 0, 1).
void CheckRigidTransform(const Eigen::Matrix4d& X, const std::string& source,
                         const std::string& field);

}  // namespace cylpose
