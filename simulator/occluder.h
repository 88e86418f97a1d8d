#pragma once
// Things in the scene that are not the robot: boxes, cylinders, capsules and spheres placed by
// pose, and a simple human operator built from them. The floor and the pedestal are not here: the
// floor is part of the scene's options, the pedestal part of the robot description.

#include <vector>

#include <Eigen/Geometry>

namespace cylpose::simulator {

enum class OccluderShape { kBox, kCylinder, kCapsule, kSphere };

struct Occluder {
  OccluderShape shape{OccluderShape::kBox};
  // Box: full edge lengths along O's axes. Cylinder, capsule: radius_m and length_m along O's z
  // (a capsule's length is between its sphere centres). Sphere: radius_m.
  Eigen::Vector3d box_size_m{Eigen::Vector3d::Zero()};
  double radius_m{0.0};
  double length_m{0.0};
  Eigen::Isometry3d X_BO{Eigen::Isometry3d::Identity()};  // centred on O's origin
  Eigen::Vector3d rgb{0.55, 0.45, 0.40};

  // Throws InputError(source, "<field>", ...) naming the bad field.
  void Validate(const std::string& source) const;
};

// A frame standing at (x, y, z) (on the floor, a table top) with z up, turned yaw_rad about it.
Eigen::Isometry3d FeetFrame(double x, double y, double z, double yaw_rad);

// An upright box (kBox: size_m x, y, height) or cylinder (kCylinder: radius size_m.x() / 2, height
// size_m.z()) standing with the middle of its base at base_B, turned yaw_rad about z.
Occluder Upright(OccluderShape shape, const Eigen::Vector3d& base_B, double yaw_rad,
                 const Eigen::Vector3d& size_m, const Eigen::Vector3d& rgb);

// A standing person whose feet frame F is on the floor (z up, facing +x), `height_m` tall:
// torso, head, two upper arms, two lower arms and two legs, each a capsule or sphere, in
// clothes of a dull colour that no colour threshold for blue, red or green should take.
std::vector<Occluder> HumanOperator(const Eigen::Isometry3d& X_BF, double height_m = 1.75);
// The same person in a shirt of the given colour (a blue shirt is a colour confuser).
std::vector<Occluder> HumanOperator(const Eigen::Isometry3d& X_BF, double height_m,
                                    const Eigen::Vector3d& shirt_rgb);
// The same person with the right arm (the side of F's -y) reaching for hand_B: the upper arm
// and forearm straightened towards it, as far as they reach (0.62 m from the shoulder at
// 1.75 m), a hand at the end.
std::vector<Occluder> ReachingOperator(const Eigen::Isometry3d& X_BF, double height_m,
                                       const Eigen::Vector3d& shirt_rgb,
                                       const Eigen::Vector3d& hand_B);

// A table whose feet frame F is on the floor at the middle of its footprint (z up): a top of
// size_m (length along x, width along y, 0.04 m thick) whose upper face is height_m above the
// floor, on four legs 0.05 m square.
std::vector<Occluder> Table(const Eigen::Isometry3d& X_BF, const Eigen::Vector2d& size_m,
                            double height_m, const Eigen::Vector3d& rgb);

// Piecewise-linear interpolation of a path of poses (positions linearly, rotations by slerp) at
// s in [0, 1]; s is clamped. One waypoint gives a static pose.
Eigen::Isometry3d InterpolatePath(const std::vector<Eigen::Isometry3d>& waypoints, double s);

}  // namespace cylpose::simulator
