#pragma once
// The lab's colour (ColourOptions): shading with the paint's variation, shadows and highlights
// over a chunk of pixels, and the colour camera's registration over a finished view. Internal to
// simulator/ (view_renderer.cpp calls them).

#include <cstdint>

#include <Eigen/Core>

#include "simulator/internal/view_setup.h"

namespace cylpose::simulator::internal {

// A smooth random field of standard deviation 1 at the nodes of a lattice of spacing 1
// (trilinear value noise, smoothstep weights, node values uniform in [-sqrt 3, sqrt 3]): the
// paint's variation at p / scale. Neighbouring pixels mostly fall in the same lattice cell: the
// last cell's eight node values are kept (a pure function of the cell: the same values).
class PaintField {
 public:
  explicit PaintField(std::uint64_t key) : key_(key) {}

  float operator()(const Eigen::Vector3f& p);

 private:
  std::uint64_t key_;
  bool valid_{false};
  std::uint64_t x0_{0}, y0_{0}, z0_{0};
  float nodes_[8] = {};
};

// The lab's shading of the robot's and occluders' pixels among chunk pixels [j0, j1), over
// what ShadeColours gave (ColourOptions; the frame's gains are in the materials already): the
// paint's variation, the shadow of whatever lies between a point and the light, the glossy
// highlight; the same colour noise draws. The floor keeps ShadeColours' colour.
void LabShade(const ViewSetup& s, Chunk& c, int j0, int j1);

// ColourOptions::registration over the finished view: every colour-camera bin (a depth-grid
// column shifted by the parallax baseline fx / z, in the same row: the cameras' axes are
// parallel, so rows are epipolar lines) keeps the nearest return that the colour camera sees
// there; each return then takes the colour of the bin the driver's model maps it to (its own,
// moved by the camera's registration offset). Returns that another surface hides from the
// colour camera, or that the offset moves across an edge, take that surface's colour; pixels
// without a return are black.
void RegisterColour(const ViewSetup& s, ViewWorkspace::Impl* w, RenderedView* out, int threads);

}  // namespace cylpose::simulator::internal
