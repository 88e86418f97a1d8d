#pragma once
// A robot of one link carrying one cylinder, for scene and visibility tests whose ray hits are
// known in closed form: radius 0.1 m, length 0.6 m along z, centred at the origin, painted red
// as paper link 3.

#include "robots/kinematic_model.h"

namespace cylpose::testing {

inline robots::KinematicModel OneCylinder() {
  robots::Visual v;
  v.type = robots::ShapeType::kCylinder;
  v.radius_m = 0.1;
  v.length_m = 0.6;
  v.paper_link = 3;
  v.rgba = {0.8, 0.1, 0.1, 1};
  robots::RobotDescription d;
  d.name = d.source = "one cylinder";
  d.links = {{"base", {v}}};
  return robots::KinematicModel(d);
}

}  // namespace cylpose::testing
