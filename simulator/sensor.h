#pragma once
// Depth-camera models: intrinsics, range, depth quantisation, noise and colour, with defaults
// from DESIGN.md section 4 (Kinect v2; Kinect v1 as the second profile), and their noise
// formulas. simulator/view_renderer.h renders a view of a Scene through one, in the order its
// header lists.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/observation.h"
#include "simulator/scene.h"

namespace cylpose::simulator {

enum class AxialNoise { kNone, kKinectV2, kKinectV1 };
enum class DepthQuantisation { kMillimetre, kDisparity };

// "none", "kinect_v2", "kinect_v1"; InputError(source, field, ...) for anything else.
AxialNoise ParseAxialNoise(const std::string& name, const std::string& source,
                           const std::string& field);
const char* ToString(AxialNoise model);

struct NoiseOptions {
  AxialNoise axial{AxialNoise::kKinectV2};
  double axial_scale{1.0};  // multiplies the model's sigma (robustness sweeps)
  bool lateral{true};       // sigma_L[px] = 0.8 + 0.035 theta / (pi/2 - theta) (Nguyen 2012)
  bool flying_pixels{true};
  double flying_edge_m{0.05};      // a depth jump to a 4-neighbour above this is an edge
  double flying_probability{0.5};  // chance an edge pixel becomes a mixed pixel
  bool dropouts{true};
  double amplitude_threshold{0.02};  // albedo cos(theta) / z^2 [1/m^2] below this: no return
  double amplitude_noise{0.2};       // relative sigma of the amplitude
  double colour_sigma{3.0};          // 8-bit levels
  bool quantise{true};

  static NoiseOptions None();  // every part off: exact depth, pixel centres, clean colour
  void Validate(const std::string& source) const;
};

struct SensorModel {
  std::string name{"kinect_v2"};
  CameraIntrinsics intrinsics;
  double min_range_m{0.5};
  double max_range_m{4.5};
  DepthQuantisation quantisation{DepthQuantisation::kMillimetre};
  // Kinect v1: depth from disparity d = fx b / z, quantised to `disparity_step_px`.
  double disparity_baseline_m{0.075};
  double disparity_step_px{1.0 / 8};
  NoiseOptions noise;
  Eigen::Vector3d light_direction_B{0.3, 0.2, -1.0};  // where light travels; normalised on use
  double ambient{0.35};
  double diffuse{0.65};

  void Validate(const std::string& source) const;
};

SensorModel KinectV2Sensor();
SensorModel KinectV1Sensor();
// "kinect_v2" or "kinect_v1"; InputError(source, field, ...) otherwise.
SensorModel SensorByName(const std::string& name, const std::string& source,
                         const std::string& field);

// The model's axial sigma in metres at depth z and incidence angle theta.
double AxialSigmaM(AxialNoise model, double z_m, double theta_rad);
double LateralSigmaPx(double theta_rad);

}  // namespace cylpose::simulator
