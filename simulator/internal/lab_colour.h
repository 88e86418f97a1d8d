#pragma once
// The lab's colour (ColourOptions): shading with the paint's variation, shadows and highlights
// over a chunk of pixels, and the colour camera's registration over a finished view. Internal to
// simulator/ (view_renderer.cpp calls them).

#include <cstdint>

#include <Eigen/Core>

#include "simulator/internal/paint_field.h"
#include "simulator/internal/view_setup.h"

namespace cylpose::simulator::internal {

// The lab's shading of the robot's and occluders' pixels among chunk pixels [j0, j1), over
// what ShadeColours gave (ColourOptions; the frame's gains are in the materials already): the
// paint's variation, the shadow of whatever lies between a point and the light, the glossy
// highlight; the same colour noise draws. The floor keeps ShadeColours' colour.
void LabShade(const ViewSetup& s, Chunk& c, int j0, int j1);

// ColourOptions::registration: every colour-camera bin (a depth-grid column shifted by the
// parallax baseline fx / z, in the same row: the cameras' axes are parallel, so rows are
// epipolar lines) keeps the nearest return that the colour camera sees there; each return then
// takes the colour of the bin the driver's model maps it to (its own, moved by the camera's
// registration offset). Returns that another surface hides from the colour camera, or that the
// offset moves across an edge, take that surface's colour; pixels without a return are black.
//
// As the view's rows are finished (its rows' depths in cache, the cloud's row just written):
// BinRow for each row (a row's bins depend on its returns alone), then TakeReadyRows, the
// colours of the rows whose bins' row (v + dv) is binned by now in the same range of rows; last,
// TakeRemainingRows, those of rows whose bins' row another range binned. Plain values (no
// references): a pass's byte stores could alias a reference's fields, and each pixel would
// reload them.
struct ColourRegistration {
  int W, H, bins, pad, dv;
  double fb, du;
  pcl::PointXYZRGB* points;  // the cloud: its colour written
  int* bin_pixel;
  int* colour_bin;
  const std::uint8_t* shaded;  // the colours before registration
  std::uint8_t* rgb;
  std::uint8_t* taken;  // by row: its colours taken
};

// The registration of a shaded view (out's colours as they are now), its buffers in w.
ColourRegistration StartRegistration(const ViewSetup& s, ViewWorkspace::Impl* w, RenderedView* out);
// Row v's bins from its returns' z-depths (NaN or <= 0: no return); `bin` a row of scratch.
void BinRow(ColourRegistration g, int v, const float* z, int* bin);
// Rows r0 to v of a range binned and their points written: the colours of the range's rows that
// have all they read now, each row once.
void TakeReadyRows(const ColourRegistration& g, int r0, int v);
// Every row binned: the colours of the rows not taken yet.
void TakeRemainingRows(const ColourRegistration& g);

}  // namespace cylpose::simulator::internal
