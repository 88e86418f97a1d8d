#pragma once
// Occluders as exact shapes, intersected analytically beside Embree (simulator/scene.cpp): a
// box, a cylinder, a capsule or a sphere is a few dozen flops a ray on eight lanes, where its
// tessellation cost Embree about 50 ns a ray through a two-level BVH (session 31,
// reports/performance.md). Internal to simulator/.

#include <cstdint>

#include <Eigen/Geometry>

#include "robots/robot_description.h"
#include "simulator/occluder.h"

namespace cylpose::simulator::internal {

// One occluder as posed: its shape in its own frame O (centred, axis z) and O's pose in B.
struct PosedShape {
  OccluderShape shape{OccluderShape::kBox};
  Eigen::Vector3f half{Eigen::Vector3f::Zero()};  // box: half edges; else (r, r, half length)
  float radius{0};
  Eigen::Matrix3f R_BO{Eigen::Matrix3f::Identity()};
  Eigen::Vector3f p_BO{Eigen::Vector3f::Zero()};

  // Axis-aligned bounds in O.
  Eigen::AlignedBox3f BoundsO() const;
};

PosedShape PoseShape(const Occluder& o);
// A robot's box, cylinder or sphere visual in its own frame (Scene::SetPosture poses it);
// std::logic_error for a mesh.
PosedShape PoseShape(const robots::Visual& primitive);

// For rays j < n from origin_B along (dx, dy, dz)[j] (any non-zero length; t in its units): where
// the shape's first point along the ray (t > 0) is nearer than t[j], t[j] becomes its t and
// (nx, ny, nz)[j] its outward unit normal in B, and hit[j] is 1; elsewhere hit[j] is 0 and the
// rest untouched. A ray starting inside the shape does not meet it.
void IntersectShape(const PosedShape& s, const Eigen::Vector3f& origin_B, int n,
                    const float* __restrict dx, const float* __restrict dy,
                    const float* __restrict dz, float* __restrict t, float* __restrict nx,
                    float* __restrict ny, float* __restrict nz, std::uint8_t* __restrict hit);

// Whether each ray from points_B[j] along dir_B meets the shape (t > 0); sets blocked[j] to 1
// where it does, leaves it elsewhere. Shadow rays.
void BlockedByShape(const PosedShape& s, int n, const Eigen::Vector3f* __restrict points_B,
                    const Eigen::Vector3f& dir_B, std::uint8_t* __restrict blocked);

}  // namespace cylpose::simulator::internal
