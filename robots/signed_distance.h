#pragma once
// The signed distance from a point to a visual's surface, in the visual's geometry frame G
// (negative inside), and its gradient: what a model-based fit pairs points with. Closed forms for
// the primitives (box, cylinder, sphere); a mesh's from its DistanceField, sampled once when the
// shape is made (robots/distance_field.h). The closest point on the surface is p - d n.

#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/Core>

#include "robots/distance_field.h"
#include "robots/robot_description.h"

namespace cylpose::robots {

// A visual's shape reduced to what its distance needs, computed once per visual.
struct SurfaceShape {
  ShapeType type{ShapeType::kBox};
  Eigen::Vector3d half{Eigen::Vector3d::Zero()};  // box: half edges; cylinder: (r, r, L / 2)
  double radius_m{0};
  std::shared_ptr<const DistanceField> field;  // mesh

  // A mesh visual's field is built here (the visual's mesh must be loaded), which takes about a
  // second for a link of a few thousand triangles: make shapes once per model.
  static SurfaceShape Of(const Visual& visual, const DistanceFieldOptions& options = {});
  // Whether SignedDistance is defined: a primitive, or a mesh whose mesh was loaded.
  bool has_distance() const { return type != ShapeType::kMesh || field != nullptr; }
};

// A mesh's field sample at p_G asked for ahead of SignedDistance (DistanceField::Prefetch); nothing
// for a primitive.
inline void PrefetchDistance(const SurfaceShape& s, const Eigen::Vector3d& p_G) {
  if (s.type == ShapeType::kMesh && s.field) s.field->Prefetch(p_G);
}

namespace signed_distance_internal {

// The distance, and with kGradient its gradient into *n: the distance by the same operations
// either way.
template <bool kGradient>
inline double Of(const SurfaceShape& s, const Eigen::Vector3d& p, Eigen::Vector3d* n) {
  switch (s.type) {
    case ShapeType::kCylinder: {
      const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
      const double dr = rho - s.radius_m, dz = std::abs(p.z()) - s.half.z();
      auto radial = [&] {
        return rho > 1e-12 ? Eigen::Vector3d(p.x() / rho, p.y() / rho, 0)
                           : Eigen::Vector3d::UnitX();
      };
      const Eigen::Vector3d axial(0, 0, p.z() >= 0 ? 1.0 : -1.0);
      if (dr > 0 && dz > 0) {  // beyond the rim: distance to the circle
        const double d = std::sqrt(dr * dr + dz * dz);
        if constexpr (kGradient) *n = (dr * radial() + dz * axial) / d;
        return d;
      }
      if (dr > dz) {
        if constexpr (kGradient) *n = radial();
        return dr;
      }
      if constexpr (kGradient) *n = axial;
      return dz;
    }
    case ShapeType::kBox: {
      const Eigen::Vector3d q = p.cwiseAbs() - s.half;
      const Eigen::Vector3d outside = q.cwiseMax(0.0);
      const double d = outside.norm();
      const Eigen::Vector3d sign(p.x() >= 0 ? 1 : -1, p.y() >= 0 ? 1 : -1, p.z() >= 0 ? 1 : -1);
      if (d > 0) {
        if constexpr (kGradient) *n = sign.cwiseProduct(outside) / d;
        return d;
      }
      int axis = 0;
      q.maxCoeff(&axis);
      if constexpr (kGradient) {
        *n = Eigen::Vector3d::Zero();
        (*n)[axis] = sign[axis];
      }
      return q[axis];
    }
    case ShapeType::kSphere: {
      const double r = p.norm();
      if constexpr (kGradient) *n = r > 1e-12 ? Eigen::Vector3d(p / r) : Eigen::Vector3d::UnitX();
      return r - s.radius_m;
    }
    case ShapeType::kMesh:
      if (s.field) {
        Eigen::Vector3d unused;
        return s.field->Sample(p, kGradient ? n : &unused);
      }
      break;
  }
  if constexpr (kGradient) *n = Eigen::Vector3d::Zero();
  return std::numeric_limits<double>::infinity();
}

}  // namespace signed_distance_internal

// Signed distance from p_G to the shape's surface (negative inside) and its gradient n_G (unit);
// +infinity and a zero gradient for a mesh that has no field. Inline: a fit calls it for every
// point and candidate surface, millions of times a frame.
inline double SignedDistance(const SurfaceShape& s, const Eigen::Vector3d& p, Eigen::Vector3d* n) {
  return signed_distance_internal::Of<true>(s, p, n);
}

// The signed distance alone, the same value (a primitive's gradient costs two or three
// divisions that a caller testing the distance alone does not need).
inline double SignedDistance(const SurfaceShape& s, const Eigen::Vector3d& p) {
  return signed_distance_internal::Of<false>(s, p, nullptr);
}

}  // namespace cylpose::robots
