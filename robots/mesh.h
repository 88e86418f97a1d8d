#pragma once
// Mesh files through assimp (kept out of this header).

#include <filesystem>

#include <Eigen/Core>

#include "robots/robot_description.h"

namespace cylpose::robots {

// All triangles of all meshes in the file, in the file's root frame (node transforms applied),
// each vertex multiplied component-wise by `scale`. Throws InputError naming the file when it
// cannot be read or holds no triangles.
TriangleMesh LoadMesh(const std::filesystem::path& path,
                      const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

}  // namespace cylpose::robots
