#include "simulator/internal/frustum_grid.h"

#include <algorithm>
#include <cmath>

#include "simulator/internal/pixel_kernels.h"

namespace cylpose::simulator::internal {

void FrustumGrid::Reset(const std::vector<Eigen::Vector3d>& corners_B,
                        const std::vector<std::uint32_t>& bits, const Eigen::Isometry3d& X_BC,
                        const Eigen::AlignedBox2f& extent) {
  bool behind = false;
  lo_ = extent.min();
  const Eigen::Vector2f size = extent.sizes();
  inv_cell_ = Eigen::Vector2f(kCells / size.x(), kCells / size.y());
  marked_.assign(kCells * kCells + 1, 0);
  marked_.back() = ~0u;  // outside the grid
  const Eigen::Isometry3d X_CB = X_BC.inverse();
  for (size_t box = 0; box + 8 <= corners_B.size(); box += 8) {
    const std::uint32_t bit = bits.at(box / 8);
    Eigen::AlignedBox2f rect;
    bool in_front = true;
    for (size_t c = box; c < box + 8 && in_front; ++c) {
      const Eigen::Vector3d p_C = X_CB * corners_B[c];
      in_front = p_C.z() >= 1e-3;
      rect.extend(Eigen::Vector2f(static_cast<float>(p_C.x() / p_C.z()),
                                  static_cast<float>(p_C.y() / p_C.z())));
    }
    if (!in_front) {
      for (std::uint32_t& m : marked_) m |= bit;
      behind = true;
      continue;
    }
    const Eigen::Vector2f a = (rect.min() - lo_).cwiseProduct(inv_cell_);
    const Eigen::Vector2f b = (rect.max() - lo_).cwiseProduct(inv_cell_);
    const int x0 = std::max(0, static_cast<int>(std::floor(a.x())));
    const int y0 = std::max(0, static_cast<int>(std::floor(a.y())));
    const int x1 = std::min(kCells - 1, static_cast<int>(std::floor(b.x())));
    const int y1 = std::min(kCells - 1, static_cast<int>(std::floor(b.y())));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) marked_[y * kCells + x] |= bit;
    }
  }
  clear_ = false;
  if (behind) return;
  // Summed-area table of the marks, for ClearOver.
  sums_.assign((kCells + 1) * (kCells + 1), 0);
  for (int y = 0; y < kCells; ++y) {
    for (int x = 0; x < kCells; ++x) {
      sums_[(y + 1) * (kCells + 1) + x + 1] =
          (marked_[y * kCells + x] != 0) + sums_[y * (kCells + 1) + x + 1] +
          sums_[(y + 1) * (kCells + 1) + x] - sums_[y * (kCells + 1) + x];
    }
  }
  clear_ = true;
}

bool FrustumGrid::ClearOver(double x_lo, double y_lo, double x_hi, double y_hi) const {
  if (!clear_) return false;  // a box behind the camera marked everything
  const double ax = (x_lo - lo_.x()) * inv_cell_.x(), ay = (y_lo - lo_.y()) * inv_cell_.y();
  const double bx = (x_hi - lo_.x()) * inv_cell_.x(), by = (y_hi - lo_.y()) * inv_cell_.y();
  if (!(ax >= 1 && ay >= 1 && bx < kCells - 1 && by < kCells - 1)) return false;
  const int x0 = static_cast<int>(ax) - 1, y0 = static_cast<int>(ay) - 1;
  const int x1 = static_cast<int>(bx) + 2, y1 = static_cast<int>(by) + 2;  // exclusive
  const int row = kCells + 1;
  return sums_[y1 * row + x1] - sums_[y0 * row + x1] - sums_[y1 * row + x0] +
             sums_[y0 * row + x0] ==
         0;
}

void FrustumGrid::Cells(int n, const float* x, const float* y, int* cell) const {
  GridCells(n, x, y, lo_.x(), lo_.y(), inv_cell_.x(), inv_cell_.y(), kCells, cell);
}

}  // namespace cylpose::simulator::internal
