#pragma once
// A robot visual as triangles for Embree (simulator/scene.cpp): its mesh as given, or a
// primitive tessellated, as the renderer drew every primitive until session 33 and still does
// with SceneOptions::exact_primitives off (the exact shapes' test oracle). Internal to simulator/.

#include <vector>

#include <Eigen/Core>

#include "robots/robot_description.h"

namespace cylpose::simulator::internal {

struct Mesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

// The visual in its own frame: a box as 12 triangles, a cylinder (axis z, centred, closed by
// two caps) with `segments` facets around, a sphere as a 64 x 32 UV sphere, a mesh as loaded
// (std::invalid_argument if it was parsed without loading it).
Mesh VisualMesh(const robots::Visual& visual, int segments);

// The given triangles of `mesh` and only the vertices they use.
Mesh Subset(const Mesh& mesh, const std::vector<int>& triangles);

}  // namespace cylpose::simulator::internal
