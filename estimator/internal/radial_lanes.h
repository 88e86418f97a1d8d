#pragma once
// The estimator's four-lane vector type (Lanes: the wall fit's, RANSAC's, the normals' roots and
// covariances', model_fit's blocks'), and four points' radial offsets from an axis at once, for
// the wall fit and RANSAC's inlier test (wall_fit.cpp, cylinder_ransac.cpp): the operations of
// Cone::Residual and IsInlier in Eigen's order (the dot product (x a_x + y a_y) + z a_z, the
// squared norm (x^2 + y^2) + z^2, a correctly rounded root), so each lane has the bits one point
// alone gets. The including file is built without errno (estimator/CMakeLists.txt), so the four
// roots are one vector instruction. And the Gauss-Newton sums over chunks of blocks that
// model_fit's BlockPass and the wall fit's passes share (AccumulateChunk). Internal to
// estimator/.

#include <cmath>
#include <cstddef>
#include <utility>

#include <Eigen/Core>

namespace cylpose::estimator::lanes {

using Lanes = double __attribute__((vector_size(32)));  // four points' values, one per lane

// The offsets q of four points from a point on the axis, split along the unit `axis`: t = q .
// axis, the radial part r = q - t axis and its length. By reference, not by value: a 32-byte
// vector in a register is an AVX calling convention.
struct Radial {
  Lanes t, x, y, z, distance;
};
[[gnu::always_inline]] inline void RadialOf(const Lanes& qx, const Lanes& qy, const Lanes& qz,
                                            const Eigen::Vector3d& axis, Radial& r) {
  const double ax = axis.x(), ay = axis.y(), az = axis.z();
  r.t = qx * ax + qy * ay + qz * az;
  r.x = qx - r.t * ax;
  r.y = qy - r.t * ay;
  r.z = qz - r.t * az;
  const Lanes squared = r.x * r.x + r.y * r.y + r.z * r.z;
  r.distance = Lanes{std::sqrt(squared[0]), std::sqrt(squared[1]), std::sqrt(squared[2]),
                     std::sqrt(squared[3])};
}

// A chunk's Gauss-Newton sums, column by column: terms[k][0] is block k's residual f and
// terms[k][1 .. kN] its Jacobian row J, four points' lanes each; H's upper triangle (H(r, c), r <=
// c, stored by column or by row) gets J[r] J[c] and g[c] gets f J[c], block after block in
// order. One column's accumulators fit in the registers, where a whole triangle's (21 to 28) did
// not and were spilled to the stack and read back every block (model_fit's BlockPass, the wall
// fit's passes).
constexpr int kMaxTerms = 7;  // a residual and up to six Jacobian entries
enum class Upper { kByColumn, kByRow };
template <int kN, Upper kLayout>
constexpr int UpperIndex(int r, int c) {
  return kLayout == Upper::kByColumn ? c * (c + 1) / 2 + r : r * kN - r * (r - 1) / 2 + c - r;
}
template <int kN, Upper kLayout, int kC>
[[gnu::always_inline]] inline void AccumulateColumn(const Lanes (*terms)[kMaxTerms], size_t blocks,
                                                    Lanes* H, Lanes* g) {
  Lanes acc[kC + 1], ga = g[kC];
  for (int r = 0; r <= kC; ++r) acc[r] = H[UpperIndex<kN, kLayout>(r, kC)];
  for (size_t k = 0; k < blocks; ++k) {
    const Lanes* t = terms[k];
    const Lanes j = t[1 + kC];
    ga += t[0] * j;
    for (int r = 0; r <= kC; ++r) acc[r] += t[1 + r] * j;
  }
  for (int r = 0; r <= kC; ++r) H[UpperIndex<kN, kLayout>(r, kC)] = acc[r];
  g[kC] = ga;
}
template <int kN, Upper kLayout, int... kC>
[[gnu::always_inline]] inline void AccumulateColumns(const Lanes (*terms)[kMaxTerms], size_t blocks,
                                                     Lanes* H, Lanes* g,
                                                     std::integer_sequence<int, kC...>) {
  (AccumulateColumn<kN, kLayout, kC>(terms, blocks, H, g), ...);
}
template <int kN, Upper kLayout>
[[gnu::always_inline]] inline void AccumulateChunk(const Lanes (*terms)[kMaxTerms], size_t blocks,
                                                   Lanes* H, Lanes* g) {
  static_assert(kN + 1 <= kMaxTerms);
  AccumulateColumns<kN, kLayout>(terms, blocks, H, g, std::make_integer_sequence<int, kN>{});
}

}  // namespace cylpose::estimator::lanes
