#include "simulator/internal/frustum_grid.h"

#include <gtest/gtest.h>

namespace cylpose::simulator::internal {
namespace {

// Eight corners of an axis-aligned box.
std::vector<Eigen::Vector3d> Box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::vector<Eigen::Vector3d> c;
  for (int i = 0; i < 8; ++i) {
    c.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  }
  return c;
}

const Eigen::AlignedBox2f kExtent(Eigen::Vector2f(-1, -1), Eigen::Vector2f(1, 1));

// Camera at the origin looking along +z (X_BC = identity): a box at z = 2 spanning x, y in
// [0.2, 0.4] projects to normalized coordinates [0.1, 0.2].
TEST(FrustumGrid, MarksTheBoxesProjectionAndClearsTheRest) {
  FrustumGrid grid;
  grid.Reset(Box({0.2, 0.2, 2}, {0.4, 0.4, 2.2}), {1}, Eigen::Isometry3d::Identity(), kExtent);
  int cell = -1;
  const float inside[2] = {0.15f, 0.15f}, far[2] = {-0.6f, -0.6f};
  grid.Cells(1, &inside[0], &inside[1], &cell);
  EXPECT_TRUE(grid.MayHitObject(cell));
  grid.Cells(1, &far[0], &far[1], &cell);
  EXPECT_FALSE(grid.MayHitObject(cell));
  const float outside[2] = {1.5f, 0};  // beyond the grid: always cast
  grid.Cells(1, &outside[0], &outside[1], &cell);
  EXPECT_TRUE(grid.MayHitObject(cell));
  EXPECT_TRUE(grid.ClearOver(-0.7, -0.7, -0.5, -0.5));
  EXPECT_FALSE(grid.ClearOver(0.12, 0.12, 0.14, 0.14));
  EXPECT_FALSE(grid.ClearOver(0.19, 0.19, 0.3, 0.3));  // touches the box's edge
  EXPECT_FALSE(grid.ClearOver(-0.99, 0, -0.9, 0.1));   // within a cell of the grid's edge
}

TEST(FrustumGrid, ABoxBehindTheCameraMarksEverything) {
  FrustumGrid grid;
  grid.Reset(Box({-0.1, -0.1, -1}, {0.1, 0.1, 1}), {1}, Eigen::Isometry3d::Identity(), kExtent);
  const float x[1] = {-0.6f}, y[1] = {0.6f};
  int cell = -1;
  grid.Cells(1, x, y, &cell);
  EXPECT_TRUE(grid.MayHitObject(cell));
  EXPECT_FALSE(grid.ClearOver(-0.7, 0.5, -0.5, 0.7));
}

// Each cell holds the bits of the boxes over it: a ray learns which objects it may meet (the
// renderer casts it against those alone). A box behind the camera puts its bit in every cell,
// and a ray beyond the grid may meet anything.
TEST(FrustumGrid, EachCellHoldsTheBitsOfTheBoxesOverIt) {
  std::vector<Eigen::Vector3d> corners = Box({0.2, 0.2, 2}, {0.4, 0.4, 2.2});  // [0.1, 0.2]
  const std::vector<Eigen::Vector3d> second = Box({-0.8, -0.8, 2}, {-0.2, -0.2, 2});
  corners.insert(corners.end(), second.begin(), second.end());  // [-0.4, -0.1]
  FrustumGrid grid;
  grid.Reset(corners, {1, 4}, Eigen::Isometry3d::Identity(), kExtent);
  auto bits_at = [&](float x, float y) {
    int cell = -1;
    grid.Cells(1, &x, &y, &cell);
    return grid.Bits(cell);
  };
  EXPECT_EQ(bits_at(0.15f, 0.15f), 1u);
  EXPECT_EQ(bits_at(-0.3f, -0.3f), 4u);
  EXPECT_EQ(bits_at(0.6f, -0.6f), 0u);
  EXPECT_EQ(bits_at(1.5f, 0), ~0u);
  const std::vector<Eigen::Vector3d> behind = Box({-0.1, -0.1, -1}, {0.1, 0.1, 1});
  corners.insert(corners.end(), behind.begin(), behind.end());
  grid.Reset(corners, {1, 4, 8}, Eigen::Isometry3d::Identity(), kExtent);
  EXPECT_EQ(bits_at(0.15f, 0.15f), 9u);
  EXPECT_EQ(bits_at(-0.3f, -0.3f), 12u);
  EXPECT_EQ(bits_at(0.6f, -0.6f), 8u);
  EXPECT_FALSE(grid.ClearOver(0.5, -0.7, 0.7, -0.5));
}

}  // namespace
}  // namespace cylpose::simulator::internal
