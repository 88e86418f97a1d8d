#pragma once
// Mesh files through assimp (kept out of this header).

#include <cstddef>
#include <filesystem>
#include <string>

#include <Eigen/Core>

#include "robots/robot_description.h"

namespace cylpose::robots {

// What a mesh may hold. Beyond these it is refused before (file size) or after (triangles,
// coordinates) assimp reads it: a robot link needs neither half a gigabyte nor a kilometre.
struct MeshLimits {
  std::size_t max_file_bytes{256u << 20};
  std::size_t max_triangles{2'000'000};
  double max_coordinate_m{20.0};  // after scaling; a file in millimetres without its scale trips it
  // CPU seconds assimp may spend reading: its PLY reader loops forever on some malformed headers
  // (tests/fuzz_regressions/fuzz_mesh/crash-assimp-ply-endless-loop). Reading the detailed UR5's
  // meshes takes well under a second; a 256 MB file, a few.
  unsigned max_read_cpu_seconds{30};
};

// All triangles of all meshes in the file, in the file's root frame (node transforms applied),
// each vertex multiplied component-wise by `scale`, with the file's materials (MeshMaterial).
// Degenerate triangles (repeated or collinear vertices) are dropped; polygons are fanned into
// triangles. Formats: STL, OBJ (with its MTL), DAE, PLY. Throws InputError naming the file when
// it is of another format, cannot be read, holds no triangles or a non-finite vertex, or
// exceeds the limits.
TriangleMesh LoadMesh(const std::filesystem::path& path,
                      const Eigen::Vector3d& scale = Eigen::Vector3d::Ones(),
                      const MeshLimits& limits = {});

// The same from bytes in memory; `hint` is the format's file extension ("stl", "obj", ...) and
// `name` names the bytes in messages. For the fuzzer and for tests.
TriangleMesh LoadMeshFromMemory(const void* data, std::size_t size, const std::string& hint,
                                const std::string& name,
                                const Eigen::Vector3d& scale = Eigen::Vector3d::Ones(),
                                const MeshLimits& limits = {});

// A closed box of 12 triangles (two a face, wound outward), centred on the origin with edges
// along the axes, `half` of each edge from the centre: the simulator's box primitive and the
// distance-field tests' mesh.
TriangleMesh BoxTriangles(const Eigen::Vector3f& half);

}  // namespace cylpose::robots
