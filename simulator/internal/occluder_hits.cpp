#include "simulator/internal/occluder_hits.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/avx2_clones.h"
#include "simulator/internal/pixel_kernels.h"

namespace cylpose::simulator::internal {

Eigen::AlignedBox3f PosedShape::BoundsO() const {
  Eigen::Vector3f e = half;
  if (shape == OccluderShape::kCapsule) e.z() += radius;  // the caps' spheres
  return {-e, e};
}

PosedShape PoseShape(const Occluder& o) {
  PosedShape s;
  s.shape = o.shape;
  s.radius = static_cast<float>(o.radius_m);
  const float r = s.radius, h = static_cast<float>(o.length_m / 2);
  switch (o.shape) {
    case OccluderShape::kBox:
      s.half = (o.box_size_m / 2).cast<float>();
      break;
    case OccluderShape::kCylinder:
    case OccluderShape::kCapsule:
      s.half = Eigen::Vector3f(r, r, h);
      break;
    case OccluderShape::kSphere:
      s.half = Eigen::Vector3f(r, r, r);
      break;
  }
  s.R_BO = o.X_BO.linear().cast<float>();
  s.p_BO = o.X_BO.translation().cast<float>();
  return s;
}

PosedShape PoseShape(const robots::Visual& primitive) {
  Occluder o;  // the same shape as an occluder, at the origin
  o.box_size_m = primitive.box_size_m;
  o.radius_m = primitive.radius_m;
  o.length_m = primitive.length_m;
  switch (primitive.type) {
    case robots::ShapeType::kBox:
      o.shape = OccluderShape::kBox;
      break;
    case robots::ShapeType::kCylinder:
      o.shape = OccluderShape::kCylinder;
      break;
    case robots::ShapeType::kSphere:
      o.shape = OccluderShape::kSphere;
      break;
    case robots::ShapeType::kMesh:
      throw std::logic_error("PoseShape: a mesh is no primitive");
  }
  return PoseShape(o);
}

namespace {

// The entry t (infinity where none) of a ray o + t d, d = (x, y, z), into the shape in O, and the
// unnormalized outward normal there.
struct Entry {
  float t, nx, ny, nz;
};

constexpr float kInf = std::numeric_limits<float>::infinity();

// The nearer root of A t^2 + 2 B t + C (A > 0) where it is positive and real, else infinity,
// given its discriminant B^2 - A C. For the ray o + t d against a sphere of radius r about c that
// is |d|^2 r^2 - |d x (o - c)|^2 (Lagrange's identity), computed so: B^2 and A C are each about
// the square of the camera's distance and their difference of the shape's size, which in float
// lost t to cancellation (25 um at 2 m for rays at 20 degrees to a cylinder's axis).
[[gnu::always_inline]] inline float NearRoot(float A, float B, float disc) {
  const float t = (-B - std::sqrt(std::max(disc, 0.0f))) / A;
  return AllOf(disc >= 0, A > 0, t > 0) ? t : kInf;
}

// |d x p|^2.
[[gnu::always_inline]] inline float CrossSquared(float x, float y, float z, float px, float py,
                                                 float pz) {
  const float cx = y * pz - z * py, cy = z * px - x * pz, cz = x * py - y * px;
  return cx * cx + cy * cy + cz * cz;
}

template <OccluderShape kShape>
[[gnu::always_inline]] inline Entry EntryOf(const Eigen::Vector3f& o, const Eigen::Vector3f& e,
                                            float r, float x, float y, float z) {
  if constexpr (kShape == OccluderShape::kBox) {
    const float ix = 1.0f / x, iy = 1.0f / y, iz = 1.0f / z;
    const float x1 = (-e.x() - o.x()) * ix, x2 = (e.x() - o.x()) * ix;
    const float y1 = (-e.y() - o.y()) * iy, y2 = (e.y() - o.y()) * iy;
    const float z1 = (-e.z() - o.z()) * iz, z2 = (e.z() - o.z()) * iz;
    const float lx = std::min(x1, x2), ly = std::min(y1, y2), lz = std::min(z1, z2);
    const float hx = std::max(x1, x2), hy = std::max(y1, y2), hz = std::max(z1, z2);
    const float enter = std::max(lx, std::max(ly, lz));
    const float exit = std::min(hx, std::min(hy, hz));
    const bool hit = AllOf(enter <= exit, enter > 0);
    const bool on_x = lx == enter, on_y = !on_x && ly == enter, on_z = !on_x && !on_y;
    return {hit ? enter : kInf, on_x ? (x > 0 ? -1.0f : 1.0f) : 0.0f,
            on_y ? (y > 0 ? -1.0f : 1.0f) : 0.0f, on_z ? (z > 0 ? -1.0f : 1.0f) : 0.0f};
  } else if constexpr (kShape == OccluderShape::kSphere) {
    const float a = x * x + y * y + z * z;
    const float t = NearRoot(a, o.x() * x + o.y() * y + o.z() * z,
                             a * (r * r) - CrossSquared(x, y, z, o.x(), o.y(), o.z()));
    return {t, o.x() + t * x, o.y() + t * y, o.z() + t * z};
  } else {  // the side of the cylinder |z| <= h, then the caps: discs or spheres
    const float h = e.z();
    const float axy = x * x + y * y, bxy = o.x() * x + o.y() * y;
    const float cross = x * o.y() - y * o.x();
    float t = NearRoot(axy, bxy, axy * (r * r) - cross * cross);
    t = std::abs(o.z() + t * z) <= h ? t : kInf;
    float top, bottom;
    if constexpr (kShape == OccluderShape::kCylinder) {
      const float iz = 1.0f / z;
      top = (h - o.z()) * iz;
      bottom = (-h - o.z()) * iz;
      const float tx = o.x() + top * x, ty = o.y() + top * y;
      const float bx = o.x() + bottom * x, by = o.y() + bottom * y;
      top = AllOf(top > 0, tx * tx + ty * ty <= r * r) ? top : kInf;
      bottom = AllOf(bottom > 0, bx * bx + by * by <= r * r) ? bottom : kInf;
    } else {
      const float a = axy + z * z;
      const float ot = o.z() - h, ob = o.z() + h;
      top = NearRoot(a, bxy + ot * z, a * (r * r) - CrossSquared(x, y, z, o.x(), o.y(), ot));
      bottom = NearRoot(a, bxy + ob * z, a * (r * r) - CrossSquared(x, y, z, o.x(), o.y(), ob));
    }
    const bool side = AllOf(t <= top, t <= bottom);
    const bool up = !side && top <= bottom;
    const float best = side ? t : (up ? top : bottom);
    const float px = o.x() + best * x, py = o.y() + best * y, pz = o.z() + best * z;
    if constexpr (kShape == OccluderShape::kCylinder) {
      return {best, side ? px : 0.0f, side ? py : 0.0f, side ? 0.0f : (up ? 1.0f : -1.0f)};
    } else {
      return {best, px, py, side ? 0.0f : (up ? pz - h : pz + h)};
    }
  }
}

template <OccluderShape kShape>
[[gnu::always_inline]] inline void IntersectShapeOf(const PosedShape& s, const Eigen::Vector3f& o,
                                                    int n, const float* __restrict dx,
                                                    const float* __restrict dy,
                                                    const float* __restrict dz, float* __restrict t,
                                                    float* __restrict nx, float* __restrict ny,
                                                    float* __restrict nz,
                                                    std::uint8_t* __restrict hit) {
  const Eigen::Matrix3f A = s.R_BO.transpose();  // B to O
  const Eigen::Matrix3f& B = s.R_BO;
  const Eigen::Vector3f e = s.half;
  const float r = s.radius;
  for (int j = 0; j < n; ++j) {
    const float x = A(0, 0) * dx[j] + A(0, 1) * dy[j] + A(0, 2) * dz[j];
    const float y = A(1, 0) * dx[j] + A(1, 1) * dy[j] + A(1, 2) * dz[j];
    const float z = A(2, 0) * dx[j] + A(2, 1) * dy[j] + A(2, 2) * dz[j];
    const Entry in = EntryOf<kShape>(o, e, r, x, y, z);
    const float mx = B(0, 0) * in.nx + B(0, 1) * in.ny + B(0, 2) * in.nz;
    const float my = B(1, 0) * in.nx + B(1, 1) * in.ny + B(1, 2) * in.nz;
    const float mz = B(2, 0) * in.nx + B(2, 1) * in.ny + B(2, 2) * in.nz;
    const float inv = 1.0f / std::sqrt(mx * mx + my * my + mz * mz);
    const bool nearer = in.t < t[j];  // infinity (no entry) is never nearer
    t[j] = nearer ? in.t : t[j];
    nx[j] = nearer ? mx * inv : nx[j];
    ny[j] = nearer ? my * inv : ny[j];
    nz[j] = nearer ? mz * inv : nz[j];
    hit[j] = nearer;
  }
}

template <OccluderShape kShape>
[[gnu::always_inline]] inline void BlockedByShapeOf(const PosedShape& s, int n,
                                                    const Eigen::Vector3f* __restrict points_B,
                                                    const Eigen::Vector3f& dir_B,
                                                    std::uint8_t* __restrict blocked) {
  const Eigen::Matrix3f R_OB = s.R_BO.transpose();
  const Eigen::Vector3f d = R_OB * dir_B;
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3f o = R_OB * (points_B[j] - s.p_BO);
    const Entry in = EntryOf<kShape>(o, s.half, s.radius, d.x(), d.y(), d.z());
    blocked[j] = in.t < kInf ? 1 : blocked[j];
  }
}

}  // namespace

CYLPOSE_AVX2_CLONES void BlockedByShape(const PosedShape& s, int n,
                                        const Eigen::Vector3f* __restrict points_B,
                                        const Eigen::Vector3f& dir_B,
                                        std::uint8_t* __restrict blocked) {
  switch (s.shape) {
    case OccluderShape::kBox:
      return BlockedByShapeOf<OccluderShape::kBox>(s, n, points_B, dir_B, blocked);
    case OccluderShape::kCylinder:
      return BlockedByShapeOf<OccluderShape::kCylinder>(s, n, points_B, dir_B, blocked);
    case OccluderShape::kCapsule:
      return BlockedByShapeOf<OccluderShape::kCapsule>(s, n, points_B, dir_B, blocked);
    case OccluderShape::kSphere:
      return BlockedByShapeOf<OccluderShape::kSphere>(s, n, points_B, dir_B, blocked);
  }
}

CYLPOSE_AVX2_CLONES void IntersectShape(const PosedShape& s, const Eigen::Vector3f& origin_B, int n,
                                        const float* __restrict dx, const float* __restrict dy,
                                        const float* __restrict dz, float* __restrict t,
                                        float* __restrict nx, float* __restrict ny,
                                        float* __restrict nz, std::uint8_t* __restrict hit) {
  const Eigen::Vector3f o = s.R_BO.transpose() * (origin_B - s.p_BO);
  switch (s.shape) {
    case OccluderShape::kBox:
      return IntersectShapeOf<OccluderShape::kBox>(s, o, n, dx, dy, dz, t, nx, ny, nz, hit);
    case OccluderShape::kCylinder:
      return IntersectShapeOf<OccluderShape::kCylinder>(s, o, n, dx, dy, dz, t, nx, ny, nz, hit);
    case OccluderShape::kCapsule:
      return IntersectShapeOf<OccluderShape::kCapsule>(s, o, n, dx, dy, dz, t, nx, ny, nz, hit);
    case OccluderShape::kSphere:
      return IntersectShapeOf<OccluderShape::kSphere>(s, o, n, dx, dy, dz, t, nx, ny, nz, hit);
  }
}

}  // namespace cylpose::simulator::internal
