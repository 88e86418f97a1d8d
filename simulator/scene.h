#pragma once
// The ray-cast world: the robot's visuals (re-posed per frame without rebuilding anything), the
// floor and occluders. Boxes, cylinders and spheres, the robot's primitives as the occluders'
// (with capsules), are exact shapes intersected in closed form (simulator/internal/
// occluder_hits.h), as the floor is; meshes are Embree geometry behind a pImpl (Embree stays out
// of this header). Until session 31 the occluders, until session 33 the robot's primitives too,
// were tessellated for Embree: `exact_primitives: false` still does so for the robot (cylinders
// with `cylinder_segments` facets around, spheres as 64 x 32 UV spheres), the tests' oracle.
// Through Embree's two-level BVH a ray near the robot cost about 85 ns; in closed form a few
// dozen flops per shape its cell may hold, on eight lanes (reports/performance.md).

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "robots/kinematic_model.h"
#include "simulator/occluder.h"

namespace cylpose::simulator {

// What a pixel's ray hit. 1-8 are the paper's link numbers.
enum Label : std::uint8_t {
  kLabelNothing = 0,
  kLabelRobotOther = 9,  // a robot visual that is no paper link (a user's meshes)
  kLabelPedestal = 10,
  kLabelFloor = 11,
  kLabelOccluder = 12,
};
inline constexpr int kNumLabels = 13;

struct SceneOptions {
  bool floor{true};
  double floor_z_m{-0.7};  // the UR5's base stands 0.7 m above the floor on its pedestal
  Eigen::Vector3d floor_rgb{0.55, 0.55, 0.52};
  // false: the robot's boxes, cylinders and spheres as Embree triangles (cylinder_segments
  // facets around; 128: a chord error r (1 - cos(pi / 128)) of 0.022 mm at the UR5's largest
  // radius, 0.074 m), as before session 33; the exact shapes' test oracle.
  bool exact_primitives{true};
  int cylinder_segments{128};

  void Validate(const std::string& source) const;
};

struct RayHit {
  // The hit is at origin + t dir, in units of the ray's direction as given (Embree's t): for a
  // camera ray (x/z, y/z, 1) that is the z-depth. Meaningless when object < 0.
  float t{0};
  int object{-1};                                     // index into Scene::object(); -1: nothing
  Eigen::Vector3f normal_B{Eigen::Vector3f::Zero()};  // unit, facing the ray
};

// The floor: a 100 m square, a plane intersected analytically (Embree does not hold it).
struct FloorPlane {
  int object{-1};  // Scene::object() index; -1: the scene has no floor
  float z_m{0};
  static constexpr float kHalfSize = 50.0f;

  // Embree's t of the ray's hit (origin + t dir), infinity if none.
  float T(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir) const {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    if (object < 0 || dir.z() == 0) return kInf;
    const float t = (z_m - origin.z()) / dir.z();
    if (!(t > 0)) return kInf;
    const float x = origin.x() + t * dir.x(), y = origin.y() + t * dir.y();
    return std::abs(x) <= kHalfSize && std::abs(y) <= kHalfSize ? t : kInf;
  }
  // The hit at t (from T, or a cast limited by it that met nothing closer).
  RayHit HitAt(float t, const Eigen::Vector3f& dir) const {
    RayHit hit;
    if (t < std::numeric_limits<float>::infinity()) {
      hit.object = object;
      hit.t = t;
      hit.normal_B = Eigen::Vector3f(0, 0, dir.z() > 0 ? -1.0f : 1.0f);
    }
    return hit;
  }
  RayHit Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir) const {
    return HitAt(T(origin, dir), dir);
  }
};

class Scene {
 public:
  struct Object {
    std::uint8_t label{kLabelNothing};
    Eigen::Vector3f rgb{Eigen::Vector3f::Zero()};  // albedo
  };

  Scene(const robots::KinematicModel& model, const SceneOptions& options = {});
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;

  // Re-poses the robot: instance transforms only.
  void SetPosture(const Eigen::VectorXd& q_rad);
  // Replaces the occluders.
  void SetOccluders(const std::vector<Occluder>& occluders);

  int num_objects() const;
  const Object& object(int index) const;

  // Casts n rays from origin_B along dirs_B (any non-zero length). Safe to call from several
  // threads at once between Set* calls.
  void Intersect(const Eigen::Vector3f& origin_B, const Eigen::Vector3f* dirs_B, int n,
                 RayHit* hits) const;
  // Intersect's parts, for a caller that knows which objects a ray may meet (the renderer's
  // frustum grid). The robot's meshes (Embree): hits[i].object is -1 where they have no point
  // nearer than tfar[i] (infinity: no limit).
  void IntersectMeshes(const Eigen::Vector3f& origin_B, const Eigen::Vector3f* dirs_B,
                       const float* tfar, int n, RayHit* hits) const;
  // The exact shapes: the robot's primitives (as posed), then the occluders.
  int num_shapes() const;
  int shape_object(int i) const;     // its Scene::object() index
  int occluder_object(int i) const;  // occluder i's Scene::object() index
  // Shape i against n rays (x, y, z components apart): where it is nearer than t[j], t[j] and
  // the unit normal (facing the ray) become its, and hit[j] is 1; elsewhere hit[j] is 0.
  void IntersectShape(int i, const Eigen::Vector3f& origin_B, int n, const float* dx,
                      const float* dy, const float* dz, float* t, float* nx, float* ny, float* nz,
                      std::uint8_t* hit) const;
  // The same rays against the objects of one label alone (everything else removed): hit[i] is
  // whether ray i meets any of them. For BOP-style visible fractions.
  void IntersectLabelAlone(std::uint8_t label, const Eigen::Vector3f& origin_B,
                           const Eigen::Vector3f* dirs_B, int n, bool* hit) const;
  // Whether each ray from points_B[i] along dir_B meets a robot visual or occluder (the floor
  // is not tested): shadow rays towards a directional light. Thread-safe as Intersect.
  void Blocked(const Eigen::Vector3f* points_B, const Eigen::Vector3f& dir_B, int n,
               std::uint8_t* blocked) const;
  // Corners of the axis-aligned bounds (in B) of every object of `label` as currently posed;
  // empty when the label has no object.
  std::vector<Eigen::Vector3d> LabelBoundsCorners(std::uint8_t label) const;
  // The same for every object but the floor (robot and occluders), eight corners each.
  std::vector<Eigen::Vector3d> ObjectBoundsCorners() const;
  // Whose each box of ObjectBoundsCorners() is, as a bit: kMeshBit for the robot's meshes,
  // ShapeBit(i) for shape i's (shapes past the 30th share one).
  std::vector<std::uint32_t> ObjectBoundsBits() const;
  static constexpr std::uint32_t kMeshBit = 1;
  static constexpr std::uint32_t ShapeBit(int i) { return 2u << (i < 30 ? i : 30); }
  // What Intersect returns for a ray that meets no object of ObjectBoundsCorners() is
  // floor().Intersect(origin, dir): the floor or nothing.
  const FloorPlane& floor() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cylpose::simulator
