#pragma once
// A closed box mesh of 12 triangles (each face two, outward), edges `size`, centred on the
// origin: the distance field tests' mesh, whose distance has the box's closed form.

#include <Eigen/Core>

#include "robots/robot_description.h"

namespace cylpose::testing {

inline robots::TriangleMesh BoxTriangles(const Eigen::Vector3f& size) {
  robots::TriangleMesh m;
  const Eigen::Vector3f h = size / 2;
  for (int i = 0; i < 8; ++i) {
    m.vertices_G_m.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                                (i & 4) ? h.z() : -h.z());
  }
  const int quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                           {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

}  // namespace cylpose::testing
