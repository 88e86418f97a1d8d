#pragma once
// A scene with edges, dark links, grazing surfaces and links that shade each other, for the
// renderer's noise and colour tests: the shipped UR5 folded, seen from the paper rig's first
// camera (seed 3, frame 7 unless asked otherwise).

#include <Eigen/Core>

#include "core/units.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"
#include "simulator/rig.h"
#include "simulator/scene.h"
#include "simulator/view_renderer.h"

namespace cylpose::testing {

struct Ur5View {
  robots::KinematicModel robot{robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5"))};
  simulator::Scene scene;
  simulator::Rig rig = simulator::PaperRig();
  explicit Ur5View(const simulator::SceneOptions& options = {}) : scene(robot, options) {
    Eigen::VectorXd q(6);
    q << DegToRad(20), DegToRad(-70), DegToRad(50), DegToRad(-90), DegToRad(30), 0;
    scene.SetPosture(q);
  }
  simulator::RenderedView Render(const simulator::SensorModel& sensor, int frame = 7,
                                 int camera = 0) const {
    return simulator::RenderView(scene, sensor, rig.cameras[0].X_BC, 3, frame, camera);
  }
  int width() const { return rig.cameras[0].sensor.intrinsics.width_px; }
};

}  // namespace cylpose::testing
