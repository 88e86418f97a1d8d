#include "robots/mesh.h"

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <map>
#include <stdexcept>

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

// --- The reader in a process of its own. assimp's readers are not robust to malformed files
// (fuzz/fuzz_mesh found a segfault in its OBJ reader and one in its OFF reader, an assertion
// abort in its triangulation, leaks, an endless loop in its PLY reader): the file is read in a
// forked child with a CPU-time limit, which sends the mesh, or the InputError, back through a
// pipe; a child killed by a signal (its own fault, or the limit) becomes an InputError here.

void Put(std::string* out, const void* data, size_t bytes) {
  out->append(static_cast<const char*>(data), bytes);
}
template <typename T>
void Put(std::string* out, const T& value) {
  Put(out, &value, sizeof value);
}
void PutString(std::string* out, const std::string& text) {
  Put(out, static_cast<std::uint64_t>(text.size()));
  Put(out, text.data(), text.size());
}

struct Reader {
  const std::string& in;
  size_t at{0};
  void Get(void* data, size_t bytes) {
    if (bytes > in.size() - at) throw std::runtime_error("mesh reader: truncated reply");
    std::memcpy(data, in.data() + at, bytes);
    at += bytes;
  }
  template <typename T>
  T Get() {
    T value;
    Get(&value, sizeof value);
    return value;
  }
  std::string GetString() {
    const auto n = Get<std::uint64_t>();
    if (n > in.size() - at) throw std::runtime_error("mesh reader: truncated reply");
    std::string text(in.data() + at, n);
    at += n;
    return text;
  }
};

std::string Serialize(const TriangleMesh& m) {
  std::string out = "M";
  Put(&out, static_cast<std::uint64_t>(m.vertices_G_m.size()));
  Put(&out, m.vertices_G_m.data(), m.vertices_G_m.size() * sizeof(Eigen::Vector3f));
  Put(&out, static_cast<std::uint64_t>(m.triangles.size()));
  Put(&out, m.triangles.data(), m.triangles.size() * sizeof(Eigen::Vector3i));
  Put(&out, m.triangle_material.data(), m.triangle_material.size() * sizeof(int));
  Put(&out, static_cast<std::uint64_t>(m.materials.size()));
  for (const MeshMaterial& material : m.materials) {
    PutString(&out, material.name);
    Put(&out, material.paper_link);
    Put(&out, material.rgba.data(), 4 * sizeof(double));
    Put(&out, static_cast<std::uint8_t>(material.has_colour));
  }
  return out;
}

TriangleMesh Deserialize(Reader* r) {
  TriangleMesh m;
  m.vertices_G_m.resize(r->Get<std::uint64_t>());
  r->Get(m.vertices_G_m.data(), m.vertices_G_m.size() * sizeof(Eigen::Vector3f));
  m.triangles.resize(r->Get<std::uint64_t>());
  r->Get(m.triangles.data(), m.triangles.size() * sizeof(Eigen::Vector3i));
  m.triangle_material.resize(m.triangles.size());
  r->Get(m.triangle_material.data(), m.triangle_material.size() * sizeof(int));
  m.materials.resize(r->Get<std::uint64_t>());
  for (MeshMaterial& material : m.materials) {
    material.name = r->GetString();
    material.paper_link = r->Get<int>();
    r->Get(material.rgba.data(), 4 * sizeof(double));
    material.has_colour = r->Get<std::uint8_t>() != 0;
  }
  return m;
}

void WriteAll(int fd, const std::string& bytes) {
  for (size_t done = 0; done < bytes.size();) {
    const ssize_t n = write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<size_t>(n);
  }
}

// read(importer) in a forked child; the mesh built from its scene, or the InputError it threw.
template <typename Read>
TriangleMesh ReadIsolated(Read read, const std::string& name, const Eigen::Vector3d& scale,
                          const MeshLimits& limits) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("mesh reader: no pipe");
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    throw std::runtime_error("mesh reader: cannot fork");
  }
  if (pid == 0) {  // the child: read, reply, and leave without running the parent's exit code
    close(fds[0]);
    // A fault in the reader kills the child by its signal, which the parent reports; handlers a
    // sanitizer or a fuzzer installed would instead report the child's death as the program's.
    for (const int s : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGXCPU}) std::signal(s, SIG_DFL);
    // Past the soft limit the kernel sends SIGXCPU, a second later SIGKILL; no core file either
    // way.
    const rlimit cpu{limits.max_read_cpu_seconds, limits.max_read_cpu_seconds + 1};
    const rlimit no_core{0, 0};
    setrlimit(RLIMIT_CPU, &cpu);
    setrlimit(RLIMIT_CORE, &no_core);
    std::string reply;
    try {
      Assimp::Importer importer;
      reply = Serialize(Build(read(importer), importer, name, scale, limits));
    } catch (const InputError& e) {
      reply = "E";
      PutString(&reply, e.field());
      PutString(&reply, e.problem());
    } catch (const std::exception& e) {
      reply = "E";
      PutString(&reply, "mesh");
      PutString(&reply, std::string("cannot read: ") + e.what());
    }
    WriteAll(fds[1], reply);
    close(fds[1]);
    _exit(0);
  }
  close(fds[1]);
  std::string reply;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    reply.append(buffer, static_cast<size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGXCPU) {
    throw InputError(name, "mesh",
                     "the mesh reader (assimp) took more than " +
                         std::to_string(limits.max_read_cpu_seconds) +
                         " s of CPU time on it: a malformed file");
  }
  if (WIFSIGNALED(status)) {
    throw InputError(name, "mesh",
                     "the mesh reader (assimp) crashed on it (signal " +
                         std::to_string(WTERMSIG(status)) + "): a malformed file");
  }
  if (reply.empty()) throw InputError(name, "mesh", "the mesh reader (assimp) gave no answer");
  Reader r{reply, 1};
  if (reply[0] == 'E') {
    const std::string field = r.GetString();
    throw InputError(name, field, r.GetString());
  }
  return Deserialize(&r);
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
  const std::string file = path.string();
  return ReadIsolated([&](Assimp::Importer& importer) { return importer.ReadFile(file, kFlags); },
                      file, scale, limits);
}

TriangleMesh LoadMeshFromMemory(const void* data, std::size_t size, const std::string& hint,
                                const std::string& name, const Eigen::Vector3d& scale,
                                const MeshLimits& limits) {
  CheckFormat(hint, name);
  if (size > limits.max_file_bytes) throw InputError(name, "mesh", "too many bytes");
  return ReadIsolated(
      [&](Assimp::Importer& importer) {
        return importer.ReadFileFromMemory(data, size, kFlags, hint.c_str());
      },
      name, scale, limits);
}

TriangleMesh BoxTriangles(const Eigen::Vector3f& half) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices_G_m.emplace_back((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(),
                                (i & 4) ? half.z() : -half.z());
  }
  const int quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                           {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

}  // namespace cylpose::robots
