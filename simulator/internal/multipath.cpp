#include "simulator/internal/multipath.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "core/avx2_clones.h"
#include "simulator/internal/pixel_kernels.h"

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
  for (auto* s : {&qx, &qy, &qz, &wx, &wy, &wz, &range, &soft2, &w_norm, &w_abs, &q_abs}) {
    s->clear();
  }
  const float inv_f = 1.0f / v.focal_px;  // a pixel's width / range
  auto emit = [&](const Sums& c, int block) {
    if (!(c[0] > 0)) return;
    qx.push_back(c[1] / c[0]);
    qy.push_back(c[2] / c[0]);
    qz.push_back(c[3] / c[0]);
    wx.push_back(c[4]);
    wy.push_back(c[5]);
    wz.push_back(c[6]);
    w_norm.push_back(std::sqrt(c[4] * c[4] + c[5] * c[5] + c[6] * c[6]));
    w_abs.push_back(std::abs(c[4]) + std::abs(c[5]) + std::abs(c[6]));
    q_abs.push_back(std::abs(qx.back()) + std::abs(qy.back()) + std::abs(qz.back()));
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
    for (auto* s : {&qx, &qy, &qz, &wx, &wy, &wz, &range, &w_norm, &w_abs, &q_abs}) s->push_back(0);
    soft2.push_back(1);
  }
}

namespace {

// The samples' biases eight receivers at a time. Each receiver keeps its own sums per source
// lane (lane j % kMultipathLanes, in the sources' order), so its bias has the bits of the
// receiver-at-a-time sum (BiasAt). That sum is bound by the division and the square root each
// pair takes (llvm-mca: 9 cycles a pass of eight pairs), and most pairs weigh nothing (a source
// behind the receiver's tangent plane or the receiver behind the source's: 86-93 % in a paper-lab
// view), so bounds over the group leave out the sources that surely weigh nothing for all eight,
// and only the others are weighed. A pair left out would add +0 to its lane sums, which start at
// +0 and so stay as they are.
constexpr int kGroup = 8;
static_assert(kGroup == kMultipathLanes, "the lanes' sums by source are kept per receiver");

// A receiver as the sums read it: its point and unit normal in the camera frame, its range and
// incidence.
struct Receiver {
  float px, py, pz, nx, ny, nz, r, cos_theta;
};
[[gnu::always_inline]] inline Receiver ReceiverAt(const MultipathView& v, int i) {
  const MultipathPixels& px = *v.pixels;
  const float t = px.t[i];
  Receiver g{t * v.x[i], t * v.y[i], t, px.nx[i], px.ny[i], px.nz[i], t * v.ray[i], 0};
  g.cos_theta = std::max(1e-3f, -(g.nx * g.px + g.ny * g.py + g.nz * g.pz) / g.r);
  return g;
}

// Source j's terms for the receiver at p (normal n, range r) into its lane's sums:
// (W . u)+ (-n . u)+ / (d^2 + soft^2), u = d / |d|, one division and one square root.
[[gnu::always_inline]] inline void AddPair(const MultipathSources& s, int j, float px, float py,
                                           float pz, float nx, float ny, float nz, float r,
                                           float* sum_w, float* sum_we) {
  const float dx = px - s.qx[j], dy = py - s.qy[j], dz = pz - s.qz[j];
  const float d2 = std::max(dx * dx + dy * dy + dz * dz, 1e-12f);
  const float emit = std::max(0.0f, s.wx[j] * dx + s.wy[j] * dy + s.wz[j] * dz);
  const float take = std::max(0.0f, -(nx * dx + ny * dy + nz * dz));
  const float w = emit * take / (d2 * (d2 + s.soft2[j]));
  *sum_w += w;
  *sum_we += w * std::max(0.0f, s.range[j] + std::sqrt(d2) - r);
}

// The range bias from the indirect light's summed weight and weighted excess path.
[[gnu::always_inline]] inline float BiasOf(float scale, const Receiver& g, float sum_w,
                                           float sum_we) {
  const float k = scale * g.r * g.r / (kPiF * g.cos_theta);
  return k * sum_we / (2 * (1 + k * sum_w));
}

// Eight receivers' fields, each a plane (the weights' loop runs over the receivers).
struct Receivers {
  float px[kGroup], py[kGroup], pz[kGroup];  // the point, camera frame
  float nx[kGroup], ny[kGroup], nz[kGroup];  // its unit normal
  float r[kGroup];                           // its range
};

// pixel[0, 8)'s biases into bias[0, 8); `live` holds s.size() ints of scratch.
[[gnu::always_inline]] inline void BiasesAt(const MultipathView& v, const MultipathSources& s,
                                            float scale, const int* pixel, int* live, float* bias) {
  Receiver one[kGroup];
  Receivers g;
  for (int l = 0; l < kGroup; ++l) {
    one[l] = ReceiverAt(v, pixel[l]);
    g.px[l] = one[l].px;
    g.py[l] = one[l].py;
    g.pz[l] = one[l].pz;
    g.nx[l] = one[l].nx;
    g.ny[l] = one[l].ny;
    g.nz[l] = one[l].nz;
    g.r[l] = one[l].r;
  }
  const int n = s.size();
  const float *qx = s.qx.data(), *qy = s.qy.data(), *qz = s.qz.data();
  const float *wx = s.wx.data(), *wy = s.wy.data(), *wz = s.wz.data();
  // The group's bounds: the points' centroid c and radius rp, their mean normal nm and how far
  // each normal is from it (dn), and how far in front of c along nm the points reach (a).
  float cx = 0, cy = 0, cz = 0, mx = 0, my = 0, mz = 0;
  for (int l = 0; l < kGroup; ++l) {
    cx += g.px[l], cy += g.py[l], cz += g.pz[l];
    mx += g.nx[l], my += g.ny[l], mz += g.nz[l];
  }
  cx /= kGroup, cy /= kGroup, cz /= kGroup, mx /= kGroup, my /= kGroup, mz /= kGroup;
  float rp = 0, dn = 0, a = 0;
  const float mc = mx * cx + my * cy + mz * cz;
  for (int l = 0; l < kGroup; ++l) {
    const float ex = g.px[l] - cx, ey = g.py[l] - cy, ez = g.pz[l] - cz;
    const float fx = g.nx[l] - mx, fy = g.ny[l] - my, fz = g.nz[l] - mz;
    rp = std::max(rp, std::sqrt(ex * ex + ey * ey + ez * ez));
    dn = std::max(dn, std::sqrt(fx * fx + fy * fy + fz * fz));
    a = std::max(a, mc - (mx * g.px[l] + my * g.py[l] + mz * g.pz[l]));
  }
  const float c1 = std::abs(cx) + std::abs(cy) + std::abs(cz);
  // The sources that may reach one of the eight, in order, eight sources at a time. With d the
  // pair's p - q and dq = c - q, the emission W . d <= W . dq + |W| rp and the take
  // -n . d <= -nm . dq + a + dn (|dq| + rp), |dq| bounded by |dq|_1 (no square root); a source
  // is left out when either bound is at most -margin, the margin (1e-4 of the coordinates' and
  // distances' size in metres, times |W|_1 for the emission) a hundred times the float error of
  // the pair's own sums (4e-7 |d|) and of the bounds': a source left out has emission or take
  // <= 0 for each of the eight as the pass below computes them, which weighs +0. A source that
  // emits nothing (W = 0, the padding) is left out too. In a paper-lab view 31 % of the sources
  // are kept for a group (groups of receivers of one normal's cell, MultipathReceivers::Collect;
  // 51 % for runs of neighbouring receivers).
  const float *wn = s.w_norm.data(), *w1 = s.w_abs.data(), *q1 = s.q_abs.data();
  int m = 0;
  for (int j0 = 0; j0 < n; j0 += kMultipathLanes) {
    Sums q[3], w[3], norm, abs_w, abs_q;
    std::memcpy(&q[0], qx + j0, sizeof(Sums));
    std::memcpy(&q[1], qy + j0, sizeof(Sums));
    std::memcpy(&q[2], qz + j0, sizeof(Sums));
    std::memcpy(&w[0], wx + j0, sizeof(Sums));
    std::memcpy(&w[1], wy + j0, sizeof(Sums));
    std::memcpy(&w[2], wz + j0, sizeof(Sums));
    std::memcpy(&norm, wn + j0, sizeof(Sums));
    std::memcpy(&abs_w, w1 + j0, sizeof(Sums));
    std::memcpy(&abs_q, q1 + j0, sizeof(Sums));
    const Sums dx = cx - q[0], dy = cy - q[1], dz = cz - q[2];
    const Sums zero = {};
    const Sums dist = (dx < zero ? -dx : dx) + (dy < zero ? -dy : dy) + (dz < zero ? -dz : dz) + rp;
    const Sums emit = w[0] * dx + w[1] * dy + w[2] * dz + norm * rp;
    const Sums take = a - (mx * dx + my * dy + mz * dz) + dn * dist;
    const Sums margin = 1e-4f * (1 + abs_q + c1 + dist);
    const SumsMask out = (emit <= -(margin * abs_w)) | (take <= -margin);
    for (int k = 0; k < kMultipathLanes; ++k) {  // kept unless left out (no branch)
      live[m] = j0 + k;
      m += out[k] == 0;
    }
  }
  // Their weights, each into its lane's sums (a receiver's pair that weighs nothing adds +0).
  float lane_w[kMultipathLanes][kGroup] = {}, lane_we[kMultipathLanes][kGroup] = {};
  for (int k = 0; k < m; ++k) {
    const int j = live[k];
    float* sw = lane_w[j % kMultipathLanes];
    float* swe = lane_we[j % kMultipathLanes];
    for (int l = 0; l < kGroup; ++l) {
      AddPair(s, j, g.px[l], g.py[l], g.pz[l], g.nx[l], g.ny[l], g.nz[l], g.r[l], &sw[l], &swe[l]);
    }
  }
  float sum_w[kGroup] = {}, sum_we[kGroup] = {};
  for (int lane = 0; lane < kMultipathLanes; ++lane) {
    for (int l = 0; l < kGroup; ++l) {
      sum_w[l] += lane_w[lane][l];
      sum_we[l] += lane_we[lane][l];
    }
  }
  for (int l = 0; l < kGroup; ++l) bias[l] = BiasOf(scale, one[l], sum_w[l], sum_we[l]);
}

// The range bias of receiver pixel i (a robot or occluder return), along its ray: the sum over
// every source, eight lanes at a time, for the few receivers whose cell's sample is elsewhere.
// Inlined into AddMultipathBias, compiled for AVX2 and for the baseline (as the pixel kernels:
// target_clones without FMA, so both give the same bytes): eight lanes are one AVX register.
[[gnu::always_inline]] inline float BiasAt(const MultipathView& v, const MultipathSources& s,
                                           float scale, int i) {
  const Receiver g = ReceiverAt(v, i);
  // Sums in kMultipathLanes lanes (a fixed order: the loop vectorizes without reassociating).
  float lane_w[kMultipathLanes] = {}, lane_we[kMultipathLanes] = {};
  for (int j0 = 0; j0 < s.size(); j0 += kMultipathLanes) {
    for (int l = 0; l < kMultipathLanes; ++l) {
      AddPair(s, j0 + l, g.px, g.py, g.pz, g.nx, g.ny, g.nz, g.r, &lane_w[l], &lane_we[l]);
    }
  }
  float sum_w = 0, sum_we = 0;
  for (int l = 0; l < kMultipathLanes; ++l) {
    sum_w += lane_w[l];
    sum_we += lane_we[l];
  }
  return BiasOf(scale, g, sum_w, sum_we);
}

// A robot's or occluder's return (without a branch: most rows mix sky, floor and the robot).
bool IsReceiver(const MultipathView& v, int i, const float* depth_m) {
  return RobotOrOccluder(v.pixels->object[i], v.floor_object) & (depth_m[i] > 0);
}

}  // namespace

void MultipathReceivers::Collect(const MultipathView& v, const float* depth_m, float* sample_bias) {
  const MultipathPixels& px = *v.pixels;
  // Every sample NaN, then those that are receivers listed.
  found_.resize(static_cast<size_t>((v.W + 1) / 2) * ((v.H + 1) / 2));
  int n = 0;
  for (int row = 0; row < v.H; row += 2) {
    for (int u = 0; u < v.W; u += 2) {
      const int i = row * v.W + u;
      sample_bias[i] = NAN;
      found_[n] = i;
      n += IsReceiver(v, i, depth_m);
    }
  }
  // By the normal's cell on a 32 x 32 grid over (nx, ny), in pixel order within a cell (a
  // counting sort), padded to groups of eight with the last: neighbours in a cell face alike,
  // which keeps a group's bounds tight; the order changes no receiver's bias.
  constexpr int kCells = 32;
  auto bin = [](float n) {  // a normal's component in [-1, 1] to 0..kCells-1 (NaN: 0)
    const float f = (n + 1) * (kCells / 2);
    return f >= 1 ? (f < kCells - 1 ? static_cast<int>(f) : kCells - 1) : 0;
  };
  auto cell = [&](int i) { return bin(px.ny[i]) * kCells + bin(px.nx[i]); };
  start_.assign(kCells * kCells + 1, 0);
  for (int k = 0; k < n; ++k) ++start_[cell(found_[k]) + 1];
  for (int c = 0; c < kCells * kCells; ++c) start_[c + 1] += start_[c];
  pixel.resize((n + kMultipathLanes - 1) / kMultipathLanes * kMultipathLanes);
  for (int k = 0; k < n; ++k) pixel[start_[cell(found_[k])]++] = found_[k];
  for (size_t k = n; k < pixel.size(); ++k) pixel[k] = pixel[n - 1];  // the last group's padding
}

CYLPOSE_AVX2_CLONES void ComputeMultipathSamples(const MultipathView& v, const MultipathSources& s,
                                                 float scale, const MultipathReceivers& r, int g0,
                                                 int g1, float* sample_bias) {
  std::vector<int> live(s.size());
  for (int g = g0; g < g1; ++g) {
    const int* group = r.pixel.data() + kGroup * g;
    float out[kGroup];
    BiasesAt(v, s, scale, group, live.data(), out);
    for (int l = 0; l < kGroup; ++l) sample_bias[group[l]] = out[l];
  }
}

CYLPOSE_AVX2_CLONES void AddMultipathBias(const MultipathView& v, const MultipathSources& s,
                                          float scale, int v0, int v1, const float* sample_bias,
                                          float* depth_m) {
  const int* object = v.pixels->object.data();
  constexpr int kRun = 16;  // pixels without a robot's or occluder's hit pass sixteen at a time
  for (int row = v0; row < v1; ++row) {
    for (int u = 0; u < v.W; ++u) {
      const int i = row * v.W + u;
      if (u % kRun == 0 && u + kRun <= v.W && !AnyObject16(object + i, v.floor_object)) {
        u += kRun - 1;
        continue;
      }
      if (!IsReceiver(v, i, depth_m)) continue;
      // A receiver takes its 2 x 2 cell's sample when that is a receiver on the same object
      // (the bias varies over millimetres there), else its own.
      const int sample = (row & ~1) * v.W + (u & ~1);
      const float bias = !std::isnan(sample_bias[sample]) && object[sample] == object[i]
                             ? sample_bias[sample]
                             : BiasAt(v, s, scale, i);
      depth_m[i] += bias / v.ray[i];
    }
  }
}

}  // namespace cylpose::simulator::internal
