#include "robots/signed_distance.h"

namespace cylpose::robots {

SurfaceShape SurfaceShape::Of(const Visual& visual) {
  SurfaceShape s;
  s.type = visual.type;
  s.radius_m = visual.radius_m;
  if (visual.type == ShapeType::kBox) s.half = visual.box_size_m / 2;
  if (visual.type == ShapeType::kCylinder) {
    s.half = Eigen::Vector3d(visual.radius_m, visual.radius_m, visual.length_m / 2);
  }
  return s;
}

}  // namespace cylpose::robots
