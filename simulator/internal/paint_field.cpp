#include "simulator/internal/paint_field.h"

#include <algorithm>
#include <iterator>

#include "core/avx2_clones.h"
#include "simulator/random.h"

namespace cylpose::simulator::internal {

void PaintField::Rekey(std::uint64_t key) {
  if (key == key_) return;
  key_ = key;
  last_ = -1;
  std::fill(std::begin(filled_), std::end(filled_), false);
}

int PaintField::Find(std::uint64_t x0, std::uint64_t y0, std::uint64_t z0) {
  const int slot = static_cast<int>(
      (x0 * 0x9E3779B97F4A7C15ULL + y0 * 0xC2B2AE3D27D4EB4FULL + z0 * 0x165667B19E3779F9ULL) >> 56);
  static_assert(kCells == 256, "the slot is the hash's top 8 bits");
  Cell& cell = cells_[slot];
  if (filled_[slot] && cell.x0 == x0 && cell.y0 == y0 && cell.z0 == z0) return slot;
  for (int corner = 0; corner < 8; ++corner) {
    const int i = corner & 1, j = (corner >> 1) & 1, l = corner >> 2;
    const std::uint64_t node =
        Mix64(key_ ^ ((x0 + i) * 0x9E3779B97F4A7C15ULL) ^ ((y0 + j) * 0xC2B2AE3D27D4EB4FULL) ^
              ((z0 + l) * 0x165667B19E3779F9ULL));
    cell.nodes[corner] = 2 * CounterRng::UniformFFromBits(node) - 1;
  }
  cell.x0 = x0;
  cell.y0 = y0;
  cell.z0 = z0;
  filled_[slot] = true;
  return slot;
}

float PaintField::operator()(const Eigen::Vector3f& p) {
  float terms[kPaintTerms], value;
  Terms(p, terms, 1, 0);
  BlendPaint(1, terms, 1, &value);
  return value;
}

CYLPOSE_AVX2_CLONES void BlendPaint(int n, const float* __restrict terms, int stride,
                                    float* __restrict out) {
  const float *sx = terms, *sy = terms + stride, *sz = terms + 2 * stride;
  for (int k = 0; k < n; ++k) {
    float value = 0;
    for (int corner = 0; corner < 8; ++corner) {
      const int i = corner & 1, j = (corner >> 1) & 1, l = corner >> 2;
      const float weight =
          (i ? sx[k] : 1 - sx[k]) * (j ? sy[k] : 1 - sy[k]) * (l ? sz[k] : 1 - sz[k]);
      value += weight * terms[(3 + corner) * stride + k];
    }
    out[k] = 1.7320508f * value;
  }
}

}  // namespace cylpose::simulator::internal
