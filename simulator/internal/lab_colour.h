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
//
// In two steps, for many points: Terms, a point's smoothstep weights and its cell's node values
// (in point order, for the kept cell), into a structure of arrays; then BlendPaint, the
// trilinear sums of many points at once (eight corners a point, a chain of additions each).
class PaintField {
 public:
  explicit PaintField(std::uint64_t key) : key_(key) {}

  float operator()(const Eigen::Vector3f& p);
  // Point k's terms into terms[t * stride + k], t = 0..2 the weights along x, y, z and 3..10
  // the corners' node values (corner = i + 2 j + 4 k).
  void Terms(const Eigen::Vector3f& p, float* terms, int stride, int k);

 private:
  std::uint64_t key_;
  bool valid_{false};
  std::uint64_t x0_{0}, y0_{0}, z0_{0};
  float nodes_[8] = {};
};

// out[k] = the field at point k of n, from the terms Terms gave (the sum of operator()).
void BlendPaint(int n, const float* terms, int stride, float* out);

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
