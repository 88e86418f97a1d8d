#include "simulator/internal/visual_mesh.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "core/units.h"
#include "robots/mesh.h"

namespace cylpose::simulator::internal {
namespace {

// Axis z, centred on the origin, closed by two caps.
Mesh CylinderMesh(double radius, double length, int segments) {
  Mesh m;
  const float r = static_cast<float>(radius), h = static_cast<float>(length / 2);
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * kPi * i / segments;
    const float x = r * static_cast<float>(std::cos(a)), y = r * static_cast<float>(std::sin(a));
    m.vertices.emplace_back(x, y, -h);
    m.vertices.emplace_back(x, y, h);
  }
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0, 0, -h);
  m.vertices.emplace_back(0, 0, h);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    const int b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
    m.triangles.emplace_back(b0, b1, t1);
    m.triangles.emplace_back(b0, t1, t0);
    m.triangles.emplace_back(bottom, b1, b0);
    m.triangles.emplace_back(bottom + 1, t0, t1);
  }
  return m;
}

// A UV sphere.
Mesh SphereMesh(double radius, int around = 64, int up = 32) {
  Mesh m;
  for (int j = 0; j <= up; ++j) {  // latitude bands from the north pole
    const double polar = kPi * j / up;
    for (int i = 0; i < around; ++i) {
      const double a = 2 * kPi * i / around;
      m.vertices.emplace_back(static_cast<float>(radius * std::sin(polar) * std::cos(a)),
                              static_cast<float>(radius * std::sin(polar) * std::sin(a)),
                              static_cast<float>(radius * std::cos(polar)));
    }
  }
  for (int j = 0; j < up; ++j) {
    for (int i = 0; i < around; ++i) {
      const int i1 = (i + 1) % around;
      const int a = j * around + i, b = j * around + i1;
      const int c = (j + 1) * around + i, d = (j + 1) * around + i1;
      if (j > 0) m.triangles.emplace_back(a, b, d);
      if (j + 1 < up) m.triangles.emplace_back(a, d, c);
    }
  }
  return m;
}

Mesh BoxMesh(const Eigen::Vector3d& size) {
  robots::TriangleMesh box = robots::BoxTriangles((size / 2).cast<float>());
  return {std::move(box.vertices_G_m), std::move(box.triangles)};
}

}  // namespace

Mesh VisualMesh(const robots::Visual& visual, int segments) {
  switch (visual.type) {
    case robots::ShapeType::kBox:
      return BoxMesh(visual.box_size_m);
    case robots::ShapeType::kCylinder:
      return CylinderMesh(visual.radius_m, visual.length_m, segments);
    case robots::ShapeType::kSphere:
      return SphereMesh(visual.radius_m);
    case robots::ShapeType::kMesh: {
      if (!visual.mesh)
        throw std::invalid_argument("Scene: mesh visual '" + visual.name +
                                    "' was parsed without loading its mesh");
      Mesh m;
      m.vertices = visual.mesh->vertices_G_m;
      m.triangles = visual.mesh->triangles;
      return m;
    }
  }
  return {};
}

// The given triangles of `mesh` and only the vertices they use.
Mesh Subset(const Mesh& mesh, const std::vector<int>& triangles) {
  Mesh out;
  std::vector<int> renumbered(mesh.vertices.size(), -1);
  for (int t : triangles) {
    Eigen::Vector3i tri;
    for (int k = 0; k < 3; ++k) {
      int& at = renumbered[mesh.triangles[t][k]];
      if (at < 0) {
        at = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[mesh.triangles[t][k]]);
      }
      tri[k] = at;
    }
    out.triangles.push_back(tri);
  }
  return out;
}

}  // namespace cylpose::simulator::internal
