#include "simulator/rig.h"

#include <cmath>
#include <set>

#include "core/error.h"
#include "core/units.h"
#include "simulator/random.h"

namespace cylpose::simulator {

void Rig::Validate(const std::string& source) const {
  if (cameras.empty()) throw InputError(source, "cameras", "need at least one camera");
  std::set<std::string> names;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const std::string field = "cameras[" + std::to_string(i) + "]";
    if (cameras[i].name.empty()) throw InputError(source, field + ".name", "must not be empty");
    if (!names.insert(cameras[i].name).second) {
      throw InputError(source, field + ".name", "duplicate camera name '" + cameras[i].name + "'");
    }
    cameras[i].sensor.Validate(source + ": " + field);
    CheckRigidTransform(cameras[i].X_BC.matrix(), source, field + ".X_BC");
  }
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& p_B, const Eigen::Vector3d& target_B,
                         const Eigen::Vector3d& up_B) {
  const Eigen::Vector3d z = (target_B - p_B).normalized();
  Eigen::Vector3d x = z.cross(up_B);  // right
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // down
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = p_B;
  return X;
}

Rig PaperRig(const SensorModel& sensor) {
  constexpr double kCamera2AlongZ_m = 2.95;
  const double floor_to_base = 0.7;
  Rig rig;
  // Camera 1: x along base x, y down (-z), so z (viewing direction) along +y. Its distance puts
  // the nearest arm surface about 1.29 m away over the paper's postures.
  RigCamera c1{"camera1", sensor, Eigen::Isometry3d::Identity()};
  c1.X_BC.linear() << 1, 0, 0,  //
      0, 0, 1,                  //
      0, -1, 0;
  c1.X_BC.translation() = Eigen::Vector3d(0.0, -1.55, 1.333 - floor_to_base);
  // Camera 2: the paper's 1.24 m along camera 1's z would put it 0.26 m from the arm in the q2
  // sweep (the arm reaches 0.82 m along +x there), so it could not see the whole arm; it stands
  // across the arm instead ("two opposite cameras"), 1.22 m along camera 1's x as the paper says
  // and 2.95 m along its z, which puts its nearest arm axis 1.46 m away (the paper: about 1.4 m).
  RigCamera c2{"camera2", sensor, Eigen::Isometry3d::Identity()};
  const Eigen::Vector3d p2 = c1.X_BC.translation() + 1.22 * c1.X_BC.linear().col(0) +
                             kCamera2AlongZ_m * c1.X_BC.linear().col(2);
  c2.X_BC = LookAt(Eigen::Vector3d(p2.x(), p2.y(), 1.273 - floor_to_base),
                   Eigen::Vector3d(-0.25, -0.1, 0.25));
  rig.cameras = {c1, c2};
  return rig;
}

void CalibrationError::Validate(const std::string& source) const {
  if (!(std::isfinite(rotation_deg) && rotation_deg >= 0 && rotation_deg <= 90)) {
    throw InputError(source, "rotation_deg", "must be in [0, 90]");
  }
  if (!(std::isfinite(translation_m) && translation_m >= 0 && translation_m <= 10)) {
    throw InputError(source, "translation_m", "must be in [0, 10]");
  }
}

Rig PerturbRig(const Rig& nominal, const CalibrationError& error, std::uint64_t seed) {
  error.Validate("calibration_error");
  Rig rig = nominal;
  if (error.IsZero()) return rig;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const CounterRng rng(StreamKey(seed, 0xca11b, c));
    Eigen::Vector3d axis(rng.Normal(0), rng.Normal(1), rng.Normal(2));
    axis.normalize();
    const double angle = DegToRad(error.rotation_deg) * rng.Normal(3);
    const Eigen::Vector3d dt =
        error.translation_m * Eigen::Vector3d(rng.Normal(4), rng.Normal(5), rng.Normal(6));
    Eigen::Isometry3d& X = rig.cameras[c].X_BC;
    X.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * X.linear();
    X.translation() += dt;
  }
  return rig;
}

}  // namespace cylpose::simulator
