#pragma once
// The frustum grid of one view (simulator/view_renderer.cpp). Internal to simulator/.

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

namespace cylpose::simulator::internal {

// Which rays of a view may meet an object other than the floor: a grid over normalized camera
// coordinates (x/z, y/z), a cell marked when the projection of some object's bounding box
// overlaps it. A ray in an unmarked cell meets the floor or nothing, which FloorPlane answers
// without Embree; in the paper rig that is over 90 % of a view. Conservative: a box
// reaching behind the camera marks everything, and a ray outside the grid is always cast.
class FrustumGrid {
 public:
  // Marks the cells the boxes (8 corners each, in B) project onto, seen from X_BC, over the
  // normalized coordinates of `extent`. Kept in the view's workspace and reset per view: its
  // tables, allocated afresh each view, cost page faults.
  void Reset(const std::vector<Eigen::Vector3d>& corners_B, const Eigen::Isometry3d& X_BC,
             const Eigen::AlignedBox2f& extent);
  // Whether no ray of normalized coordinates in [x_lo, x_hi] x [y_lo, y_hi] can meet an object:
  // the rectangle is inside the grid, a cell from its edge, and no cell it touches, or a
  // neighbour of one (for the rays' float rounding), is marked.
  bool ClearOver(double x_lo, double y_lo, double x_hi, double y_hi) const;
  // The cell of each ray of normalized coordinates (x, y); MayHitObject(cell) tells whether a ray
  // in it may meet an object (one outside the grid always may).
  void Cells(int n, const float* x, const float* y, int* cell) const;
  bool MayHitObject(int cell) const { return marked_[cell] != 0; }

 private:
  static constexpr int kCells = 128;
  Eigen::Vector2f lo_, inv_cell_;
  std::vector<std::uint8_t> marked_;
  std::vector<int> sums_;
  bool clear_{false};
};

}  // namespace cylpose::simulator::internal
