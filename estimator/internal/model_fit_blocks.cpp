#include "estimator/internal/model_fit_blocks.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/avx2_clones.h"
#include "estimator/internal/model_fit_geometry.h"
#include "estimator/internal/radial_lanes.h"
#include "robots/distance_field.h"

namespace cylpose::estimator::model_fit {

namespace block_kernels {
namespace {

// The helpers below return four-lane vectors by value, which GCC warns would pass differently
// with AVX than without (-Wpsabi, off for this file): they are in this file alone, inlined.
using lanes::Lanes;
constexpr size_t kLanes = Blocks::kLanes;

// By reference, not by value: a 32-byte vector in a register is an AVX calling convention.
inline void Load(const std::vector<double>& values, size_t i, Lanes& out) {
  std::memcpy(&out, &values[i], sizeof out);
}
// Three coordinates' four lanes at i.
inline void Load3(const std::vector<double>& x, const std::vector<double>& y,
                  const std::vector<double>& z, size_t i, Lanes& a, Lanes& b, Lanes& c) {
  Load(x, i, a);
  Load(y, i, b);
  Load(z, i, c);
}
inline double Sum(const Lanes& x) { return (x[0] + x[1]) + (x[2] + x[3]); }
inline Lanes Splat(double x) { return Lanes{x, x, x, x}; }
inline Lanes Abs(const Lanes& x) { return x < 0 ? -x : x; }
// The file is compiled without errno for the library's sqrt (CMakeLists.txt): the same correctly
// rounded root, in one vector instruction.
inline Lanes Sqrt(const Lanes& x) {
  return Lanes{std::sqrt(x[0]), std::sqrt(x[1]), std::sqrt(x[2]), std::sqrt(x[3])};
}

// Whether any lane of a comparison holds.
template <typename Mask>
inline bool Any(const Mask& m) {
  return (m[0] | m[1] | m[2] | m[3]) != 0;
}

// n = (a / length) in the lanes of `where`, n as it is in the others; nothing computed where no
// lane is in it.
template <typename Mask>
[[gnu::always_inline]] inline void DividedWhere(const Mask& where, const Lanes& length,
                                                const Lanes& ax, const Lanes& ay, const Lanes& az,
                                                Lanes& nx, Lanes& ny, Lanes& nz) {
  if (!Any(where)) return;
  const Lanes safe = where ? length : Splat(1);
  nx = where ? ax / safe : nx;
  ny = where ? ay / safe : ny;
  nz = where ? az / safe : nz;
}

// robots::SignedDistance's closed forms, lane by lane, with selects for its branches; the
// normal too with kNormals. A branch that no lane takes is not computed (a cylinder's rim, a
// box's outside: their roots and their normals' divisions): the lanes select the same values
// either way.
template <BlockSurface kSurface, bool kNormals = true>
[[gnu::always_inline]] inline void Surface(const BlockSurfaceInput& in, const Blocks* b, size_t i,
                                           const Lanes& gx, const Lanes& gy, const Lanes& gz,
                                           Lanes& d, Lanes& nx, Lanes& ny, Lanes& nz) {
  const Lanes zero = Splat(0), one = Splat(1);
  if constexpr (kSurface == BlockSurface::kCylinder) {
    const Lanes rho = Sqrt(gx * gx + gy * gy);
    const Lanes dr = rho - in.radius, dz = Abs(gz) - in.half[2];
    const auto rim = (dr > 0) & (dz > 0);
    const auto side = dr > dz;
    d = side ? dr : dz;
    Lanes rim_d = d;  // read in the rim's lanes alone: its root only where some lane is on it
    if (Any(rim)) {
      rim_d = Sqrt(dr * dr + dz * dz);
      d = rim ? rim_d : d;
    }
    if constexpr (kNormals) {
      const auto on_axis = rho <= 1e-12;
      const Lanes safe_rho = on_axis ? one : rho;
      const Lanes rad_x = on_axis ? one : gx / safe_rho, rad_y = on_axis ? zero : gy / safe_rho;
      const Lanes axial = gz >= 0 ? one : -one;
      nx = side ? rad_x : zero;
      ny = side ? rad_y : zero;
      nz = side ? zero : axial;
      DividedWhere(rim, rim_d, dr * rad_x, dr * rad_y, dz * axial, nx, ny, nz);
    }
  } else if constexpr (kSurface == BlockSurface::kBox) {
    const Lanes qx = Abs(gx) - in.half[0], qy = Abs(gy) - in.half[1], qz = Abs(gz) - in.half[2];
    const Lanes ox = qx > 0 ? qx : zero, oy = qy > 0 ? qy : zero, oz = qz > 0 ? qz : zero;
    // Outside where the squares' sum is positive (its root is exactly then), the root only
    // where some lane is.
    const Lanes outside_sq = ox * ox + oy * oy + oz * oz;
    const auto out = outside_sq > 0;
    const Lanes outside = Any(out) ? Sqrt(outside_sq) : zero;
    // Inside: the first axis of the largest q (Eigen's maxCoeff).
    const auto ax = (qx >= qy) & (qx >= qz);
    const auto ay = ~ax & (qy >= qz);
    const auto az = ~ax & ~ay;
    d = out ? outside : ax ? qx : ay ? qy : qz;
    if constexpr (kNormals) {
      const Lanes sx = gx >= 0 ? one : -one, sy = gy >= 0 ? one : -one, sz = gz >= 0 ? one : -one;
      nx = ax ? sx : zero;
      ny = ay ? sy : zero;
      nz = az ? sz : zero;
      DividedWhere(out, outside, sx * ox, sy * oy, sz * oz, nx, ny, nz);
    }
  } else if constexpr (kSurface == BlockSurface::kSphere) {
    const Lanes r = Sqrt(gx * gx + gy * gy + gz * gz);
    if constexpr (kNormals) {
      const auto centre = r <= 1e-12;
      const Lanes safe = centre ? one : r;
      nx = centre ? one : gx / safe;
      ny = centre ? zero : gy / safe;
      nz = centre ? zero : gz / safe;
    }
    d = r - in.radius;
  } else {  // a mesh's distance linearised at its sample: d0 + n0 . (p - p0)
    Lanes px, py, pz, d0;
    Load3(b->n0x, b->n0y, b->n0z, i, nx, ny, nz);
    Load3(b->p0x, b->p0y, b->p0z, i, px, py, pz);
    Load(b->d0, i, d0);
    d = d0 + (nx * (gx - px) + ny * (gy - py) + nz * (gz - pz));
  }
}

// p_G = Rg m + tg.
[[gnu::always_inline]] inline void ToGeometry(const BlockSurfaceInput& at, const Lanes& mx,
                                              const Lanes& my, const Lanes& mz, Lanes& gx,
                                              Lanes& gy, Lanes& gz) {
  const double* Rg = at.Rg;
  gx = Rg[0] * mx + Rg[1] * my + Rg[2] * mz + at.tg[0];
  gy = Rg[3] * mx + Rg[4] * my + Rg[5] * mz + at.tg[1];
  gz = Rg[6] * mx + Rg[7] * my + Rg[8] * mz + at.tg[2];
}

// n_B = Rg^T n_G.
[[gnu::always_inline]] inline void ToBase(const BlockSurfaceInput& at, const Lanes& gx,
                                          const Lanes& gy, const Lanes& gz, Lanes& nx, Lanes& ny,
                                          Lanes& nz) {
  const double* Rg = at.Rg;
  nx = Rg[0] * gx + Rg[3] * gy + Rg[6] * gz;
  ny = Rg[1] * gx + Rg[4] * gy + Rg[7] * gz;
  nz = Rg[2] * gx + Rg[5] * gy + Rg[8] * gz;
}

// A chunk of Pass's blocks of four points (each block's f and u[0..5]: lanes::AccumulateChunk).
constexpr size_t kChunk = 32;

// A point's sums (S, v over its u = s (m x n, n), f its Huber residual, and f^2) in four lanes,
// the blocks in order. The surface's terms of a chunk of blocks first, then the sums column by
// column over the chunk: each accumulator adds the same products in the same order as one loop
// over blocks would.
template <BlockSurface kSurface, bool kCorrected>
[[gnu::always_inline]] inline void Pass(const BlockPassInput& in, BlockSums* out) {
  const Blocks& b = *in.blocks;
  const double* Rc = in.Rc;
  const Lanes one = Splat(1), k = Splat(in.huber);
  Lanes S[21] = {}, v[6] = {}, cost = {};
  Lanes terms[kChunk][lanes::kMaxTerms];
  for (size_t i = in.begin; i < in.end;) {
    size_t blocks = 0;
    for (; blocks < kChunk && i < in.end; ++blocks, i += kLanes) {
      Lanes mx, my, mz, w;
      Load3(b.px, b.py, b.pz, i, mx, my, mz);
      Load(b.inv_sigma, i, w);
      if constexpr (kCorrected) {  // turned about its eye by the camera's increment
        Lanes ex, ey, ez;
        Load3(b.ex, b.ey, b.ez, i, ex, ey, ez);
        const Lanes rx = mx - ex, ry = my - ey, rz = mz - ez;
        mx = (Rc[0] * rx + Rc[1] * ry + Rc[2] * rz) + ex + in.tc[0];
        my = (Rc[3] * rx + Rc[4] * ry + Rc[5] * rz) + ey + in.tc[1];
        mz = (Rc[6] * rx + Rc[7] * ry + Rc[8] * rz) + ez + in.tc[2];
      }
      Lanes gx, gy, gz, d, ngx, ngy, ngz, nx, ny, nz;
      ToGeometry(in.at, mx, my, mz, gx, gy, gz);
      Surface<kSurface>(in.at, &b, i, gx, gy, gz, d, ngx, ngy, ngz);
      ToBase(in.at, ngx, ngy, ngz, nx, ny, nz);
      // Huber (HuberResidual): f = z within k, sign(z) sqrt(2 k |z| - k^2) beyond; slope 1,
      // k / |f|. Where every lane is within k (most blocks), f = z and s = 1 w = w without the
      // root and the division.
      const Lanes z = d * w, a = Abs(z);
      const auto inside = a <= k;
      Lanes f = z, s = w;
      if (Any(~inside)) {
        const Lanes beyond = Sqrt(inside ? one : 2 * k * a - k * k);
        f = inside ? z : z >= 0 ? beyond : -beyond;
        s = (inside ? one : k / beyond) * w;
      }
      cost += f * f;
      Lanes* t = terms[blocks];
      t[0] = f;
      t[1] = s * (my * nz - mz * ny);
      t[2] = s * (mz * nx - mx * nz);
      t[3] = s * (mx * ny - my * nx);
      t[4] = s * nx;
      t[5] = s * ny;
      t[6] = s * nz;
    }
    lanes::AccumulateChunk<6, lanes::Upper::kByColumn>(terms, blocks, S, v);
  }
  for (int j = 0; j < 21; ++j) out->S[j] = Sum(S[j]);
  for (int j = 0; j < 6; ++j) out->v[j] = Sum(v[j]);
  out->cost = Sum(cost);
}

template <BlockSurface kSurface>
[[gnu::always_inline]] inline void Gate(const GatePassInput& in) {
  Blocks& b = *in.blocks;
  const Lanes one = Splat(1), zero = Splat(0), tiny = Splat(1e-9), least = Splat(0.1);
  for (size_t i = in.begin; i < in.end; i += kLanes) {
    Lanes px, py, pz, ex, ey, ez;
    Load3(b.px, b.py, b.pz, i, px, py, pz);
    Load3(b.ex, b.ey, b.ez, i, ex, ey, ez);
    Lanes gx, gy, gz, d, ngx, ngy, ngz, nx, ny, nz;
    ToGeometry(in.at, px, py, pz, gx, gy, gz);
    Surface<kSurface>(in.at, &b, i, gx, gy, gz, d, ngx, ngy, ngz);
    ToBase(in.at, ngx, ngy, ngz, nx, ny, nz);
    // The noise along the normal (NormalSigma): the axial part projected on it, the lateral
    // part across.
    const Lanes rx = px - ex, ry = py - ey, rz = pz - ez;
    const Lanes range = Sqrt(rx * rx + ry * ry + rz * rz);
    const Lanes cos_raw = Abs(nx * rx + ny * ry + nz * rz) / (range > 1e-9 ? range : tiny);
    const Lanes c = cos_raw < 1 ? cos_raw : one;
    const Lanes poly = in.axial_mm[0] + range * (in.axial_mm[1] + range * in.axial_mm[2]);
    const Lanes axial = 1e-3 * (poly > 0.1 ? poly : least);
    const Lanes lateral = in.lateral_rad * range;
    const Lanes sigma = Sqrt(axial * axial * c * c + lateral * lateral * (1 - c * c));
    const Lanes inv = one / sigma;
    std::memcpy(&b.d[i], &d, sizeof d);
    std::memcpy(&b.sigma[i], &sigma, sizeof sigma);
    std::memcpy(&b.inv_sigma[i], &inv, sizeof inv);
    // -axis . (p x n) - n . moment, for the joints that move the visual.
    const Lanes mx = py * nz - pz * ny, my = pz * nx - px * nz, mz = px * ny - py * nx;
    for (int j = 0; j < 6; ++j) {
      const double* a = in.axis[j];
      const double* o = in.moment[j];
      const Lanes row =
          in.moved_by[j]
              ? (-(a[0] * mx + a[1] * my + a[2] * mz) - (nx * o[0] + ny * o[1] + nz * o[2]))
              : zero;
      std::memcpy(&b.J[j][i], &row, sizeof row);
    }
  }
}

// robots::DistanceField::Sample, lane by lane: the same operations in the same order (the
// layout is robots::DistanceField::Layout's). Only the lanes of `wanted` read the field; the
// others' values are 0.
using Mask = long __attribute__((vector_size(32)));  // a comparison's lanes: all ones or 0
[[gnu::always_inline]] inline void FieldSample(const BlockField& f, const Lanes g[3],
                                               const Mask& wanted, Lanes& d, Lanes n[3]) {
  constexpr int kB = robots::DistanceField::kBrick, kN = robots::DistanceField::kBrickNodes;
  constexpr int dy = kN, dz = kN * kN;
  Lanes u[3], c[3], fr[3];
  for (int a = 0; a < 3; ++a) {
    u[a] = (g[a] - f.origin[a]) * f.inv_h;
    const Lanes hi = Splat(static_cast<double>(f.size[a] - 1));
    c[a] = u[a] < 0 ? Splat(0) : hi < u[a] ? hi : u[a];  // std::clamp(u, 0, hi)
  }
  Lanes v000{}, v100{}, v010{}, v110{}, v001{}, v101{}, v011{}, v111{};
  for (size_t k = 0; k < kLanes; ++k) {
    int b[3], l[3];
    for (int a = 0; a < 3; ++a) {
      const int cell = std::min(static_cast<int>(c[a][k]), std::max(0, f.size[a] - 2));
      fr[a][k] = c[a][k] - cell;
      b[a] = std::min(cell / kB, f.bricks[a] - 1);
      l[a] = cell - b[a] * kB;
    }
    if (!wanted[k]) continue;
    const std::int16_t* v =
        f.values +
        ((static_cast<size_t>(b[2]) * f.bricks[1] + b[1]) * f.bricks[0] + b[0]) *
            robots::DistanceField::kBrickValues +
        (l[2] * kN + l[1]) * kN + l[0];
    v000[k] = v[0], v100[k] = v[1], v010[k] = v[dy], v110[k] = v[dy + 1];
    v001[k] = v[dz], v101[k] = v[dz + 1], v011[k] = v[dz + dy], v111[k] = v[dz + dy + 1];
  }
  const Lanes fx = fr[0], fy = fr[1], fz = fr[2];
  const Lanes x00 = v000 + fx * (v100 - v000), x10 = v010 + fx * (v110 - v010);
  const Lanes x01 = v001 + fx * (v101 - v001), x11 = v011 + fx * (v111 - v011);
  const Lanes y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
  d = robots::DistanceField::kUnit_m * (y0 + fz * (y1 - y0));
  Lanes gr[3] = {(1 - fz) * ((1 - fy) * (v100 - v000) + fy * (v110 - v010)) +
                     fz * ((1 - fy) * (v101 - v001) + fy * (v111 - v011)),
                 (1 - fz) * (x10 - x00) + fz * (x11 - x01), y1 - y0};
  Lanes outside[3];
  for (int a = 0; a < 3; ++a) outside[a] = (u[a] - c[a]) * f.h;
  const Lanes beyond =
      Sqrt(outside[0] * outside[0] + outside[1] * outside[1] + outside[2] * outside[2]);
  const auto off = beyond > 0;  // off the grid: the distance to it added, and its direction
  d = off ? d + beyond : d;
  for (int a = 0; a < 3; ++a) gr[a] = off ? outside[a] : gr[a];
  const Lanes norm = Sqrt(gr[0] * gr[0] + gr[1] * gr[1] + gr[2] * gr[2]);
  const auto some = norm > 0;
  const Lanes safe = some ? norm : Splat(1);
  n[0] = some ? gr[0] / safe : Splat(1);
  n[1] = some ? gr[1] / safe : Splat(0);
  n[2] = some ? gr[2] / safe : Splat(0);
}

template <BlockSurface kSurface>
[[gnu::always_inline]] inline void Nearest(const BlockSurfaceInput& at, const double* px,
                                           const double* py, const double* pz, size_t begin,
                                           size_t end, int id, double* best, int* visual,
                                           PairSample* sample) {
  for (size_t i = begin; i < end; i += kLanes) {
    Lanes x, y, z, b;
    std::memcpy(&x, px + i, sizeof x);
    std::memcpy(&y, py + i, sizeof y);
    std::memcpy(&z, pz + i, sizeof z);
    std::memcpy(&b, best + i, sizeof b);
    Lanes g[3], d, n[3];
    ToGeometry(at, x, y, z, g[0], g[1], g[2]);
    Mask nearer;
    if constexpr (kSurface == BlockSurface::kLinearised) {
      // FitVisual::BoxDistanceSq, then the field where the box is nearer than the best.
      Lanes o[3];
      for (int a = 0; a < 3; ++a) {
        const Lanes q = Abs(g[a] - at.field.box_centre[a]) - at.field.box_half[a];
        o[a] = q > 0 ? q : Splat(0);
      }
      const Mask near_box = ~((o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) >= b * b);
      if (!(near_box[0] | near_box[1] | near_box[2] | near_box[3])) continue;
      FieldSample(at.field, g, near_box, d, n);
      nearer = near_box & (Abs(d) < b);
    } else {
      Surface<kSurface, false>(at, nullptr, 0, g[0], g[1], g[2], d, n[0], n[1], n[2]);
      nearer = Abs(d) < b;
    }
    const Lanes a = Abs(d);
    const Lanes kept = nearer ? a : b;
    std::memcpy(best + i, &kept, sizeof kept);
    for (size_t k = 0; k < kLanes; ++k) {
      if (!nearer[k]) continue;
      if (visual) visual[i + k] = id;
      if (kSurface == BlockSurface::kLinearised && sample) {
        sample[i + k] = {Eigen::Vector3d(g[0][k], g[1][k], g[2][k]),
                         Eigen::Vector3d(n[0][k], n[1][k], n[2][k]), d[k]};
      }
    }
  }
}

template <bool kCorrected>
[[gnu::always_inline]] inline void Dispatch(const BlockPassInput& in, BlockSums* out) {
  switch (in.at.surface) {
    case BlockSurface::kCylinder:
      return Pass<BlockSurface::kCylinder, kCorrected>(in, out);
    case BlockSurface::kBox:
      return Pass<BlockSurface::kBox, kCorrected>(in, out);
    case BlockSurface::kSphere:
      return Pass<BlockSurface::kSphere, kCorrected>(in, out);
    case BlockSurface::kLinearised:
      return Pass<BlockSurface::kLinearised, kCorrected>(in, out);
  }
}

[[gnu::always_inline]] inline void DispatchGate(const GatePassInput& in) {
  switch (in.at.surface) {
    case BlockSurface::kCylinder:
      return Gate<BlockSurface::kCylinder>(in);
    case BlockSurface::kBox:
      return Gate<BlockSurface::kBox>(in);
    case BlockSurface::kSphere:
      return Gate<BlockSurface::kSphere>(in);
    case BlockSurface::kLinearised:
      return Gate<BlockSurface::kLinearised>(in);
  }
}

}  // namespace
}  // namespace block_kernels

CYLPOSE_AVX2_CLONES void BlockPass(const BlockPassInput& in, BlockSums* out) {
  if (in.corrected) {
    block_kernels::Dispatch<true>(in, out);
  } else {
    block_kernels::Dispatch<false>(in, out);
  }
}

CYLPOSE_AVX2_CLONES void GatePass(const GatePassInput& in) { block_kernels::DispatchGate(in); }

CYLPOSE_AVX2_CLONES void NearestPass(const BlockSurfaceInput& at, const double* px,
                                     const double* py, const double* pz, size_t begin, size_t end,
                                     int id, double* best, int* visual, PairSample* sample) {
  using block_kernels::Nearest;
  switch (at.surface) {
    case BlockSurface::kCylinder:
      return Nearest<BlockSurface::kCylinder>(at, px, py, pz, begin, end, id, best, visual, sample);
    case BlockSurface::kBox:
      return Nearest<BlockSurface::kBox>(at, px, py, pz, begin, end, id, best, visual, sample);
    case BlockSurface::kSphere:
      return Nearest<BlockSurface::kSphere>(at, px, py, pz, begin, end, id, best, visual, sample);
    case BlockSurface::kLinearised:  // a mesh: its field
      return Nearest<BlockSurface::kLinearised>(at, px, py, pz, begin, end, id, best, visual,
                                                sample);
  }
}

void BlockPassBaseline(const BlockPassInput& in, BlockSums* out) {
  if (in.corrected) {
    block_kernels::Dispatch<true>(in, out);
  } else {
    block_kernels::Dispatch<false>(in, out);
  }
}

void GatePassBaseline(const GatePassInput& in) { block_kernels::DispatchGate(in); }

void FitGeometry::GatherBlocks(const Workspace& w, int num_cameras, Blocks* b) const {
  const size_t n = w.p_B.size();
  const int keys_per_visual = num_cameras + 1;  // cameras 0..C-1, then none
  const int num_keys = num_visuals() * keys_per_visual;
  auto key_of = [&](int visual, int camera) {
    return visual * keys_per_visual + (camera >= 0 && camera < num_cameras ? camera : num_cameras);
  };
  b->key.resize(n);
  b->count.assign(num_keys, 0);
  for (size_t i = 0; i < n; ++i) {
    b->key[i] = key_of(w.visual[i], w.camera[i]);
    ++b->count[b->key[i]];
  }
  // The blocks in key order, each padded to whole lanes; next: each key's next slot.
  b->blocks.clear();
  b->next.assign(num_keys, 0);
  size_t padded = 0;
  for (int key = 0; key < num_keys; ++key) {
    const int count = b->count[key];
    if (count == 0) continue;
    Blocks::Block block;
    block.visual = key / keys_per_visual;
    const int c = key % keys_per_visual;
    block.camera = c < num_cameras ? c : -1;
    block.begin = padded;
    block.count = count;
    b->next[key] = static_cast<int>(padded);
    padded += (count + Blocks::kLanes - 1) / Blocks::kLanes * Blocks::kLanes;
    block.end = padded;
    b->blocks.push_back(block);
  }
  for (std::vector<double>* values :
       {&b->px, &b->py, &b->pz, &b->ex, &b->ey, &b->ez, &b->p0x, &b->p0y, &b->p0z, &b->n0x, &b->n0y,
        &b->n0z, &b->d0, &b->d, &b->sigma, &b->inv_sigma}) {
    values->resize(padded);
  }
  for (std::vector<double>& row : b->J) row.resize(padded);
  b->index.resize(padded);
  auto put = [&](size_t slot, size_t i) {
    b->px[slot] = w.p_B[i].x();
    b->py[slot] = w.p_B[i].y();
    b->pz[slot] = w.p_B[i].z();
    b->ex[slot] = w.eye_B[i].x();
    b->ey[slot] = w.eye_B[i].y();
    b->ez[slot] = w.eye_B[i].z();
    b->index[slot] = static_cast<int>(i);
    // The linearisation is read for a mesh's blocks alone.
    if (w.linear[i] < 0) return;
    const PairSample& linear = w.linear_samples[static_cast<size_t>(w.linear[i])];
    b->p0x[slot] = linear.p_G.x();
    b->p0y[slot] = linear.p_G.y();
    b->p0z[slot] = linear.p_G.z();
    b->n0x[slot] = linear.n_G.x();
    b->n0y[slot] = linear.n_G.y();
    b->n0z[slot] = linear.n_G.z();
    b->d0[slot] = linear.d;
  };
  b->last.assign(num_keys, -1);
  for (size_t i = 0; i < n; ++i) {
    const int key = b->key[i];
    put(static_cast<size_t>(b->next[key]++), i);
    b->last[key] = static_cast<int>(i);
  }
  for (const Blocks::Block& block : b->blocks) {  // the padding: the block's last point
    const int last = b->last[key_of(block.visual, block.camera)];
    for (size_t slot = block.begin + block.count; slot < block.end; ++slot) {
      put(slot, static_cast<size_t>(last));
    }
  }
}

void FitGeometry::GateResiduals(const Eigen::VectorXd& q, int num_cameras, Workspace* w,
                                bool gathered) const {
  Blocks& b = w->blocks;
  if (!gathered) GatherBlocks(*w, num_cameras, &b);
  const std::vector<Eigen::Isometry3d> X_BL = model_.LinkPoses(q);
  const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(X_BL);
  const Eigen::Matrix<double, 6, 6> forms = Forms(X_BL);  // the joints' lines, negated
  GatePassInput in;
  in.blocks = &b;
  for (int j = 0; j < kJoints; ++j) {
    for (int a = 0; a < 3; ++a) {
      in.axis[j][a] = -forms(j, a);
      in.moment[j][a] = -forms(j, 3 + a);
    }
  }
  for (int a = 0; a < 3; ++a) in.axial_mm[a] = options_.axial_sigma_mm[a];
  in.lateral_rad = options_.lateral_sigma_rad;
  Residuals& r = w->r;
  const size_t n = w->p_B.size();
  r.d.resize(n);
  r.sigma.resize(n);
  r.J.resize(kJoints * n);
  for (const Blocks::Block& block : b.blocks) {
    in.begin = block.begin;
    in.end = block.end;
    in.at = SurfaceAt(block.visual, X_GB[block.visual]);
    for (int j = 0; j < kJoints; ++j) in.moved_by[j] = visuals_[block.visual].moved_by[j];
    GatePass(in);
    // Into the pairing's order; the padding weighs nothing.
    for (size_t slot = block.begin; slot < block.begin + block.count; ++slot) {
      const size_t i = static_cast<size_t>(b.index[slot]);
      r.d[i] = b.d[slot];
      r.sigma[i] = b.sigma[slot];
      for (int j = 0; j < kJoints; ++j) r.J[kJoints * i + j] = b.J[j][slot];
    }
    for (size_t slot = block.begin + block.count; slot < block.end; ++slot) b.inv_sigma[slot] = 0;
  }
}

BlockSurfaceInput SurfaceInput(const robots::SurfaceShape& shape, const Eigen::Isometry3d& X_GB) {
  BlockSurfaceInput at;
  switch (shape.type) {
    case robots::ShapeType::kCylinder:
      at.surface = BlockSurface::kCylinder;
      break;
    case robots::ShapeType::kBox:
      at.surface = BlockSurface::kBox;
      break;
    case robots::ShapeType::kSphere:
      at.surface = BlockSurface::kSphere;
      break;
    case robots::ShapeType::kMesh:
      at.surface = BlockSurface::kLinearised;
      break;
  }
  for (int a = 0; a < 3; ++a) {
    for (int c = 0; c < 3; ++c) at.Rg[3 * a + c] = X_GB.linear()(a, c);
    at.tg[a] = X_GB.translation()[a];
    at.half[a] = shape.half[a];
  }
  at.radius = shape.radius_m;
  if (shape.type == robots::ShapeType::kMesh && shape.field) {
    const robots::DistanceField::Layout l = shape.field->layout();
    for (int a = 0; a < 3; ++a) {
      at.field.origin[a] = l.origin[a];
      at.field.size[a] = l.size[a];
      at.field.bricks[a] = l.bricks[a];
    }
    at.field.h = l.h;
    at.field.inv_h = l.inv_h;
    at.field.values = l.values;
  }
  return at;
}

BlockSurfaceInput FitGeometry::SurfaceAt(int visual, const Eigen::Isometry3d& X_GB) const {
  BlockSurfaceInput at = SurfaceInput(visuals_[visual].shape, X_GB);
  for (int a = 0; a < 3; ++a) {
    at.field.box_centre[a] = visuals_[visual].box_centre[a];
    at.field.box_half[a] = visuals_[visual].box_half[a];
  }
  return at;
}

}  // namespace cylpose::estimator::model_fit
