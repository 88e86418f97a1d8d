#include "simulator/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include <embree3/rtcore.h>
#include <tbb/task_arena.h>

#include "core/error.h"
#include "core/units.h"
#include "simulator/internal/occluder_hits.h"
#include "simulator/internal/visual_mesh.h"

namespace cylpose::simulator {
namespace {

using internal::Mesh;

Eigen::Vector3f Albedo(const Eigen::Vector4d& rgba) { return rgba.head<3>().cast<float>(); }

}  // namespace

void SceneOptions::Validate(const std::string& source) const {
  if (!std::isfinite(floor_z_m)) throw InputError(source, "floor_z_m", "must be finite");
  if (!floor_rgb.allFinite() || (floor_rgb.array() < 0).any() || (floor_rgb.array() > 1).any()) {
    throw InputError(source, "floor_rgb", "must be 3 numbers in [0, 1]");
  }
  if (cylinder_segments < 8 || cylinder_segments > 4096) {
    throw InputError(source, "cylinder_segments", "must be 8 to 4096");
  }
}

struct Scene::Impl {
  // One posed shape: its mesh in a scene of its own, instanced into the world scene and, for
  // robot visuals, into the scene of its label alone.
  struct Instance {
    RTCScene shape{nullptr};
    unsigned world_id{RTC_INVALID_GEOMETRY_ID};
    RTCGeometry world_instance{nullptr};
    RTCGeometry label_instance{nullptr};
    int object{-1};
    Eigen::AlignedBox3f bounds_G;
    Eigen::Isometry3d X_BG{Eigen::Isometry3d::Identity()};
  };

  const robots::KinematicModel* model{nullptr};
  SceneOptions options;
  RTCDevice device{nullptr};
  RTCScene world{nullptr};
  RTCScene label_alone[kNumLabels] = {};
  std::vector<Object> objects;
  std::vector<Instance> robot;    // Embree's: one per part of each meshed model visual
  std::vector<int> robot_visual;  // the model visual of each robot instance
  // Exact shapes, intersected analytically: the robot's primitives (robot_shapes of them, of
  // model visuals shape_visual), then the occluders.
  std::vector<internal::PosedShape> shapes;
  std::vector<int> shape_object;
  std::vector<int> shape_visual;
  int robot_shapes{0};
  std::vector<int> object_of_world_id;          // world geometry id -> object
  std::vector<Eigen::Matrix3f> R_BG_of_object;  // to bring instanced normals into B
  FloorPlane floor;

  Impl(const robots::KinematicModel& m, const SceneOptions& o) : model(&m), options(o) {
    // No "threads=N" here: Embree built on TBB turns it into a process-wide tbb::global_control,
    // which would also cap our own parallel loops at N threads.
    device = rtcNewDevice(nullptr);
    if (device == nullptr) throw std::runtime_error("Embree: cannot create a device");
    world = NewScene();
    if (options.floor) AddFloor();
    // One instance per part of a visual (robots::PartsOf): a mesh painted in places is as many
    // shapes as it has paints, each labelled with its paper link.
    const std::vector<robots::ModelVisual>& visuals = model->visuals();
    for (size_t v = 0; v < visuals.size(); ++v) {
      const robots::Visual& visual = visuals[v].visual;
      auto label_of = [&](const robots::VisualPart& part) -> std::uint8_t {
        const auto label = static_cast<std::uint8_t>(part.paper_link);
        if (label != 0) return label;
        return visual.name == "pedestal" ? kLabelPedestal : kLabelRobotOther;
      };
      if (visual.type != robots::ShapeType::kMesh && options.exact_primitives) {
        const robots::VisualPart part = robots::PartsOf(visual).at(0);  // a primitive's one
        shape_object.push_back(static_cast<int>(objects.size()));
        objects.push_back({label_of(part), Albedo(part.rgba)});
        R_BG_of_object.push_back(Eigen::Matrix3f::Identity());  // unread: their normals are in B
        shapes.push_back(internal::PoseShape(visual));
        shape_visual.push_back(static_cast<int>(v));
        ++robot_shapes;
        continue;
      }
      const Mesh whole = internal::VisualMesh(visual, options.cylinder_segments);
      for (const robots::VisualPart& part : robots::PartsOf(visual)) {
        const std::uint8_t label = label_of(part);
        // A primitive, or a mesh of one part, is the whole mesh: no copy.
        const bool all = part.triangles.empty() || part.triangles.size() == whole.triangles.size();
        robot.push_back(MakeInstance(all ? whole : internal::Subset(whole, part.triangles),
                                     {label, Albedo(part.rgba)}));
        robot_visual.push_back(static_cast<int>(v));
      }
    }
    SetPosture(Eigen::VectorXd::Zero(model->num_joints()));
  }

  ~Impl() {
    for (Instance& i : robot) Release(&i);
    for (RTCScene s : label_alone) {
      if (s) rtcReleaseScene(s);
    }
    rtcReleaseScene(world);
    rtcReleaseDevice(device);
  }

  RTCScene NewScene(RTCBuildQuality quality = RTC_BUILD_QUALITY_HIGH) const {
    RTCScene scene = rtcNewScene(device);
    rtcSetSceneBuildQuality(scene, quality);
    return scene;
  }

  RTCGeometry NewTriangles(const Mesh& mesh) const {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      for (int k = 0; k < 3; ++k) v[3 * i + k] = mesh.vertices[i][k];
    }
    auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0,
                                                             RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                             mesh.triangles.size()));
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k) t[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
    }
    rtcCommitGeometry(g);
    return g;
  }

  // The floor is a plane intersected analytically in Intersect, not Embree geometry: every ray
  // of a camera looking down meets it, and as geometry its box would hold every ray inside the
  // world's BVH. Out of the BVH, rays that miss the robot and occluders leave at the root.
  void AddFloor() {
    floor.object = static_cast<int>(objects.size());
    floor.z_m = static_cast<float>(options.floor_z_m);
    objects.push_back({kLabelFloor, options.floor_rgb.cast<float>()});
    R_BG_of_object.push_back(Eigen::Matrix3f::Identity());
  }

  void MapWorldId(unsigned id, int object) {
    if (object_of_world_id.size() <= id) object_of_world_id.resize(id + 1, -1);
    object_of_world_id[id] = object;
  }

  // A robot visual's part: built once, at Embree's best.
  Instance MakeInstance(const Mesh& mesh, const Object& object) {
    Instance inst;
    inst.object = static_cast<int>(objects.size());
    objects.push_back(object);
    R_BG_of_object.push_back(Eigen::Matrix3f::Identity());
    for (const auto& v : mesh.vertices) inst.bounds_G.extend(v);
    inst.shape = NewScene();
    RTCGeometry g = NewTriangles(mesh);
    rtcAttachGeometry(inst.shape, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(inst.shape);
    inst.world_instance = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst.world_instance, inst.shape);
    inst.world_id = rtcAttachGeometry(world, inst.world_instance);
    MapWorldId(inst.world_id, inst.object);
    RTCScene& alone = label_alone[object.label];
    if (alone == nullptr) alone = NewScene();
    inst.label_instance = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst.label_instance, inst.shape);
    rtcAttachGeometry(alone, inst.label_instance);
    return inst;
  }

  void Release(Instance* inst) {
    if (inst->world_instance) {
      rtcDetachGeometry(world, inst->world_id);
      object_of_world_id[inst->world_id] = -1;
      rtcReleaseGeometry(inst->world_instance);
    }
    if (inst->label_instance) rtcReleaseGeometry(inst->label_instance);
    if (inst->shape) rtcReleaseScene(inst->shape);
    *inst = Instance{};
  }

  void Place(Instance* inst, const Eigen::Isometry3d& X_BG) {
    inst->X_BG = X_BG;
    R_BG_of_object[inst->object] = X_BG.linear().cast<float>();
    // Embree's 3x4 row-major affine transform.
    float xfm[12];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) xfm[4 * r + c] = static_cast<float>(X_BG.matrix()(r, c));
    }
    for (RTCGeometry g : {inst->world_instance, inst->label_instance}) {
      if (g == nullptr) continue;
      rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, xfm);
      rtcCommitGeometry(g);
    }
  }

  // The top-level BVHs over a few dozen instances, rebuilt every frame, on the calling thread:
  // Embree would hand the build to TBB's workers, which then spin (sched_yield) for more work on
  // the cores evaluate's other frames are using.
  void CommitAll() {
    tbb::task_arena alone(1);
    alone.execute([&] {
      rtcCommitScene(world);
      for (RTCScene s : label_alone) {
        if (s) rtcCommitScene(s);
      }
    });
  }

  void SetPosture(const Eigen::VectorXd& q) {
    const std::vector<robots::PosedVisual> posed = model->PosedVisuals(q);
    for (size_t i = 0; i < robot.size(); ++i) Place(&robot[i], posed[robot_visual[i]].X_BG);
    for (int i = 0; i < robot_shapes; ++i) {
      const Eigen::Isometry3d& X_BG = posed[shape_visual[i]].X_BG;
      shapes[i].R_BO = X_BG.linear().cast<float>();
      shapes[i].p_BO = X_BG.translation().cast<float>();
    }
    if (!robot.empty()) CommitAll();
  }

  void SetOccluders(const std::vector<Occluder>& next) {
    // Occluder objects are appended after the robot's; drop the old ones.
    objects.resize(objects.size() - (shapes.size() - robot_shapes));
    R_BG_of_object.resize(objects.size());
    shapes.resize(robot_shapes);
    shape_object.resize(robot_shapes);
    for (const Occluder& o : next) {
      shape_object.push_back(static_cast<int>(objects.size()));
      objects.push_back({kLabelOccluder, o.rgb.cast<float>()});
      R_BG_of_object.push_back(Eigen::Matrix3f::Identity());  // unread: their normals are in B
      shapes.push_back(internal::PoseShape(o));
    }
  }
};

Scene::Scene(const robots::KinematicModel& model, const SceneOptions& options) {
  options.Validate("scene");
  impl_ = std::make_unique<Impl>(model, options);
}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

void Scene::SetPosture(const Eigen::VectorXd& q_rad) { impl_->SetPosture(q_rad); }

void Scene::SetOccluders(const std::vector<Occluder>& occluders) {
  for (size_t i = 0; i < occluders.size(); ++i) {
    occluders[i].Validate("occluders[" + std::to_string(i) + "]");
  }
  impl_->SetOccluders(occluders);
}

int Scene::num_objects() const { return static_cast<int>(impl_->objects.size()); }
const Scene::Object& Scene::object(int index) const { return impl_->objects.at(index); }

namespace {

// Fills a 16-wide packet from rays [first, first + count).
void FillPacket(const Eigen::Vector3f& origin, const Eigen::Vector3f* dirs, int count,
                const float* tfar, RTCRayHit16* rh, int* valid) {
  for (int k = 0; k < 16; ++k) {
    valid[k] = k < count ? -1 : 0;
    const Eigen::Vector3f d = k < count ? dirs[k] : Eigen::Vector3f::UnitZ();
    rh->ray.org_x[k] = origin.x();
    rh->ray.org_y[k] = origin.y();
    rh->ray.org_z[k] = origin.z();
    rh->ray.dir_x[k] = d.x();
    rh->ray.dir_y[k] = d.y();
    rh->ray.dir_z[k] = d.z();
    rh->ray.tnear[k] = 0.0f;
    rh->ray.tfar[k] = k < count && tfar ? tfar[k] : std::numeric_limits<float>::infinity();
    rh->ray.time[k] = 0.0f;
    rh->ray.mask[k] = ~0u;
    rh->ray.id[k] = static_cast<unsigned>(k);
    rh->ray.flags[k] = 0;
    rh->hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rh->hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
}

}  // namespace

namespace {

// Casts the rays through `scene` in coherent 16-wide packets, each ray ending at far(i) (a
// callable, or nullptr for no limit); `use(first, count, rh)` reads each packet's results.
// (rtcOccluded16 would do for hit-or-miss, but hung on instanced scenes with Embree 3.13.5 here
// in these coherent packets, so both paths intersect; Blocked's incoherent ones do not.)
template <typename Far, typename Use>
void CastPackets(RTCScene scene, const Eigen::Vector3f& origin_B, const Eigen::Vector3f* dirs_B,
                 int n, Far far, Use use) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  float tfar[16];
  for (int first = 0; first < n; first += 16) {
    const int count = std::min(16, n - first);
    if constexpr (!std::is_null_pointer_v<Far>) {
      for (int k = 0; k < count; ++k) tfar[k] = far(first + k);
    }
    FillPacket(origin_B, dirs_B + first, count, std::is_null_pointer_v<Far> ? nullptr : tfar, &rh,
               valid);
    rtcIntersect16(valid, scene, &context, &rh);
    use(first, count, rh);
  }
}

}  // namespace

const FloorPlane& Scene::floor() const { return impl_->floor; }

void Scene::IntersectMeshes(const Eigen::Vector3f& origin_B, const Eigen::Vector3f* dirs_B,
                            const float* tfar, int n, RayHit* hits) const {
  const Impl& impl = *impl_;
  if (impl.robot.empty()) {
    std::fill(hits, hits + n, RayHit{});
    return;
  }
  CastPackets(
      impl.world, origin_B, dirs_B, n, [&](int i) { return tfar[i]; },
      [&](int first, int count, const RTCRayHit16& rh) {
        for (int k = 0; k < count; ++k) {
          RayHit& out = hits[first + k];
          const Eigen::Vector3f& dir = dirs_B[first + k];
          if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
            out = RayHit{};
            continue;
          }
          const unsigned inst = rh.hit.instID[0][k];
          const unsigned id = inst != RTC_INVALID_GEOMETRY_ID ? inst : rh.hit.geomID[k];
          out.object = impl.object_of_world_id[id];
          out.t = rh.ray.tfar[k];
          Eigen::Vector3f n_B(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]);
          if (inst != RTC_INVALID_GEOMETRY_ID) {
            // Ng comes back in the instanced shape's frame; the transform is rigid, so
            // rotate it.
            n_B = impl.R_BG_of_object[out.object] * n_B;
          }
          n_B.normalize();
          if (n_B.dot(dir) > 0) n_B = -n_B;
          out.normal_B = n_B;
        }
      });
}

int Scene::num_shapes() const { return static_cast<int>(impl_->shapes.size()); }
int Scene::shape_object(int i) const { return impl_->shape_object.at(i); }
int Scene::occluder_object(int i) const { return shape_object(impl_->robot_shapes + i); }

void Scene::IntersectShape(int i, const Eigen::Vector3f& origin_B, int n, const float* dx,
                           const float* dy, const float* dz, float* t, float* nx, float* ny,
                           float* nz, std::uint8_t* hit) const {
  internal::IntersectShape(impl_->shapes.at(i), origin_B, n, dx, dy, dz, t, nx, ny, nz, hit);
}

namespace {

// A few hundred rays at a time, their directions' components apart, with room for each one's t,
// normal and hit: what the exact shapes read and write (Intersect, IntersectLabelAlone).
struct RayBatch {
  static constexpr int kSize = 256;
  std::vector<float> buffer = std::vector<float>(7 * kSize);
  float *dx = buffer.data(), *dy = dx + kSize, *dz = dy + kSize, *t = dz + kSize;
  float *nx = t + kSize, *ny = nx + kSize, *nz = ny + kSize;
  std::vector<std::uint8_t> hit = std::vector<std::uint8_t>(kSize);

  RayBatch() = default;
  RayBatch(const RayBatch&) = delete;  // the pointers are into its own buffer
  RayBatch& operator=(const RayBatch&) = delete;

  // dirs[0, m) into dx, dy, dz.
  void Load(const Eigen::Vector3f* dirs, int m) {
    for (int k = 0; k < m; ++k) {
      dx[k] = dirs[k].x();
      dy[k] = dirs[k].y();
      dz[k] = dirs[k].z();
    }
  }
};

}  // namespace

void Scene::Intersect(const Eigen::Vector3f& origin_B, const Eigen::Vector3f* dirs_B, int n,
                      RayHit* hits) const {
  const Impl& impl = *impl_;
  // The floor, then each exact shape, then the meshes nearer than all.
  RayBatch b;
  std::vector<int> object(RayBatch::kSize);
  std::vector<RayHit> robot(RayBatch::kSize);
  for (int first = 0; first < n; first += RayBatch::kSize) {
    const int m = std::min(RayBatch::kSize, n - first);
    b.Load(dirs_B + first, m);
    for (int k = 0; k < m; ++k) {
      const RayHit floor = impl.floor.Intersect(origin_B, dirs_B[first + k]);
      object[k] = floor.object;
      b.t[k] = floor.object >= 0 ? floor.t : std::numeric_limits<float>::infinity();
      b.nx[k] = floor.normal_B.x();
      b.ny[k] = floor.normal_B.y();
      b.nz[k] = floor.normal_B.z();
    }
    for (int i = 0; i < num_shapes(); ++i) {
      IntersectShape(i, origin_B, m, b.dx, b.dy, b.dz, b.t, b.nx, b.ny, b.nz, b.hit.data());
      for (int k = 0; k < m; ++k) object[k] = b.hit[k] ? impl.shape_object[i] : object[k];
    }
    IntersectMeshes(origin_B, dirs_B + first, b.t, m, robot.data());
    for (int k = 0; k < m; ++k) {
      RayHit& out = hits[first + k];
      if (robot[k].object >= 0) {
        out = robot[k];
      } else if (object[k] >= 0) {
        out.object = object[k];
        out.t = b.t[k];
        out.normal_B = Eigen::Vector3f(b.nx[k], b.ny[k], b.nz[k]);
      } else {
        out = RayHit{};
      }
    }
  }
}

void Scene::Blocked(const Eigen::Vector3f* points_B, const Eigen::Vector3f& dir_B, int n,
                    std::uint8_t* blocked) const {
  std::fill(blocked, blocked + n, std::uint8_t{0});
  for (const internal::PosedShape& shape : impl_->shapes) {
    internal::BlockedByShape(shape, n, points_B, dir_B, blocked);
  }
  if (impl_->robot.empty()) return;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  for (int first = 0; first < n; first += 16) {
    const int count = std::min(16, n - first);
    FillPacket(Eigen::Vector3f::Zero(), &dir_B, 0, nullptr, &rh, valid);
    for (int k = 0; k < count; ++k) {
      valid[k] = -1;
      rh.ray.org_x[k] = points_B[first + k].x();
      rh.ray.org_y[k] = points_B[first + k].y();
      rh.ray.org_z[k] = points_B[first + k].z();
      rh.ray.dir_x[k] = dir_B.x();
      rh.ray.dir_y[k] = dir_B.y();
      rh.ray.dir_z[k] = dir_B.z();
    }
    // Any hit will do: occlusion rays stop at the first (tfar set to -inf), where an intersection
    // goes on to the nearest. The same answer for every ray (datasets identical, lab frame 3 %
    // faster); unlike CastPackets' coherent packets, these incoherent ones do not hang on the
    // instanced scenes (every robot scene; checked with an operator too, 200 frames).
    rtcOccluded16(valid, impl_->world, &context, &rh.ray);
    for (int k = 0; k < count; ++k) {
      if (rh.ray.tfar[k] < 0) blocked[first + k] = 1;
    }
  }
}

void Scene::IntersectLabelAlone(std::uint8_t label, const Eigen::Vector3f& origin_B,
                                const Eigen::Vector3f* dirs_B, int n, bool* hit) const {
  const Impl& impl = *impl_;
  std::fill(hit, hit + n, false);
  std::vector<int> of_label;  // the robot's primitives of the label
  for (int i = 0; i < impl.robot_shapes; ++i) {
    if (impl.objects[impl.shape_object[i]].label == label) of_label.push_back(i);
  }
  if (!of_label.empty()) {
    RayBatch b;
    for (int first = 0; first < n; first += RayBatch::kSize) {
      const int m = std::min(RayBatch::kSize, n - first);
      b.Load(dirs_B + first, m);
      std::fill_n(b.t, m, std::numeric_limits<float>::infinity());
      // Each shape meets a ray, or a nearer one did: the ray meets the label either way.
      for (int i : of_label) {
        IntersectShape(i, origin_B, m, b.dx, b.dy, b.dz, b.t, b.nx, b.ny, b.nz, b.hit.data());
        for (int k = 0; k < m; ++k) hit[first + k] = hit[first + k] || b.hit[k] != 0;
      }
    }
  }
  RTCScene alone = label < kNumLabels ? impl.label_alone[label] : nullptr;
  if (alone == nullptr) return;
  CastPackets(alone, origin_B, dirs_B, n, nullptr,
              [&](int first, int count, const RTCRayHit16& rh) {
                for (int k = 0; k < count; ++k) {
                  if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) hit[first + k] = true;
                }
              });
}

namespace {

void AppendCorners(const Eigen::AlignedBox3f& bounds_G, const Eigen::Isometry3d& X_BG,
                   std::vector<Eigen::Vector3d>* corners) {
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3f corner = bounds_G.corner(static_cast<Eigen::AlignedBox3f::CornerType>(c));
    corners->push_back(X_BG * corner.cast<double>());
  }
}

void AppendCorners(const internal::PosedShape& s, std::vector<Eigen::Vector3d>* corners) {
  Eigen::Isometry3d X_BO = Eigen::Isometry3d::Identity();
  X_BO.linear() = s.R_BO.cast<double>();
  X_BO.translation() = s.p_BO.cast<double>();
  AppendCorners(s.BoundsO(), X_BO, corners);
}

}  // namespace

std::vector<Eigen::Vector3d> Scene::LabelBoundsCorners(std::uint8_t label) const {
  std::vector<Eigen::Vector3d> corners;
  for (const Impl::Instance& inst : impl_->robot) {
    if (impl_->objects[inst.object].label == label)
      AppendCorners(inst.bounds_G, inst.X_BG, &corners);
  }
  for (int i = 0; i < impl_->robot_shapes; ++i) {
    if (impl_->objects[impl_->shape_object[i]].label == label)
      AppendCorners(impl_->shapes[i], &corners);
  }
  return corners;
}

std::vector<Eigen::Vector3d> Scene::ObjectBoundsCorners() const {
  std::vector<Eigen::Vector3d> corners;
  for (const Impl::Instance& inst : impl_->robot) AppendCorners(inst.bounds_G, inst.X_BG, &corners);
  for (const internal::PosedShape& s : impl_->shapes) AppendCorners(s, &corners);
  return corners;
}

std::vector<std::uint32_t> Scene::ObjectBoundsBits() const {
  std::vector<std::uint32_t> bits(impl_->robot.size(), kMeshBit);
  for (int i = 0; i < num_shapes(); ++i) bits.push_back(ShapeBit(i));
  return bits;
}

}  // namespace cylpose::simulator
