// The URDF loader (urdfdom, then our checks and the kinematic model) on arbitrary bytes:
// accepted or InputError. Seed corpus: robots/ur5/*.urdf.
#include <cstdint>
#include <string>

#include "core/error.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    const cylpose::robots::KinematicModel model(cylpose::robots::ParseUrdfString(xml, "fuzz.urdf"));
    (void)model.num_joints();
  } catch (const cylpose::InputError&) {
  }
  return 0;
}
