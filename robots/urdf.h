#pragma once
// Reading URDF with urdfdom into a RobotDescription.
//
// Supported: revolute, continuous and fixed joints; box, cylinder, sphere and mesh visuals (STL,
// OBJ, DAE, PLY: robots/mesh.h). Mesh file names resolve as
//   package://PKG/REST  ->  ROOT/PKG/REST for the first ROOT of `package_search_path`, then of
//                           the URDF's folder and its ancestors, where that file exists;
//   file:///ABS         ->  /ABS;
//   RELATIVE            ->  the URDF's folder / RELATIVE.
// Every problem is an InputError naming the file and the element.

#include <filesystem>
#include <string>
#include <vector>

#include "robots/robot_description.h"

namespace cylpose::robots {

struct UrdfOptions {
  // Extra roots for package:// look-ups, searched before the URDF's own folder and ancestors.
  std::vector<std::filesystem::path> package_search_path;
  // Load mesh files (true) or only resolve and check that they exist (false).
  bool load_meshes{true};
};

RobotDescription ParseUrdfFile(const std::filesystem::path& path, const UrdfOptions& options = {});

// `source_name` names the string in messages; `base_dir` stands in for the URDF's folder when
// resolving relative and package:// mesh paths.
RobotDescription ParseUrdfString(const std::string& xml,
                                 const std::string& source_name = "<string>",
                                 const std::filesystem::path& base_dir = {},
                                 const UrdfOptions& options = {});

// robots/<name>/<name>.urdf in this source tree, e.g. ShippedUrdfPath("ur5").
std::filesystem::path ShippedUrdfPath(const std::string& name);

}  // namespace cylpose::robots
