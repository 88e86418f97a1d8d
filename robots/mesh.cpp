#include "robots/mesh.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "core/error.h"

namespace cylpose::robots {
namespace {

void AppendNode(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent_transform,
                const Eigen::Vector3d& scale, TriangleMesh* out) {
  const aiMatrix4x4 transform = parent_transform * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    const int first = static_cast<int>(out->vertices_G_m.size());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = transform * mesh.mVertices[v];
      out->vertices_G_m.emplace_back(static_cast<float>(p.x * scale.x()),
                                     static_cast<float>(p.y * scale.y()),
                                     static_cast<float>(p.z * scale.z()));
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines left after triangulation
      out->triangles.emplace_back(first + static_cast<int>(face.mIndices[0]),
                                  first + static_cast<int>(face.mIndices[1]),
                                  first + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    AppendNode(scene, *node.mChildren[c], transform, scale, out);
  }
}

}  // namespace

TriangleMesh LoadMesh(const std::filesystem::path& path, const Eigen::Vector3d& scale) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                           aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw InputError(path.string(), "mesh",
                     std::string("cannot read: ") + importer.GetErrorString());
  }
  TriangleMesh mesh;
  AppendNode(*scene, *scene->mRootNode, aiMatrix4x4(), scale, &mesh);
  if (mesh.triangles.empty()) throw InputError(path.string(), "mesh", "holds no triangles");
  for (const Eigen::Vector3f& v : mesh.vertices_G_m) {
    if (!v.allFinite()) throw InputError(path.string(), "mesh", "has a non-finite vertex");
  }
  return mesh;
}

}  // namespace cylpose::robots
