#pragma once
// A rig of depth cameras with their poses, the paper's two-Kinect rig, and calibration error.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "simulator/sensor.h"

namespace cylpose::simulator {

struct RigCamera {
  std::string name;
  SensorModel sensor;
  Eigen::Isometry3d X_BC{Eigen::Isometry3d::Identity()};
};

struct Rig {
  std::vector<RigCamera> cameras;

  // Names unique and non-empty, sensors valid, poses rigid.
  void Validate(const std::string& source) const;
};

// X_BC of a camera at p_B looking at target_B, its image "up" as close to `up_B` as possible
// (OpenCV optical frame: z forward, y down).
Eigen::Isometry3d LookAt(const Eigen::Vector3d& p_B, const Eigen::Vector3d& target_B,
                         const Eigen::Vector3d& up_B = Eigen::Vector3d::UnitZ());

// The paper's rig (DESIGN.md section 3), reconstructed: camera 1 level, 1.333 m above the floor
// (0.633 m above the base), x axis along the base's x (joint 1's zero direction), image
// vertical along link 1, looking along +y; camera 2 1.273 m above the floor, 1.22 m along camera
// 1's x and 1.24 m along its z from camera 1, turned to look at the arm.
Rig PaperRig(const SensorModel& sensor = KinectV2Sensor());

// Calibration error: per camera, a rotation about a random axis by an angle drawn from
// N(0, rotation_deg^2) and a translation with each component from N(0, translation_m^2).
struct CalibrationError {
  double rotation_deg{0.0};
  double translation_m{0.0};
  void Validate(const std::string& source) const;
  bool IsZero() const { return rotation_deg == 0 && translation_m == 0; }
};

// The rig the scene is really seen from, given the nominal (calibrated) one; draws from
// (seed, camera index) only, so a rig stays miscalibrated the same way over all frames.
Rig PerturbRig(const Rig& nominal, const CalibrationError& error, std::uint64_t seed);

}  // namespace cylpose::simulator
