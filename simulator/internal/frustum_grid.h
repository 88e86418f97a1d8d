#pragma once
// The frustum grid of one view (simulator/view_renderer.cpp). Internal to simulator/.

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

namespace cylpose::simulator::internal {

// Which rays of a view may meet an object other than the floor, and which: a grid over
// normalized camera coordinates (x/z, y/z), each cell holding the bits (Scene::ObjectBoundsBits)
// of the objects whose bounding box's projection overlaps it. A ray in an unmarked cell meets the
// floor or nothing, which FloorPlane answers without Embree; in the paper rig that is over 90 %
// of a view. Conservative: a box reaching behind the camera marks every cell, and a ray outside
// the grid may meet anything.
class FrustumGrid {
 public:
  // Marks the cells box k (corners 8k to 8k + 7, in B) projects onto, seen from X_BC, over the
  // normalized coordinates of `extent`, with bits[k]. Kept in the view's workspace and reset per
  // view: its tables, allocated afresh each view, cost page faults.
  void Reset(const std::vector<Eigen::Vector3d>& corners_B, const std::vector<std::uint32_t>& bits,
             const Eigen::Isometry3d& X_BC, const Eigen::AlignedBox2f& extent);
  // Whether no ray of normalized coordinates in [x_lo, x_hi] x [y_lo, y_hi] can meet an object:
  // the rectangle is inside the grid, a cell from its edge, and no cell it touches, or a
  // neighbour of one (for the rays' float rounding), is marked.
  bool ClearOver(double x_lo, double y_lo, double x_hi, double y_hi) const;
  // The cell of each ray of normalized coordinates (x, y); Bits(cell), which objects a ray in it
  // may meet (one outside the grid: any).
  void Cells(int n, const float* x, const float* y, int* cell) const;
  bool MayHitObject(int cell) const { return marked_[cell] != 0; }
  std::uint32_t Bits(int cell) const { return marked_[cell]; }

 private:
  static constexpr int kCells = 128;
  Eigen::Vector2f lo_, inv_cell_;
  std::vector<std::uint32_t> marked_;
  std::vector<int> sums_;
  bool clear_{false};
};

}  // namespace cylpose::simulator::internal
