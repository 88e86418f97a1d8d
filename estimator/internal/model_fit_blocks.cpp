#include "estimator/internal/model_fit_blocks.h"

#include <cmath>
#include <cstring>

#include "estimator/internal/model_fit_geometry.h"

namespace cylpose::estimator::model_fit {

namespace block_kernels {
namespace {

// The helpers below return four-lane vectors by value, which GCC warns would pass differently
// with AVX than without (-Wpsabi, off for this file): they are in this file alone, inlined.
using Lanes = double __attribute__((vector_size(32)));  // four points' values, one per lane
constexpr size_t kLanes = Blocks::kLanes;

// By reference, not by value: a 32-byte vector in a register is an AVX calling convention.
inline void Load(const std::vector<double>& values, size_t i, Lanes& out) {
  std::memcpy(&out, &values[i], sizeof out);
}
inline double Sum(const Lanes& x) { return (x[0] + x[1]) + (x[2] + x[3]); }
inline Lanes Splat(double x) { return Lanes{x, x, x, x}; }
inline Lanes Abs(const Lanes& x) { return x < 0 ? -x : x; }
// The file is compiled without errno for the library's sqrt (CMakeLists.txt): the same correctly
// rounded root, in one vector instruction.
inline Lanes Sqrt(const Lanes& x) {
  return Lanes{std::sqrt(x[0]), std::sqrt(x[1]), std::sqrt(x[2]), std::sqrt(x[3])};
}

// robots::SignedDistance's closed forms, lane by lane, with selects for its branches.
template <BlockPassInput::Surface kSurface>
[[gnu::always_inline]] inline void Surface(const BlockPassInput& in, const Blocks& b, size_t i,
                                           const Lanes& gx, const Lanes& gy, const Lanes& gz,
                                           Lanes& d, Lanes& nx, Lanes& ny, Lanes& nz) {
  const Lanes zero = Splat(0), one = Splat(1);
  if constexpr (kSurface == BlockPassInput::Surface::kCylinder) {
    const Lanes rho = Sqrt(gx * gx + gy * gy);
    const auto on_axis = rho <= 1e-12;
    const Lanes safe_rho = on_axis ? one : rho;
    const Lanes rad_x = on_axis ? one : gx / safe_rho, rad_y = on_axis ? zero : gy / safe_rho;
    const Lanes axial = gz >= 0 ? one : -one;
    const Lanes dr = rho - in.radius, dz = Abs(gz) - in.half[2];
    const auto rim = (dr > 0) & (dz > 0);
    const Lanes rim_d = Sqrt(dr * dr + dz * dz);
    const Lanes safe_rim = rim ? rim_d : one;
    const auto side = dr > dz;
    d = rim ? rim_d : side ? dr : dz;
    nx = rim ? (dr * rad_x) / safe_rim : side ? rad_x : zero;
    ny = rim ? (dr * rad_y) / safe_rim : side ? rad_y : zero;
    nz = rim ? (dz * axial) / safe_rim : side ? zero : axial;
  } else if constexpr (kSurface == BlockPassInput::Surface::kBox) {
    const Lanes qx = Abs(gx) - in.half[0], qy = Abs(gy) - in.half[1], qz = Abs(gz) - in.half[2];
    const Lanes sx = gx >= 0 ? one : -one, sy = gy >= 0 ? one : -one, sz = gz >= 0 ? one : -one;
    const Lanes ox = qx > 0 ? qx : zero, oy = qy > 0 ? qy : zero, oz = qz > 0 ? qz : zero;
    const Lanes outside = Sqrt(ox * ox + oy * oy + oz * oz);
    const auto out = outside > 0;
    const Lanes safe = out ? outside : one;
    // Inside: the first axis of the largest q (Eigen's maxCoeff).
    const auto ax = (qx >= qy) & (qx >= qz);
    const auto ay = ~ax & (qy >= qz);
    const auto az = ~ax & ~ay;
    d = out ? outside : ax ? qx : ay ? qy : qz;
    nx = out ? (sx * ox) / safe : ax ? sx : zero;
    ny = out ? (sy * oy) / safe : ay ? sy : zero;
    nz = out ? (sz * oz) / safe : az ? sz : zero;
  } else if constexpr (kSurface == BlockPassInput::Surface::kSphere) {
    const Lanes r = Sqrt(gx * gx + gy * gy + gz * gz);
    const auto centre = r <= 1e-12;
    const Lanes safe = centre ? one : r;
    nx = centre ? one : gx / safe;
    ny = centre ? zero : gy / safe;
    nz = centre ? zero : gz / safe;
    d = r - in.radius;
  } else {  // a mesh's distance linearised at its sample: d0 + n0 . (p - p0)
    Lanes px, py, pz, d0;
    Load(b.n0x, i, nx);
    Load(b.n0y, i, ny);
    Load(b.n0z, i, nz);
    Load(b.p0x, i, px);
    Load(b.p0y, i, py);
    Load(b.p0z, i, pz);
    Load(b.d0, i, d0);
    d = d0 + (nx * (gx - px) + ny * (gy - py) + nz * (gz - pz));
  }
}

template <BlockPassInput::Surface kSurface, bool kCorrected>
[[gnu::always_inline]] inline void Pass(const BlockPassInput& in, BlockSums* out) {
  const Blocks& b = *in.blocks;
  const double* Rc = in.Rc;
  const double* Rg = in.Rg;
  const Lanes one = Splat(1), k = Splat(in.huber);
  Lanes S[21] = {}, v[6] = {}, cost = {};
  for (size_t i = in.begin; i < in.end; i += kLanes) {
    Lanes mx, my, mz, w;
    Load(b.rx, i, mx);
    Load(b.ry, i, my);
    Load(b.rz, i, mz);
    Load(b.inv_sigma, i, w);
    if constexpr (kCorrected) {
      Lanes ex, ey, ez;
      Load(b.ex, i, ex);
      Load(b.ey, i, ey);
      Load(b.ez, i, ez);
      const Lanes rx = mx, ry = my, rz = mz;
      mx = (Rc[0] * rx + Rc[1] * ry + Rc[2] * rz) + ex + in.tc[0];
      my = (Rc[3] * rx + Rc[4] * ry + Rc[5] * rz) + ey + in.tc[1];
      mz = (Rc[6] * rx + Rc[7] * ry + Rc[8] * rz) + ez + in.tc[2];
    }
    const Lanes gx = Rg[0] * mx + Rg[1] * my + Rg[2] * mz + in.tg[0];
    const Lanes gy = Rg[3] * mx + Rg[4] * my + Rg[5] * mz + in.tg[1];
    const Lanes gz = Rg[6] * mx + Rg[7] * my + Rg[8] * mz + in.tg[2];
    Lanes d, ngx, ngy, ngz;
    Surface<kSurface>(in, b, i, gx, gy, gz, d, ngx, ngy, ngz);
    // The normal in B: Rg^T n_G.
    const Lanes nx = Rg[0] * ngx + Rg[3] * ngy + Rg[6] * ngz;
    const Lanes ny = Rg[1] * ngx + Rg[4] * ngy + Rg[7] * ngz;
    const Lanes nz = Rg[2] * ngx + Rg[5] * ngy + Rg[8] * ngz;
    // Huber (HuberResidual): f = z within k, sign(z) sqrt(2 k |z| - k^2) beyond; slope 1, k / |f|.
    const Lanes z = d * w, a = Abs(z);
    const auto inside = a <= k;
    const Lanes beyond = Sqrt(inside ? one : 2 * k * a - k * k);
    const Lanes f = inside ? z : z >= 0 ? beyond : -beyond;
    const Lanes s = (inside ? one : k / beyond) * w;
    cost += f * f;
    const Lanes u[6] = {s * (my * nz - mz * ny),
                        s * (mz * nx - mx * nz),
                        s * (mx * ny - my * nx),
                        s * nx,
                        s * ny,
                        s * nz};
    int index = 0;
    for (int col = 0; col < 6; ++col) {
      v[col] += f * u[col];
      for (int row = 0; row <= col; ++row) S[index++] += u[row] * u[col];
    }
  }
  for (int j = 0; j < 21; ++j) out->S[j] = Sum(S[j]);
  for (int j = 0; j < 6; ++j) out->v[j] = Sum(v[j]);
  out->cost = Sum(cost);
}

template <bool kCorrected>
[[gnu::always_inline]] inline void Dispatch(const BlockPassInput& in, BlockSums* out) {
  switch (in.surface) {
    case BlockPassInput::Surface::kCylinder:
      return Pass<BlockPassInput::Surface::kCylinder, kCorrected>(in, out);
    case BlockPassInput::Surface::kBox:
      return Pass<BlockPassInput::Surface::kBox, kCorrected>(in, out);
    case BlockPassInput::Surface::kSphere:
      return Pass<BlockPassInput::Surface::kSphere, kCorrected>(in, out);
    case BlockPassInput::Surface::kLinearised:
      return Pass<BlockPassInput::Surface::kLinearised, kCorrected>(in, out);
  }
}

}  // namespace
}  // namespace block_kernels

#if defined(__x86_64__) && defined(__GNUC__)
#define CYLPOSE_BLOCK_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define CYLPOSE_BLOCK_KERNEL
#endif

CYLPOSE_BLOCK_KERNEL void BlockPass(const BlockPassInput& in, BlockSums* out) {
  if (in.corrected) {
    block_kernels::Dispatch<true>(in, out);
  } else {
    block_kernels::Dispatch<false>(in, out);
  }
}

void BlockPassBaseline(const BlockPassInput& in, BlockSums* out) {
  if (in.corrected) {
    block_kernels::Dispatch<true>(in, out);
  } else {
    block_kernels::Dispatch<false>(in, out);
  }
}

void FitGeometry::GatherBlocks(const Workspace& w, const Residuals& r, int num_cameras,
                               Blocks* b) const {
  const size_t n = w.p_B.size();
  const int keys_per_visual = num_cameras + 1;  // cameras 0..C-1, then none
  const int num_keys = num_visuals() * keys_per_visual;
  auto camera_of = [&](size_t i) {
    const int c = w.camera[i];
    return c >= 0 && c < num_cameras ? c : -1;
  };
  b->key.resize(n);
  b->start.assign(num_keys + 1, 0);
  for (size_t i = 0; i < n; ++i) {
    const int c = camera_of(i);
    b->key[i] = w.visual[i] * keys_per_visual + (c >= 0 ? c : num_cameras);
    ++b->start[b->key[i] + 1];
  }
  // The blocks in key order, each padded to whole lanes.
  b->blocks.clear();
  size_t padded = 0;
  for (int key = 0; key < num_keys; ++key) {
    const int count = b->start[key + 1];
    if (count == 0) continue;
    Blocks::Block block;
    block.visual = key / keys_per_visual;
    const int c = key % keys_per_visual;
    block.camera = c < num_cameras ? c : -1;
    block.begin = padded;
    block.count = count;
    padded += (count + Blocks::kLanes - 1) / Blocks::kLanes * Blocks::kLanes;
    block.end = padded;
    b->blocks.push_back(block);
  }
  for (std::vector<double>* values :
       {&b->rx, &b->ry, &b->rz, &b->ex, &b->ey, &b->ez, &b->inv_sigma, &b->p0x, &b->p0y, &b->p0z,
        &b->n0x, &b->n0y, &b->n0z, &b->d0}) {
    values->resize(padded);
  }
  // Each key's next slot.
  std::vector<int>& next = b->order;
  next.assign(num_keys, -1);
  for (const Blocks::Block& block : b->blocks) {
    next[block.visual * keys_per_visual + (block.camera >= 0 ? block.camera : num_cameras)] =
        static_cast<int>(block.begin);
  }
  auto put = [&](size_t slot, size_t i, double inv_sigma) {
    const bool corrected = camera_of(i) >= 0;
    const Eigen::Vector3d& p = w.p_B[i];
    const Eigen::Vector3d e = corrected ? w.eye_B[i] : Eigen::Vector3d::Zero();
    const Eigen::Vector3d rel = corrected ? Eigen::Vector3d(p - e) : p;
    b->rx[slot] = rel.x();
    b->ry[slot] = rel.y();
    b->rz[slot] = rel.z();
    b->ex[slot] = e.x();
    b->ey[slot] = e.y();
    b->ez[slot] = e.z();
    b->inv_sigma[slot] = inv_sigma;
    b->p0x[slot] = w.linear_p_G[i].x();
    b->p0y[slot] = w.linear_p_G[i].y();
    b->p0z[slot] = w.linear_p_G[i].z();
    b->n0x[slot] = w.linear_n_G[i].x();
    b->n0y[slot] = w.linear_n_G[i].y();
    b->n0z[slot] = w.linear_n_G[i].z();
    b->d0[slot] = w.linear_d[i];
  };
  std::vector<int> last(num_keys, -1);
  for (size_t i = 0; i < n; ++i) {
    const int key = b->key[i];
    put(static_cast<size_t>(next[key]++), i, 1 / r.sigma[i]);
    last[key] = static_cast<int>(i);
  }
  for (const Blocks::Block& block : b->blocks) {  // the padding: the last point, weight 0
    const int key =
        block.visual * keys_per_visual + (block.camera >= 0 ? block.camera : num_cameras);
    for (size_t slot = block.begin + block.count; slot < block.end; ++slot) {
      put(slot, static_cast<size_t>(last[key]), 0.0);
    }
  }
}

BlockPassInput FitGeometry::PassInput(const Blocks& b, const Blocks::Block& block,
                                      const Eigen::Isometry3d& X_GB) const {
  BlockPassInput in;
  in.blocks = &b;
  in.begin = block.begin;
  in.end = block.end;
  const robots::SurfaceShape& shape = visuals_[block.visual].shape;
  switch (shape.type) {
    case robots::ShapeType::kCylinder:
      in.surface = BlockPassInput::Surface::kCylinder;
      break;
    case robots::ShapeType::kBox:
      in.surface = BlockPassInput::Surface::kBox;
      break;
    case robots::ShapeType::kSphere:
      in.surface = BlockPassInput::Surface::kSphere;
      break;
    case robots::ShapeType::kMesh:
      in.surface = BlockPassInput::Surface::kLinearised;
      break;
  }
  for (int a = 0; a < 3; ++a) {
    for (int c = 0; c < 3; ++c) in.Rg[3 * a + c] = X_GB.linear()(a, c);
    in.tg[a] = X_GB.translation()[a];
    in.half[a] = shape.half[a];
  }
  in.radius = shape.radius_m;
  in.huber = options_.huber_sigmas;
  return in;
}

}  // namespace cylpose::estimator::model_fit
