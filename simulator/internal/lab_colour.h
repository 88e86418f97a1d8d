#pragma once
// The lab's colour (ColourOptions): shading with the paint's variation, shadows and highlights
// over a chunk of pixels, and the colour camera's registration over a finished view. Internal to
// simulator/ (view_renderer.cpp calls them).

#include "simulator/internal/view_setup.h"

namespace cylpose::simulator::internal {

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
