#include "simulator/view_renderer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <emmintrin.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/units.h"
#include "simulator/internal/lab_colour.h"
#include "simulator/internal/view_setup.h"
#include "simulator/random.h"

namespace cylpose::simulator {

ViewWorkspace::ViewWorkspace() : impl_(std::make_unique<Impl>()) {}
ViewWorkspace::~ViewWorkspace() = default;
ViewWorkspace::ViewWorkspace(ViewWorkspace&&) noexcept = default;
ViewWorkspace& ViewWorkspace::operator=(ViewWorkspace&&) noexcept = default;

namespace {

using namespace internal;  // NOLINT: this file is the renderer the internal headers serve

// Draw indices within one pixel's stream; each is one uniform (and one normal made from it).
enum Draw : std::uint32_t {
  kDrawLateralU = 0,
  kDrawLateralV = 1,
  kDrawAxial = 2,
  kDrawAmplitude = 3,
  kDrawColourR = 4,
  kDrawColourG = 5,
  kDrawColourB = 6,
  kDrawFlyingChance = 7,
  kDrawFlyingMix = 8,
};

// Pixels [i0, i1) of the view as sky: no label, black, no return. Every pixel of every buffer is
// written by this or by the passes, so reused buffers need no clearing. The cloud's points are
// all the row pass's (Quantise), their colours too unless the colour camera's registration gives
// them (TakeReadyRows).
void FillSky(const ViewTarget& t, int i0, int i1) {
  std::fill(t.out.label.begin() + i0, t.out.label.begin() + i1, kLabelNothing);
  std::fill(t.out.rgb.begin() + 3 * i0, t.out.rgb.begin() + 3 * i1, 0);
  std::fill(t.depth_m.begin() + i0, t.depth_m.begin() + i1, 0.0f);
  if (t.multipath)
    std::fill(t.multipath->object.begin() + i0, t.multipath->object.begin() + i1, -1);
}

// The cast pixels' rays (c.cast[k] for k < num_cast, holding the floor's hit or none) against
// the objects their grid cells mark: each exact shape (the robot's primitives, the occluders:
// Scene::IntersectShape) against its rays, then Embree against the meshes', each limited by
// what its ray has met so far.
void CastObjects(const ViewSetup& s, Chunk& c, int num_cast) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  // Through locals: the stores below could otherwise alias the chunk's and the grid's arrays.
  const int* cast = c.cast.data();
  const int* cell = c.cell.data();
  std::uint32_t* bits = c.cast_bits.data();
  std::uint32_t any = 0;
  for (int k = 0; k < num_cast; ++k) {
    bits[k] = s.grid->Bits(cell[cast[k]]);
    any |= bits[k];
  }
  int* ray = c.shape_ray.data();
  float *dx = c.shape_dx.data(), *dy = c.shape_dy.data(), *dz = c.shape_dz.data();
  float *t = c.shape_t.data(), *nx = c.shape_nx.data(), *ny = c.shape_ny.data();
  float* nz = c.shape_nz.data();
  std::uint8_t* hit = c.shape_hit.data();
  for (int i = 0; i < s.scene.num_shapes(); ++i) {
    const std::uint32_t bit = Scene::ShapeBit(i);
    if ((any & bit) == 0) continue;
    int m = 0;
    for (int k = 0; k < num_cast; ++k) {
      ray[m] = cast[k];  // kept when the cell is marked for this occluder
      m += (bits[k] & bit) != 0;
    }
    for (int q = 0; q < m; ++q) {
      const int j = ray[q];
      dx[q] = c.dx[j];
      dy[q] = c.dy[j];
      dz[q] = c.dz[j];
      t[q] = c.object[j] >= 0 ? c.t[j] : kInf;
    }
    s.scene.IntersectShape(i, s.origin_B, m, dx, dy, dz, t, nx, ny, nz, hit);
    const int object = s.scene.shape_object(i);
    for (int q = 0; q < m; ++q) {
      if (!hit[q]) continue;
      const int j = ray[q];
      c.object[j] = object;
      c.t[j] = t[q];
      c.nx[j] = nx[q];
      c.ny[j] = ny[q];
      c.nz[j] = nz[q];
    }
  }
  if ((any & Scene::kMeshBit) == 0) return;
  int m = 0;
  for (int k = 0; k < num_cast; ++k) {
    if ((bits[k] & Scene::kMeshBit) == 0) continue;
    const int j = cast[k];
    ray[m] = j;
    c.cast_dirs[m] = Eigen::Vector3f(c.dx[j], c.dy[j], c.dz[j]);
    c.cast_tfar[m++] = c.object[j] >= 0 ? c.t[j] : kInf;
  }
  s.scene.IntersectMeshes(s.origin_B, c.cast_dirs.data(), c.cast_tfar.data(), m,
                          c.cast_hits.data());
  for (int q = 0; q < m; ++q) {
    const RayHit& h = c.cast_hits[q];
    if (h.object < 0) continue;
    const int j = ray[q];
    c.object[j] = h.object;
    c.t[j] = h.t;
    c.nx[j] = h.normal_B.x();
    c.ny[j] = h.normal_B.y();
    c.nz[j] = h.normal_B.z();
  }
}

// The rays (x/z, y/z, 1) through pixels [base, base + n) displaced by sigma (nu, nv) pixels: not
// unit length, so a hit's t is its z-depth. Without distortion the displacement is exact in
// normalized coordinates; with it, the full undistortion runs. Then the floor, for the pixels of
// the pass (all when `first`, else the num_recast of c.recast); those the grid does not clear go
// on to CastObjects. Last, each hit's incidence.
void CastRays(const ViewSetup& s, Chunk& c, int base, int n, bool first, int num_recast) {
  const float* xc = s.centre->x.data() + base;
  const float* yc = s.centre->y.data() + base;
  int num_cast = 0;
  if (s.distorted) {
    for (int j = 0; j < n; ++j) {
      const float du = c.sigma[j] * c.nu[j], dv = c.sigma[j] * c.nv[j];
      Eigen::Vector2f xy(xc[j], yc[j]);
      if (du != 0 || dv != 0) {
        const int i = base + j;
        xy = s.sensor.intrinsics.Undistort(i % s.W + du, i / s.W + dv).cast<float>();
      }
      c.x[j] = xy.x();
      c.y[j] = xy.y();
    }
  } else {
    DisplaceRays(n, xc, yc, c.sigma.data(), c.nu.data(), c.nv.data(), s.inv_fx, s.inv_fy,
                 c.x.data(), c.y.data());
  }
  RotateRays(n, s.R_BC, c.x.data(), c.y.data(), c.dx.data(), c.dy.data(), c.dz.data());
  if (first) {
    FloorHits(n, s.floor, s.origin_B, c.dx.data(), c.dy.data(), c.dz.data(), c.object.data(),
              c.t.data(), c.nz.data());
    std::fill_n(c.nx.begin(), n, 0.0f);
    std::fill_n(c.ny.begin(), n, 0.0f);
    s.grid->Cells(n, c.x.data(), c.y.data(), c.cell.data());
    for (int j = 0; j < n; ++j) {
      c.cast[num_cast] = j;  // kept when the cell is marked
      num_cast += s.grid->MayHitObject(c.cell[j]);
    }
  } else {  // only the recast pixels take their new hits
    FloorHits(n, s.floor, s.origin_B, c.dx.data(), c.dy.data(), c.dz.data(), c.floor_object.data(),
              c.floor_t.data(), c.floor_nz.data());
    s.grid->Cells(n, c.x.data(), c.y.data(), c.cell.data());
    for (int k = 0; k < num_recast; ++k) {
      const int j = c.recast[k];
      c.object[j] = c.floor_object[j];
      c.t[j] = c.floor_t[j];
      c.nx[j] = c.ny[j] = 0;
      c.nz[j] = c.floor_nz[j];
      c.cast[num_cast] = j;  // kept when the cell is marked
      num_cast += s.grid->MayHitObject(c.cell[j]);
    }
  }
  CastObjects(s, c, num_cast);
  Incidence(n, c.object.data(), c.nx.data(), c.ny.data(), c.nz.data(), c.dx.data(), c.dy.data(),
            c.dz.data(), c.cos_theta.data());
}

// The incidence-dependent part of the lateral sigma matters only near grazing incidence: those
// hits are cast again with their full sigma (the same normal draws: the same direction of
// displacement).
void RecastGrazing(const ViewSetup& s, Chunk& c, int base, int n) {
  GrazingSigmas(n, c.object.data(), c.cos_theta.data(), s.recast_cos, kLateralSigma0,
                c.sigma.data(), c.grazing.data());
  int num_recast = 0;
  for (int j = 0; j < n; ++j) {
    c.recast[num_recast] = j;  // kept when grazing
    num_recast += c.grazing[j];
  }
  if (num_recast > 0) CastRays(s, c, base, n, false, num_recast);
}

// Colour, range, dropout and axial noise of chunk pixels [j0, j1) (from `base`), which have hits.
void ShadeAndDepth(const ViewSetup& s, const ViewTarget& t, Chunk& c, int base, int j0, int j1) {
  const NoiseOptions& noise = s.sensor.noise;
  const Materials& mat = s.materials;
  std::uint8_t* label = t.out.label.data() + base;
  std::uint8_t* rgb = t.out.rgb.data() + 3 * base;
  const int m = j1 - j0;
  auto normals = [&](std::uint32_t k, std::vector<float>& g) {
    NormalsOf(c.lo.data() + j0, c.hi.data() + j0, k, m, c.bits.data(), g.data() + j0);
  };
  if (noise.colour_sigma > 0) {
    normals(kDrawColourR, c.g_r);
    normals(kDrawColourG, c.g_g);
    normals(kDrawColourB, c.g_b);
  }
  if (noise.dropouts) normals(kDrawAmplitude, c.g_amplitude);
  if (noise.axial != AxialNoise::kNone) normals(kDrawAxial, c.g_axial);
  // Through locals: bytes stored through `label` and `rgb` could alias the chunk and the
  // materials, which every pixel would otherwise reload.
  const int* object = c.object.data();
  const std::uint8_t* label_of = mat.label.data();
  for (int j = j0; j < j1; ++j) label[j] = label_of[object[j] + 1];
  // Colour: the RGB camera sees the surface whether or not the depth camera gets a return.
  ShadeColours(m, c.object.data() + j0, c.nx.data() + j0, c.ny.data() + j0, c.nz.data() + j0,
               s.light_B, s.sensor.ambient, s.sensor.diffuse, mat.red.data(), mat.green.data(),
               mat.blue.data(), noise.colour_sigma, c.g_r.data() + j0, c.g_g.data() + j0,
               c.g_b.data() + j0, c.r8.data() + j0, c.g8.data() + j0, c.b8.data() + j0);
  if (s.sensor.colour.LabShading()) LabShade(s, c, j0, j1);
  const std::uint8_t *r8 = c.r8.data(), *g8 = c.g8.data(), *b8 = c.b8.data();
  for (int j = j0; j < j1; ++j) {
    rgb[3 * j] = r8[j];
    rgb[3 * j + 1] = g8[j];
    rgb[3 * j + 2] = b8[j];
  }
  const double threshold =
      noise.dropouts ? noise.amplitude_threshold : -std::numeric_limits<double>::infinity();
  NoisyDepths(noise.axial, m, c.object.data() + j0, c.t.data() + j0, c.cos_theta.data() + j0,
              mat.albedo.data(), c.g_amplitude.data() + j0, c.g_axial.data() + j0,
              s.sensor.min_range_m, s.sensor.max_range_m, noise.amplitude_noise, threshold,
              noise.axial_scale, t.depth_m.data() + base + j0);
  if (t.multipath) {  // the hits in the camera frame
    MultipathPixels& mp = *t.multipath;
    const int i = base + j0;
    std::copy_n(c.object.data() + j0, m, mp.object.data() + i);
    std::copy_n(c.t.data() + j0, m, mp.t.data() + i);
    RotateVectors(m, s.R_BC.transpose(), c.nx.data() + j0, c.ny.data() + j0, c.nz.data() + j0,
                  mp.nx.data() + i, mp.ny.data() + i, mp.nz.data() + i);
  }
}

// Every pass over the chunk's pixels [s0, s1) (from row v0's first pixel `chunk_base`): draws,
// cast, recast, then shading and depth over the blocks with a hit (much of a view is sky, whose
// pixels keep the defaults); the rays' directions are kept for the link-alone pass.
// The hits of pixels [base, base + n) into the chunk's first n slots: each pixel's keys, its
// lateral draws, the cast, the grazing recast. RenderSpan and CountLinkInView cast alike.
void CastSpan(const ViewSetup& s, Chunk& c, int base, int n) {
  PixelKeys(s.view_key, static_cast<std::uint64_t>(base), n, c.lo.data(), c.hi.data());
  const bool lateral = s.sensor.noise.lateral;
  if (lateral) {
    NormalsOf(c.lo.data(), c.hi.data(), kDrawLateralU, n, c.bits.data(), c.nu.data());
    NormalsOf(c.lo.data(), c.hi.data(), kDrawLateralV, n, c.bits.data(), c.nv.data());
  } else {
    std::fill_n(c.nu.begin(), n, 0.0f);
    std::fill_n(c.nv.begin(), n, 0.0f);
  }
  std::fill_n(c.sigma.begin(), n, kLateralSigma0);
  CastRays(s, c, base, n, true, 0);
  if (lateral) RecastGrazing(s, c, base, n);
}

void RenderSpan(const ViewSetup& s, const ViewTarget& t, Chunk& c, int chunk_base, int s0, int s1) {
  const int base = chunk_base + s0, n = s1 - s0;
  CastSpan(s, c, base, n);

  constexpr int kBlock = 64;
  int span = 0;  // start of the run of blocks with hits being collected
  for (int b0 = 0; b0 < n; b0 += kBlock) {
    const int b1 = std::min(n, b0 + kBlock);
    int hits = 0;
    for (int j = b0; j < b1; ++j) hits += c.object[j] >= 0;
    if (hits > 0) continue;
    if (span < b0) ShadeAndDepth(s, t, c, base, span, b0);
    FillSky(t, base + b0, base + b1);
    span = b1;
  }
  if (span < n) ShadeAndDepth(s, t, c, base, span, n);

  std::copy_n(c.dx.begin(), n, c.ax.begin() + s0);
  std::copy_n(c.dy.begin(), n, c.ay.begin() + s0);
  std::copy_n(c.dz.begin(), n, c.az.begin() + s0);
}

// This thread's chunk, sized for kChunkRows rows of the view.
Chunk& ChunkOf(const ViewSetup& s, ViewWorkspace::Impl* w) {
  Chunk& c = w->chunks.local();
  if (c.lo.size() < static_cast<size_t>(kChunkRows * s.W)) c.Resize(kChunkRows * s.W);
  return c;
}

// Rows [v0, v1), at most kChunkRows: the spans between sky blocks rendered, the sky filled, then
// the rays that may meet a paper link alone cast against it (counts into alone_hits).
void RenderChunk(const ViewSetup& s, const ViewTarget& t, Chunk& c, int v0, int v1,
                 std::array<int, 9>* alone_hits) {
  const int W = s.W, chunk_base = v0 * W, chunk_n = (v1 - v0) * W;
  int span = -1;  // start of the run of blocks that need the passes
  for (int v = v0; v < v1; ++v) {
    for (int b = 0; b < s.blocks_per_row; ++b) {
      const int j0 = (v - v0) * W + b * kSkyBlock;
      const int j1 = j0 + std::min(kSkyBlock, W - b * kSkyBlock);
      if (!s.surely_sky[v * s.blocks_per_row + b]) {
        if (span < 0) span = j0;
        continue;
      }
      if (span >= 0) RenderSpan(s, t, c, chunk_base, span, j0);
      span = -1;
      FillSky(t, chunk_base + j0, chunk_base + j1);
    }
  }
  if (span >= 0) RenderSpan(s, t, c, chunk_base, span, chunk_n);
  CountAloneHits(s.scene, s.alone_boxes, s.origin_B, W, v0, v1, t.out.label.data() + chunk_base,
                 c.ax.data(), c.ay.data(), c.az.data(), &c.alone, alone_hits);
}

// Flying pixels of row v: an edge pixel's return mixes its depth with its neighbour's across the
// edge, reading the depths before mixing (so the result does not depend on visiting order), into
// r.z. `edge`: the largest float not above flying_edge_m.
void FlyingPixels(const ViewSetup& s, const float* row, int v, float edge, RowScratch& r) {
  const int W = s.W;
  std::copy(row, row + W, r.padded.begin() + 1);
  DepthJumps(W, r.padded.data(), v > 0 ? row - W : r.zeros.data(),
             v + 1 < s.H ? row + W : r.zeros.data(), edge, r.other.data(), r.candidate.data());
  for (int u = 0; u < W; ++u) {
    if ((u & 15) == 0 && u + 16 <= W) {  // most blocks of 16 have no edge
      std::uint32_t any = 0;
      for (int k = u; k < u + 16; ++k) any |= r.candidate[k];
      if (any == 0) {
        u += 15;
        continue;
      }
    }
    if (!r.candidate[u]) continue;
    const PixelRng rng(Mix64(s.view_key ^ static_cast<std::uint64_t>(v * W + u)));
    if (rng.UniformF(kDrawFlyingChance) < s.sensor.noise.flying_probability) {
      r.z[u] = row[u] + rng.UniformF(kDrawFlyingMix) * (r.other[u] - row[u]);
    }
  }
}

// Row v's depths r.z quantised (disparity steps for Kinect v1; millimetres), into the depth
// image and the cloud's points (from the pixel-centre rays, as a real driver computes them), with
// the colour image's colours unless the registration gives them; r.valid says which have a
// return. Each point is written whole, once: its cache line is not fetched twice.
void Quantise(const ViewSetup& s, const ViewTarget& t, int v, RowScratch& r) {
  const int W = s.W;
  const SensorModel& sensor = s.sensor;
  if (sensor.noise.quantise && sensor.quantisation == DepthQuantisation::kDisparity) {
    const double fb = sensor.intrinsics.fx_px * sensor.disparity_baseline_m;
    const double step = sensor.disparity_step_px;
    for (int u = 0; u < W; ++u) {
      if (r.z[u] > 0) r.z[u] = fb / (std::round(fb / r.z[u] / step) * step);
    }
  }
  MillimetreDepths(W, r.z.data(), sensor.noise.quantise, s.centre->x.data() + v * W,
                   s.centre->y.data() + v * W, t.out.depth_mm.data() + v * W, r.px.data(),
                   r.py.data(), r.pz.data(), r.valid.data());
  pcl::PointXYZRGB* points = t.cloud.points.data() + v * W;
  const bool colour = !sensor.colour.registration;
  const std::uint8_t* rgb = t.out.rgb.data() + 3 * v * W;
  for (int u = 0; u < W; ++u) {
    points[u].x = r.px[u];
    points[u].y = r.py[u];
    points[u].z = r.pz[u];
    if (colour) points[u].rgba = PackedRgb(rgb[3 * u], rgb[3 * u + 1], rgb[3 * u + 2]);
  }
}

// Row u in [0, w)'s labels counted into four histograms by column (consecutive pixels mostly
// share a label) and, of them, those with a return (valid[u], 0 or 1). Sixteen pixels of one
// label, as sky, floor and the links' insides are, count at once.
void CountLabels(int w, const std::uint8_t* label, const std::uint8_t* valid,
                 std::array<std::array<int, kNumLabels>, 4>& labelled,
                 std::array<std::array<int, kNumLabels>, 4>& visible) {
  auto one = [&](int k) {
    ++labelled[k & 3][label[k]];
    visible[k & 3][label[k]] += valid[k];
  };
  int u = 0;
  for (; u + 16 <= w; u += 16) {
    const __m128i l = _mm_loadu_si128(reinterpret_cast<const __m128i*>(label + u));
    const __m128i same = _mm_cmpeq_epi8(l, _mm_set1_epi8(static_cast<char>(label[u])));
    if (_mm_movemask_epi8(same) == 0xffff) {
      // The sixteen 0/1 bytes summed (in the two 64-bit halves).
      const __m128i sums = _mm_sad_epu8(
          _mm_loadu_si128(reinterpret_cast<const __m128i*>(valid + u)), _mm_setzero_si128());
      labelled[0][label[u]] += 16;
      visible[0][label[u]] += _mm_cvtsi128_si32(sums) + _mm_extract_epi16(sums, 4);
      continue;
    }
    for (int k = u; k < u + 16; ++k) one(k);
  }
  for (; u < w; ++u) one(u);
}

// The view's buffers at its size; a cloud nobody else holds is reused (a fresh one costs
// thousands of page faults).
ViewTarget TargetOf(const ViewSetup& s, ViewWorkspace::Impl* w, RenderedView* out) {
  const int N = s.W * s.H;
  out->depth_mm.resize(N);
  out->rgb.resize(3 * N);
  out->label.resize(N);
  if (!out->cloud || out->cloud.use_count() > 1 ||
      out->cloud->width != static_cast<unsigned>(s.W) ||
      out->cloud->height != static_cast<unsigned>(s.H)) {
    out->cloud = std::make_shared<CloudXYZRGB>(s.W, s.H);
  }
  out->cloud->is_dense = false;
  w->depth_m.resize(N);
  MultipathPixels* multipath = nullptr;
  if (s.sensor.noise.multipath && s.sensor.noise.multipath_scale > 0) {
    w->multipath.Resize(N);
    multipath = &w->multipath;
  }
  return {*out, *out->cloud, w->depth_m, multipath};
}

}  // namespace

void RenderView(const Scene& scene, const SensorModel& sensor, const Eigen::Isometry3d& X_BC,
                std::uint64_t seed, int frame, int camera, int threads, ViewWorkspace* workspace,
                RenderedView* out) {
  ViewWorkspace::Impl& w = workspace->impl();
  const ViewSetup s = PrepareView(scene, sensor, X_BC, seed, frame, camera, &w);
  const ViewTarget t = TargetOf(s, &w, out);

  std::array<std::atomic<int>, 9> alone_cast_hits{};
  ParallelRows(s.H, threads, [&](int r0, int r1) {
    Chunk& c = ChunkOf(s, &w);
    std::array<int, 9> alone_here{};
    for (int v0 = r0; v0 < r1; v0 += kChunkRows) {
      RenderChunk(s, t, c, v0, std::min(r1, v0 + kChunkRows), &alone_here);
    }
    for (int l = 0; l < 9; ++l) alone_cast_hits[l] += alone_here[l];  // integer sums
  });

  if (t.multipath) {  // the bounce moves the returns before the edges mix them
    const MultipathView view{
        s.W,
        s.H,
        s.centre->x.data(),
        s.centre->y.data(),
        s.centre->ray.data(),
        s.centre->solid_angle.data(),
        t.multipath,
        s.materials.albedo.data(),
        s.floor.object,
        static_cast<float>(0.5 * (sensor.intrinsics.fx_px + sensor.intrinsics.fy_px))};
    w.multipath_sources.Build(view);
    const float scale = static_cast<float>(sensor.noise.multipath_scale);
    w.multipath_bias.resize(static_cast<size_t>(s.W) * s.H);
    // The receiver samples listed, then their groups of eight split over the threads as rows.
    w.multipath_receivers.Collect(view, t.depth_m.data(), w.multipath_bias.data());
    ParallelRows(w.multipath_receivers.groups(), threads, [&](int g0, int g1) {
      ComputeMultipathSamples(view, w.multipath_sources, scale, w.multipath_receivers, g0, g1,
                              w.multipath_bias.data());
    });
    ParallelRows(s.H, threads, [&](int r0, int r1) {
      AddMultipathBias(view, w.multipath_sources, scale, r0, r1, w.multipath_bias.data(),
                       t.depth_m.data());
    });
  }

  const NoiseOptions& noise = sensor.noise;
  const bool flying = noise.flying_pixels && noise.flying_probability > 0;
  // jump > flying_edge_m (a double) as a float comparison: the largest float not above it.
  float edge = static_cast<float>(noise.flying_edge_m);
  if (edge > noise.flying_edge_m)
    edge = std::nextafter(edge, -std::numeric_limits<float>::infinity());
  std::array<std::atomic<int>, kNumLabels> labelled{}, visible{};
  const bool registration = sensor.colour.registration;
  ColourRegistration colour{};
  if (registration) colour = StartRegistration(s, &w, out);
  ParallelRows(s.H, threads, [&](int r0, int r1) {
    RowScratch& r = w.rows.local();
    r.Resize(s.W);
    // Four histograms, by column: consecutive pixels mostly share a label.
    std::array<std::array<int, kNumLabels>, 4> labelled_here{}, visible_here{};
    for (int v = r0; v < r1; ++v) {
      const float* row = t.depth_m.data() + v * s.W;
      for (int u = 0; u < s.W; ++u) r.z[u] = row[u];
      if (flying) FlyingPixels(s, row, v, edge, r);
      Quantise(s, t, v, r);
      if (registration) {
        BinRow(colour, v, r.pz.data(), r.bin.data());
        TakeReadyRows(colour, r0, v);
      }
      CountLabels(s.W, out->label.data() + v * s.W, r.valid.data(), labelled_here, visible_here);
    }
    for (int l = 0; l < kNumLabels; ++l) {  // integer sums: the same in any order
      for (int k = 0; k < 4; ++k) {
        labelled[l] += labelled_here[k][l];
        visible[l] += visible_here[k][l];
      }
    }
  });
  for (int l = 0; l < kNumLabels; ++l) {
    out->labelled_pixels[l] = labelled[l];
    out->visible_points[l] = visible[l];
    out->alone_pixels[l] = 0;
  }
  for (const AloneBox& box : s.alone_boxes) {
    out->alone_pixels[box.link] = out->labelled_pixels[box.link] + alone_cast_hits[box.link];
  }
  if (registration) TakeRemainingRows(colour);
}

RenderedView RenderView(const Scene& scene, const SensorModel& sensor,
                        const Eigen::Isometry3d& X_BC, std::uint64_t seed, int frame, int camera,
                        int threads) {
  ViewWorkspace workspace;
  RenderedView out;
  RenderView(scene, sensor, X_BC, seed, frame, camera, threads, &workspace, &out);
  return out;
}

LinkCount CountLinkInView(const Scene& scene, const SensorModel& sensor,
                          const Eigen::Isometry3d& X_BC, std::uint64_t seed, int frame, int camera,
                          int link, ViewWorkspace* workspace, LinkRays* rays) {
  ViewWorkspace::Impl& w = workspace->impl();
  const ViewSetup s = PrepareView(scene, sensor, X_BC, seed, frame, camera, &w);
  if (rays != nullptr) {
    rays->origin_B = s.origin_B;
    rays->dirs_B.clear();
    rays->t.clear();
  }
  LinkCount count;
  const auto box = std::find_if(s.alone_boxes.begin(), s.alone_boxes.end(),
                                [&](const AloneBox& b) { return b.link == link; });
  if (box == s.alone_boxes.end()) return count;
  Chunk& c = ChunkOf(s, &w);  // a box row is at most a view row
  const int n = box->u1 - box->u0 + 1;
  std::vector<Eigen::Vector3f>& alone = c.alone.dirs;
  alone.clear();
  for (int v = box->v0; v <= box->v1; ++v) {
    CastSpan(s, c, v * s.W + box->u0, n);
    for (int j = 0; j < n; ++j) {
      const std::uint8_t l = s.materials.label[c.object[j] + 1];
      if (l == link) {
        ++count.labelled_pixels;
        if (rays != nullptr) {
          rays->dirs_B.emplace_back(c.dx[j], c.dy[j], c.dz[j]);
          rays->t.push_back(c.t[j]);
        }
      } else if (MayHitAlone(l, *box)) {
        alone.emplace_back(c.dx[j], c.dy[j], c.dz[j]);
      }
    }
  }
  count.alone_pixels = count.labelled_pixels;
  if (!alone.empty()) {
    bool* hit = c.alone.Hit(alone.size());
    scene.IntersectLabelAlone(static_cast<std::uint8_t>(link), s.origin_B, alone.data(),
                              static_cast<int>(alone.size()), hit);
    count.alone_pixels += static_cast<int>(std::count(hit, hit + alone.size(), true));
  }
  return count;
}

}  // namespace cylpose::simulator
