#include "robots/mesh.h"

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <cctype>
#include <cmath>
#include <map>

#include "core/error.h"

namespace cylpose::robots {
namespace {

// No post-processing: assimp's triangulation aborts on some malformed faces (an assertion in
// TriangulateProcess.cpp, found by fuzz/fuzz_mesh), so polygons are fanned here, and points and
// lines dropped.
constexpr unsigned kFlags = 0;

struct Builder {
  const aiScene& scene;
  const Eigen::Vector3d& scale;
  const MeshLimits& limits;
  const std::string& name;
  TriangleMesh out;
  std::map<unsigned, int> material_of;  // assimp's material index -> out.materials
  size_t degenerate{0};

  int Material(unsigned index) {
    if (const auto it = material_of.find(index); it != material_of.end()) return it->second;
    MeshMaterial m;
    if (index < scene.mNumMaterials && scene.mMaterials[index] != nullptr) {
      const aiMaterial& material = *scene.mMaterials[index];
      aiString text;
      if (material.Get(AI_MATKEY_NAME, text) == AI_SUCCESS) m.name = text.C_Str();
      aiColor4D colour;
      if (material.Get(AI_MATKEY_COLOR_DIFFUSE, colour) == AI_SUCCESS) {
        m.rgba = Eigen::Vector4d(colour.r, colour.g, colour.b, colour.a);
        m.has_colour =
            m.rgba.allFinite() && (m.rgba.array() >= 0).all() && (m.rgba.array() <= 1).all();
        if (!m.has_colour) m.rgba = Eigen::Vector4d(0.5, 0.5, 0.5, 1.0);
      }
    }
    m.paper_link = PaperLinkFromName(m.name, name, "material '" + m.name + "'", "material");
    const int at = static_cast<int>(out.materials.size());
    out.materials.push_back(m);
    material_of[index] = at;
    return at;
  }

  void Append(const aiNode& node, const aiMatrix4x4& parent_transform, int depth) {
    if (depth > 256) throw InputError(name, "mesh", "nodes nested deeper than 256");
    const aiMatrix4x4 transform = parent_transform * node.mTransformation;
    for (unsigned m = 0; m < node.mNumMeshes; ++m) {
      if (node.mMeshes[m] >= scene.mNumMeshes) continue;
      const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
      const int first = static_cast<int>(out.vertices_G_m.size());
      if (out.vertices_G_m.size() + mesh.mNumVertices > 3 * limits.max_triangles + 3) {
        throw InputError(name, "mesh",
                         "more than " + std::to_string(limits.max_triangles) +
                             " triangles' worth of vertices: simplify it");
      }
      for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
        const aiVector3D p = transform * mesh.mVertices[v];
        const Eigen::Vector3d x(p.x * scale.x(), p.y * scale.y(), p.z * scale.z());
        if (!x.allFinite()) throw InputError(name, "mesh", "has a non-finite vertex");
        if (x.cwiseAbs().maxCoeff() > limits.max_coordinate_m) {
          throw InputError(name, "mesh",
                           "a vertex lies " + std::to_string(x.cwiseAbs().maxCoeff()) +
                               " m from the origin (at most " +
                               std::to_string(limits.max_coordinate_m) +
                               " m: is the scale right?)");
        }
        out.vertices_G_m.push_back(x.cast<float>());
      }
      const int material = Material(mesh.mMaterialIndex);
      for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
        const aiFace& face = mesh.mFaces[f];
        if (face.mNumIndices < 3 || face.mIndices == nullptr) continue;  // points and lines
        for (unsigned k = 0; k < face.mNumIndices; ++k) {
          if (face.mIndices[k] >= mesh.mNumVertices) {
            throw InputError(name, "mesh", "a face refers to a vertex it lacks");
          }
        }
        for (unsigned k = 1; k + 1 < face.mNumIndices; ++k) {  // a fan over the polygon
          const Eigen::Vector3i t(first + static_cast<int>(face.mIndices[0]),
                                  first + static_cast<int>(face.mIndices[k]),
                                  first + static_cast<int>(face.mIndices[k + 1]));
          const Eigen::Vector3d a = out.vertices_G_m[t[0]].cast<double>();
          const Eigen::Vector3d b = out.vertices_G_m[t[1]].cast<double>();
          const Eigen::Vector3d c = out.vertices_G_m[t[2]].cast<double>();
          if ((b - a).cross(c - a).norm() < 1e-14) {  // twice the area under 1e-14 m^2
            ++degenerate;
            continue;
          }
          if (out.triangles.size() >= limits.max_triangles) {
            throw InputError(
                name, "mesh",
                "more than " + std::to_string(limits.max_triangles) + " triangles: simplify it");
          }
          out.triangles.push_back(t);
          out.triangle_material.push_back(material);
        }
      }
    }
    for (unsigned c = 0; c < node.mNumChildren; ++c) {
      if (node.mChildren[c] != nullptr) Append(*node.mChildren[c], transform, depth + 1);
    }
  }
};

TriangleMesh Build(const aiScene* scene, const Assimp::Importer& importer, const std::string& name,
                   const Eigen::Vector3d& scale, const MeshLimits& limits) {
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw InputError(name, "mesh", std::string("cannot read: ") + importer.GetErrorString());
  }
  Builder builder{*scene, scale, limits, name, {}, {}, 0};
  builder.Append(*scene->mRootNode, aiMatrix4x4(), 0);
  if (builder.out.triangles.empty()) {
    throw InputError(
        name, "mesh",
        builder.degenerate > 0
            ? "holds no triangles (all " + std::to_string(builder.degenerate) + " are degenerate)"
            : std::string("holds no triangles"));
  }
  return std::move(builder.out);
}

// The formats robot descriptions use, whose assimp readers fuzz/fuzz_mesh runs over; assimp
// reads some 40 more, and at least one of them (OFF, 5.2.5) crashes on a malformed file: those
// are refused rather than trusted.
bool SupportedFormat(std::string extension) {
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension == "stl" || extension == "obj" || extension == "dae" || extension == "ply";
}

void CheckFormat(const std::string& extension, const std::string& name) {
  if (!SupportedFormat(extension)) {
    throw InputError(name, "mesh",
                     "format '" + extension + "' is not supported (stl, obj, dae or ply)");
  }
}

}  // namespace

TriangleMesh LoadMesh(const std::filesystem::path& path, const Eigen::Vector3d& scale,
                      const MeshLimits& limits) {
  const std::string extension = path.extension().string();
  CheckFormat(extension.empty() ? extension : extension.substr(1), path.string());
  std::error_code error;
  const auto bytes = std::filesystem::file_size(path, error);
  if (error) throw InputError(path.string(), "mesh", "cannot read: " + error.message());
  if (bytes > limits.max_file_bytes) {
    throw InputError(path.string(), "mesh",
                     std::to_string(bytes) + " bytes, more than the " +
                         std::to_string(limits.max_file_bytes) + " a robot link may take");
  }
  Assimp::Importer importer;
  return Build(importer.ReadFile(path.string(), kFlags), importer, path.string(), scale, limits);
}

TriangleMesh LoadMeshFromMemory(const void* data, std::size_t size, const std::string& hint,
                                const std::string& name, const Eigen::Vector3d& scale,
                                const MeshLimits& limits) {
  CheckFormat(hint, name);
  if (size > limits.max_file_bytes) throw InputError(name, "mesh", "too many bytes");
  Assimp::Importer importer;
  return Build(importer.ReadFileFromMemory(data, size, kFlags, hint.c_str()), importer, name, scale,
               limits);
}

}  // namespace cylpose::robots
