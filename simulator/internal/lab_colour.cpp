#include "simulator/internal/lab_colour.h"

#include <algorithm>
#include <cmath>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/avx2_clones.h"
#include "simulator/internal/pixel_kernels.h"
#include "simulator/random.h"

namespace cylpose::simulator::internal {

void PaintField::Terms(const Eigen::Vector3f& p, float* terms, int stride, int k) {
  const Eigen::Vector3f f = p.array().floor();
  const Eigen::Vector3f w = p - f;
  const Eigen::Vector3f s = w.array().square() * (3.0f - 2.0f * w.array());
  const std::uint64_t x0 = static_cast<std::uint64_t>(static_cast<std::int64_t>(f.x()));
  const std::uint64_t y0 = static_cast<std::uint64_t>(static_cast<std::int64_t>(f.y()));
  const std::uint64_t z0 = static_cast<std::uint64_t>(static_cast<std::int64_t>(f.z()));
  if (!valid_ || x0 != x0_ || y0 != y0_ || z0 != z0_) {
    for (int corner = 0; corner < 8; ++corner) {
      const int i = corner & 1, j = (corner >> 1) & 1, l = corner >> 2;
      const std::uint64_t node =
          Mix64(key_ ^ ((x0 + i) * 0x9E3779B97F4A7C15ULL) ^ ((y0 + j) * 0xC2B2AE3D27D4EB4FULL) ^
                ((z0 + l) * 0x165667B19E3779F9ULL));
      nodes_[corner] = 2 * CounterRng::UniformFFromBits(node) - 1;
    }
    x0_ = x0;
    y0_ = y0;
    z0_ = z0;
    valid_ = true;
  }
  for (int a = 0; a < 3; ++a) terms[a * stride + k] = s[a];
  for (int corner = 0; corner < 8; ++corner) terms[(3 + corner) * stride + k] = nodes_[corner];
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

void LabShade(const ViewSetup& s, Chunk& c, int j0, int j1) {
  const ColourOptions& colour = s.sensor.colour;
  const Materials& mat = s.materials;
  const Eigen::Vector3f to_light = -s.light_B;
  const float ambient = static_cast<float>(s.sensor.ambient);
  const float diffuse = static_cast<float>(s.sensor.diffuse);
  const float lobe = static_cast<float>(colour.specular_reflectance * (colour.shininess + 8) / 8);
  const float shininess = static_cast<float>(colour.shininess);
  // Below this n.h the highlight is under 1e-4 of its peak (a hundredth of a level): skipped.
  const float lobe_cos = std::pow(1e-4f, 1 / shininess);
  const float inv_scale = static_cast<float>(1 / colour.paint_scale_m);
  const float paint_sigma = static_cast<float>(colour.paint_sigma);
  PaintField paint_field(s.paint_key);
  const bool paint_variation = colour.paint_variation;
  // The chunk's arrays through locals: a byte stored through c.lit could alias c itself, and
  // every pixel would reload them.
  const int* object = c.object.data();
  const int floor_object = s.floor.object;
  auto shaded = [object, floor_object](int j) {
    return object[j] >= 0 && object[j] != floor_object;
  };
  std::uint8_t* lit = c.lit.data();
  std::fill(lit + j0, lit + j1, std::uint8_t{1});
  // The lit points' rays to the light, with shadows.
  Eigen::Vector3f* points = c.points.data();
  const float *t = c.t.data(), *dx = c.dx.data(), *dy = c.dy.data(), *dz = c.dz.data();
  const float *nx = c.nx.data(), *ny = c.ny.data(), *nz = c.nz.data();
  const bool shadows = colour.shadows;
  int num_shadow = 0, num_shaded = 0;
  float* paint_terms = c.paint_terms.data();
  const int stride = static_cast<int>(c.paint.size());
  for (int j = j0; j < j1; ++j) {
    if (!shaded(j)) continue;
    const Eigen::Vector3f n(nx[j], ny[j], nz[j]);
    points[j] = s.origin_B + t[j] * Eigen::Vector3f(dx[j], dy[j], dz[j]);
    if (paint_variation) paint_field.Terms(inv_scale * points[j], paint_terms, stride, num_shaded);
    ++num_shaded;
    if (shadows && n.dot(to_light) > 0) {
      c.shadow_of[num_shadow] = j;
      c.shadow_from[num_shadow++] = points[j] + 1e-3f * n;  // off the surface it leaves
    }
  }
  if (num_shadow > 0) {
    s.scene.Blocked(c.shadow_from.data(), to_light, num_shadow, c.blocked.data());
    for (int k = 0; k < num_shadow; ++k) lit[c.shadow_of[k]] = !c.blocked[k];
  }
  float* paint_value = c.paint.data();
  if (paint_variation) BlendPaint(num_shaded, paint_terms, stride, paint_value);
  const double sigma = s.sensor.noise.colour_sigma;
  const float* g[3] = {c.g_r.data(), c.g_g.data(), c.g_b.data()};
  std::uint8_t* out[3] = {c.r8.data(), c.g8.data(), c.b8.data()};
  const float* albedo[3] = {mat.red.data(), mat.green.data(), mat.blue.data()};
  for (int j = j0, k = 0; j < j1; ++j) {
    if (!shaded(j)) continue;
    const int o = object[j] + 1;
    const Eigen::Vector3f n(nx[j], ny[j], nz[j]);
    const float lambert = lit[j] ? std::max(0.0f, n.dot(to_light)) : 0.0f;
    float paint = 1;
    if (paint_variation) paint = std::max(0.0f, 1 + paint_sigma * paint_value[k++]);
    float highlight = 0;
    if (colour.specular && lambert > 0) {
      const Eigen::Vector3f dir = Eigen::Vector3f(dx[j], dy[j], dz[j]).normalized();
      const float nh = n.dot((to_light - dir).normalized());
      if (nh > lobe_cos) highlight = diffuse * lambert * lobe * std::pow(nh, shininess);
    }
    const float shade = ambient + diffuse * lambert;
    for (int k = 0; k < 3; ++k) {
      const double level =
          255.0 * (albedo[k][o] * paint * shade + s.gain[k] * highlight) + sigma * g[k][j] + 0.5;
      out[k][j] = static_cast<std::uint8_t>(std::min(std::max(level, 0.0), 255.0));
    }
  }
}

ColourRegistration StartRegistration(const ViewSetup& s, ViewWorkspace::Impl* w,
                                     RenderedView* out) {
  const int W = s.W, H = s.H;
  const double fb = s.sensor.intrinsics.fx_px * s.sensor.colour.baseline_m;
  const int pad = static_cast<int>(std::ceil(fb / std::max(s.sensor.min_range_m, 0.05))) + 4;
  const int bins = W + 2 * pad;
  const size_t N = static_cast<size_t>(W) * H;
  w->bin_pixel.resize(static_cast<size_t>(bins) * H);  // each row reset by BinRow
  w->colour_bin.resize(N);
  std::swap(w->shaded_rgb, out->rgb);  // the shaded colours kept; TakeRow writes every byte
  out->rgb.resize(3 * N);
  w->colour_taken.assign(H, 0);
  return {W,
          H,
          bins,
          pad,
          static_cast<int>(std::lround(s.registration_dv)),
          fb,
          s.registration_du,
          out->cloud->points.data(),
          w->bin_pixel.data(),
          w->colour_bin.data(),
          w->shaded_rgb.data(),
          out->rgb.data(),
          w->colour_taken.data()};
}

// Each return's bin, u + fb / z + pad rounded, keeps the nearest return; its bin moved by the
// registration offset, (u + fb / z + du) + pad rounded, is where it takes its colour from.
void BinRow(const ColourRegistration g, int v, const float* z, int* bin) {
  int* row_pixel = g.bin_pixel + static_cast<size_t>(v) * g.bins;
  std::fill_n(row_pixel, g.bins, -1);
  RegistrationBins(g.W, z, g.fb, g.pad, g.du, g.bins - 1, bin,
                   g.colour_bin + static_cast<size_t>(v) * g.W);
  // A bin's pixel is in this row: its depth is z[its column], no bin depths kept.
  const int base = v * g.W;
  for (int u = 0; u < g.W; ++u) {
    const int b = bin[u];
    if (b < 0) continue;
    const int held = row_pixel[b];
    if (held < 0 || z[u] < z[held - base]) row_pixel[b] = base + u;
  }
}

namespace {

// Row v's colours, from the bins of row v + dv.
void TakeRow(const ColourRegistration g, int v) {
  const int vm = v + g.dv;
  const bool row_seen = vm >= 0 && vm < g.H;
  const int* row_pixel = g.bin_pixel + static_cast<size_t>(row_seen ? vm : 0) * g.bins;
  for (int u = 0; u < g.W; ++u) {
    const int i = v * g.W + u;
    const int b = g.colour_bin[i];
    int from = -1;
    if (b >= 0 && row_seen) {
      // A bin nothing maps to (the colour camera sees there what the depth camera does not):
      // its nearest neighbour in the row, b - 1 before b + 1.
      from = row_pixel[b];
      for (int d = 1; d <= 2 && from < 0; ++d) {
        if (b - d >= 0) from = row_pixel[b - d];
        if (from < 0 && b + d < g.bins) from = row_pixel[b + d];
      }
    }
    std::uint8_t rgb[3] = {0, 0, 0};
    if (from >= 0) {
      for (int k = 0; k < 3; ++k) rgb[k] = g.shaded[3 * from + k];
    }
    for (int k = 0; k < 3; ++k) g.rgb[3 * i + k] = rgb[k];
    g.points[i].rgba = PackedRgb(rgb[0], rgb[1], rgb[2]);
  }
}

}  // namespace

void TakeReadyRows(const ColourRegistration& g, int r0, int v) {
  auto take = [&](int row) {
    TakeRow(g, row);
    g.taken[row] = 1;
  };
  if (g.dv >= 0) {
    if (v - g.dv >= r0) take(v - g.dv);  // its bins' row is v, just binned
    if (v + g.dv >= g.H) take(v);        // its bins' row is outside the view: black
  } else if (v + g.dv < 0 || v + g.dv >= r0) {
    take(v);  // its bins' row is outside the view, or binned before v in this range
  }
}

void TakeRemainingRows(const ColourRegistration& g) {
  for (int row = 0; row < g.H; ++row) {
    if (!g.taken[row]) TakeRow(g, row);
  }
}

}  // namespace cylpose::simulator::internal
