#include "simulator/internal/multipath.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/avx2_clones.h"

namespace cylpose::simulator::internal {

namespace {

constexpr float kPiF = 3.14159265f;

// A block's sums as one vector: a (albedo x solid angle), a t x, a t y, a t (the centroid's),
// a nx, a ny, a nz (the emission), a t ray (the range). Eight float lanes, each summed in the
// pixels' order as eight scalars would be: the same bits, one addition a pixel.
using Sums = float __attribute__((vector_size(32)));
using SumsMask = std::int32_t __attribute__((vector_size(32)));
// For a std::vector of them: a vector type as a template argument loses its alignment.
struct alignas(32) BlockSums {
  Sums s;
};

// Row `row`'s pixels [u0, u1) into the floor's sums and the quadrant's: each hit's terms go to
// one of the two, the other adding +0 (which leaves any sum but -0 as it is, and no sum of these
// is -0: they start at +0, and x + -x is +0).
[[gnu::always_inline]] inline void AddSegment(const MultipathView& v, int row, int u0, int u1,
                                              Sums* floor, Sums* quadrant) {
  const MultipathPixels& px = *v.pixels;
  const int base = row * v.W, floor_object = v.floor_object;
  const int* object = px.object.data() + base;
  const float *t = px.t.data() + base, *nx = px.nx.data() + base, *ny = px.ny.data() + base,
              *nz = px.nz.data() + base;
  const float *x = v.x + base, *y = v.y + base, *ray = v.ray + base;
  const float *solid_angle = v.solid_angle + base, *albedo = v.albedo;
  Sums f = *floor, q = *quadrant;
  for (int u = u0; u < u1; ++u) {
    const int o = object[u];
    if (o < 0) continue;
    const float a = albedo[o + 1] * solid_angle[u], at = a * t[u];
    const Sums scale = {a, at, at, at, a, a, a, at};
    const Sums factor = {1.0f, x[u], y[u], 1.0f, nx[u], ny[u], nz[u], ray[u]};
    const Sums terms = scale * factor;
    const std::int32_t m = -static_cast<std::int32_t>(o == floor_object);  // all ones or none
    const SumsMask on_floor = {m, m, m, m, m, m, m, m};
    f += reinterpret_cast<Sums>(reinterpret_cast<SumsMask>(terms) & on_floor);
    q += reinterpret_cast<Sums>(reinterpret_cast<SumsMask>(terms) & ~on_floor);
  }
  *floor = f;
  *quadrant = q;
}

constexpr int kFloorBlock = 2 * kMultipathBlock;  // the floor is smooth: blocks twice the size

// A whole row, block by block, into each floor block's sums and its quadrants' (four a block,
// row-major; `half` picks the upper or the lower two). A block's pixels still reach its sums in
// its own rows' and columns' order, so the sums are those of a block-at-a-time walk, while the
// nine arrays are read in their memory order.
CYLPOSE_AVX2_CLONES void AddRow(const MultipathView& v, int row, int half, BlockSums* floor,
                                BlockSums* quadrants) {
  for (int a0 = 0, k = 0; a0 < v.W; a0 += kFloorBlock, ++k) {
    BlockSums* q = quadrants + 4 * k + 2 * half;
    AddSegment(v, row, a0, std::min(v.W, a0 + kMultipathBlock), &floor[k].s, &q[0].s);
    AddSegment(v, row, a0 + kMultipathBlock, std::min(v.W, a0 + kFloorBlock), &floor[k].s, &q[1].s);
  }
}

}  // namespace

void MultipathSources::Build(const MultipathView& v) {
  for (auto* s : {&qx, &qy, &qz, &wx, &wy, &wz, &range, &soft2}) s->clear();
  const float inv_f = 1.0f / v.focal_px;  // a pixel's width / range
  auto emit = [&](const Sums& c, int block) {
    if (!(c[0] > 0)) return;
    qx.push_back(c[1] / c[0]);
    qy.push_back(c[2] / c[0]);
    qz.push_back(c[3] / c[0]);
    wx.push_back(c[4]);
    wy.push_back(c[5]);
    wz.push_back(c[6]);
    const float r = c[7] / c[0];
    range.push_back(r);
    const float half = 0.5f * block * inv_f * r;
    soft2.push_back(half * half);
  };
  const int blocks = (v.W + kFloorBlock - 1) / kFloorBlock;  // a row of floor blocks
  std::vector<BlockSums> floor(blocks), quadrants(4 * blocks);
  for (int b0 = 0; b0 < v.H; b0 += kFloorBlock) {
    std::fill(floor.begin(), floor.end(), BlockSums{});
    std::fill(quadrants.begin(), quadrants.end(), BlockSums{});
    for (int row = b0; row < std::min(v.H, b0 + kFloorBlock); ++row) {
      AddRow(v, row, row - b0 >= kMultipathBlock, floor.data(), quadrants.data());
    }
    for (int k = 0; k < blocks; ++k) {
      emit(floor[k].s, kFloorBlock);
      for (int j = 0; j < 4; ++j) emit(quadrants[4 * k + j].s, kMultipathBlock);
    }
  }
  while (qx.size() % kMultipathLanes != 0) {  // sources that emit nothing
    for (auto* s : {&qx, &qy, &qz, &wx, &wy, &wz, &range}) s->push_back(0);
    soft2.push_back(1);
  }
}

namespace {

// The range bias of receiver pixel i (a robot or occluder return), along its ray. Inlined into
// the two passes below, each compiled for AVX2 and for the baseline (as the pixel kernels:
// target_clones without FMA, so both give the same bytes): eight lanes are one AVX register.
[[gnu::always_inline]] inline float BiasAt(const MultipathView& v, const MultipathSources& s,
                                           float scale, int i) {
  const MultipathPixels& px = *v.pixels;
  const int n = s.size();
  const float *qx = s.qx.data(), *qy = s.qy.data(), *qz = s.qz.data();
  const float *wx = s.wx.data(), *wy = s.wy.data(), *wz = s.wz.data();
  const float *range = s.range.data(), *soft2 = s.soft2.data();
  const float x = v.x[i], y = v.y[i], t = px.t[i];
  const float px_ = t * x, py = t * y, pz = t;
  const float nx = px.nx[i], ny = px.ny[i], nz = px.nz[i];
  const float r = t * v.ray[i];
  const float cos_theta = std::max(1e-3f, -(nx * px_ + ny * py + nz * pz) / r);
  // Sums in kMultipathLanes lanes (a fixed order: the loop vectorizes without reassociating).
  float lane_w[kMultipathLanes] = {}, lane_we[kMultipathLanes] = {};
  for (int j0 = 0; j0 < n; j0 += kMultipathLanes) {
    for (int l = 0; l < kMultipathLanes; ++l) {
      const int j = j0 + l;
      const float dx = px_ - qx[j], dy = py - qy[j], dz = pz - qz[j];
      const float d2 = std::max(dx * dx + dy * dy + dz * dz, 1e-12f);
      // (W . u)+ (-n . u)+ / (d^2 + soft^2), u = d / |d|: one division, one square root.
      const float emit = std::max(0.0f, wx[j] * dx + wy[j] * dy + wz[j] * dz);
      const float take = std::max(0.0f, -(nx * dx + ny * dy + nz * dz));
      const float w = emit * take / (d2 * (d2 + soft2[j]));
      lane_w[l] += w;
      lane_we[l] += w * std::max(0.0f, range[j] + std::sqrt(d2) - r);
    }
  }
  float sum_w = 0, sum_we = 0;
  for (int l = 0; l < kMultipathLanes; ++l) {
    sum_w += lane_w[l];
    sum_we += lane_we[l];
  }
  const float k = scale * r * r / (kPiF * cos_theta);
  return k * sum_we / (2 * (1 + k * sum_w));
}

bool IsReceiver(const MultipathView& v, int i, const float* depth_m) {
  const int o = v.pixels->object[i];
  return o >= 0 && o != v.floor_object && depth_m[i] > 0;
}

}  // namespace

CYLPOSE_AVX2_CLONES void ComputeMultipathSamples(const MultipathView& v, const MultipathSources& s,
                                                 float scale, int v0, int v1, const float* depth_m,
                                                 float* sample_bias) {
  for (int row = v0 + (v0 & 1); row < v1; row += 2) {
    for (int u = 0; u < v.W; u += 2) {
      const int i = row * v.W + u;
      sample_bias[i] = IsReceiver(v, i, depth_m) ? BiasAt(v, s, scale, i) : NAN;
    }
  }
}

CYLPOSE_AVX2_CLONES void AddMultipathBias(const MultipathView& v, const MultipathSources& s,
                                          float scale, int v0, int v1, const float* sample_bias,
                                          float* depth_m) {
  for (int row = v0; row < v1; ++row) {
    for (int u = 0; u < v.W; ++u) {
      const int i = row * v.W + u;
      if (!IsReceiver(v, i, depth_m)) continue;
      // A receiver takes its 2 x 2 cell's sample when that is a receiver on the same object
      // (the bias varies over millimetres there), else its own.
      const int sample = (row & ~1) * v.W + (u & ~1);
      const float bias =
          !std::isnan(sample_bias[sample]) && v.pixels->object[sample] == v.pixels->object[i]
              ? sample_bias[sample]
              : BiasAt(v, s, scale, i);
      depth_m[i] += bias / v.ray[i];
    }
  }
}

}  // namespace cylpose::simulator::internal
