#include "robots/signed_distance.h"

namespace cylpose::robots {

SurfaceShape SurfaceShape::Of(const Visual& visual, const DistanceFieldOptions& options) {
  SurfaceShape s;
  s.type = visual.type;
  s.radius_m = visual.radius_m;
  if (visual.type == ShapeType::kBox) s.half = visual.box_size_m / 2;
  if (visual.type == ShapeType::kCylinder) {
    s.half = Eigen::Vector3d(visual.radius_m, visual.radius_m, visual.length_m / 2);
  }
  if (visual.type == ShapeType::kMesh && visual.mesh) {
    s.field = std::make_shared<const DistanceField>(
        *visual.mesh, options, visual.mesh_path.empty() ? visual.name : visual.mesh_path);
  }
  return s;
}

}  // namespace cylpose::robots
