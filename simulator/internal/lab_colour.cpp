#include "simulator/internal/lab_colour.h"

#include <algorithm>
#include <cmath>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/avx2_clones.h"
#include "simulator/internal/pixel_kernels.h"

namespace cylpose::simulator::internal {

namespace {

// Each shaded pixel's Lambert factor (0 where it is in shadow) and n . h, the cosine between its
// normal and the half vector of the light and the ray (-1 where it is not lit): as Eigen's
// expressions of one pixel gave them (normalized() divides by the square root of the squared norm
// where that is positive).
CYLPOSE_AVX2_CLONES void LabTerms(int n, const float* __restrict nx, const float* __restrict ny,
                                  const float* __restrict nz, const float* __restrict dx,
                                  const float* __restrict dy, const float* __restrict dz,
                                  const std::uint8_t* __restrict lit, float lx, float ly, float lz,
                                  float* __restrict lambert, float* __restrict nh) {
  for (int k = 0; k < n; ++k) {
    const float facing = std::max(0.0f, Dot3(nx[k], ny[k], nz[k], lx, ly, lz));
    const float l = lit[k] ? facing : 0.0f;
    const float dd = Dot3(dx[k], dy[k], dz[k], dx[k], dy[k], dz[k]), dn = std::sqrt(dd);
    const float hx = lx - (dd > 0 ? dx[k] / dn : dx[k]), hy = ly - (dd > 0 ? dy[k] / dn : dy[k]),
                hz = lz - (dd > 0 ? dz[k] / dn : dz[k]);
    const float hh = Dot3(hx, hy, hz, hx, hy, hz), hn = std::sqrt(hh);
    const float cos_h = Dot3(nx[k], ny[k], nz[k], hh > 0 ? hx / hn : hx, hh > 0 ? hy / hn : hy,
                             hh > 0 ? hz / hn : hz);
    lambert[k] = l;
    nh[k] = l > 0 ? cos_h : -1.0f;
  }
}

// Each shaded pixel's colour: 255 (albedo paint shade + gain highlight) plus the colour noise,
// rounded and clamped as ShadeColours does; paint = max(0, 1 + paint_sigma field).
CYLPOSE_AVX2_CLONES void LabColours(int n, const float* __restrict lambert,
                                    const float* __restrict highlight,
                                    const float* __restrict field, float paint_sigma, float ambient,
                                    float diffuse, const float* __restrict ar,
                                    const float* __restrict ag, const float* __restrict ab,
                                    float gain_r, float gain_g, float gain_b, double sigma,
                                    const float* __restrict gr, const float* __restrict gg,
                                    const float* __restrict gb, std::uint8_t* __restrict r8,
                                    std::uint8_t* __restrict g8, std::uint8_t* __restrict b8) {
  for (int k = 0; k < n; ++k) {
    const float paint = std::max(0.0f, 1 + paint_sigma * field[k]);
    const float shade = ambient + diffuse * lambert[k];
    // std::clamp(level, 0, 255), written as max then min.
    const double r = 255.0 * (ar[k] * paint * shade + gain_r * highlight[k]) + sigma * gr[k] + 0.5;
    const double g = 255.0 * (ag[k] * paint * shade + gain_g * highlight[k]) + sigma * gg[k] + 0.5;
    const double b = 255.0 * (ab[k] * paint * shade + gain_b * highlight[k]) + sigma * gb[k] + 0.5;
    r8[k] = static_cast<std::uint8_t>(std::min(std::max(r, 0.0), 255.0));
    g8[k] = static_cast<std::uint8_t>(std::min(std::max(g, 0.0), 255.0));
    b8[k] = static_cast<std::uint8_t>(std::min(std::max(b, 0.0), 255.0));
  }
}

}  // namespace

// In passes over the chunk's shaded pixels, in order (k): their inputs gathered into planes
// with the paint's terms (scalar: the field keeps the cells it has seen); the shadow rays; the
// paint blended, then the Lambert factors and half-vector cosines, the few highlights (a power
// each) and the colours, many pixels at a time; last, the colours written back to their pixels.
CYLPOSE_AVX2_CLONES void LabShade(const ViewSetup& s, Chunk& c, int j0, int j1) {
  const ColourOptions& colour = s.sensor.colour;
  const Materials& mat = s.materials;
  const Eigen::Vector3f to_light = -s.light_B;
  const float lobe = static_cast<float>(colour.specular_reflectance * (colour.shininess + 8) / 8);
  const float shininess = static_cast<float>(colour.shininess);
  const float diffuse = static_cast<float>(s.sensor.diffuse);
  // Below this n.h the highlight is under 1e-4 of its peak (a hundredth of a level): skipped.
  const float lobe_cos = std::pow(1e-4f, 1 / shininess);
  const float inv_scale = static_cast<float>(1 / colour.paint_scale_m);
  PaintField& paint_field = c.paint_field;
  paint_field.Rekey(s.paint_key);
  const bool paint_variation = colour.paint_variation;
  // The chunk's arrays through locals: a store through one of them could alias c itself, and
  // every pixel would reload them.
  const int* object = c.object.data();
  const int floor_object = s.floor.object;
  const float *t = c.t.data(), *dx = c.dx.data(), *dy = c.dy.data(), *dz = c.dz.data();
  const float *nx = c.nx.data(), *ny = c.ny.data(), *nz = c.nz.data();
  const float *g_r = c.g_r.data(), *g_g = c.g_g.data(), *g_b = c.g_b.data();
  const float *red = mat.red.data(), *green = mat.green.data(), *blue = mat.blue.data();
  const bool shadows = colour.shadows, specular = colour.specular;
  int* shaded_pixel = c.shaded_pixel.data();
  std::uint8_t* lit = c.lit.data();
  float* paint_terms = c.paint_terms.data();
  float* lab = c.lab.data();
  auto shaded = [object, floor_object](int j) {  // the floor keeps ShadeColours' colour
    return RobotOrOccluder(object[j], floor_object);
  };
  // The shaded pixels: runs of sixteen without one pass at once (most of a chunk is sky or
  // floor), the others listed without a branch.
  int num_shaded = 0, j = j0;
  for (; j + 16 <= j1; j += 16) {
    if (!AnyObject16(object + j, floor_object)) continue;
    for (int i = 0; i < 16; ++i) {
      shaded_pixel[num_shaded] = j + i;
      num_shaded += shaded(j + i);
    }
  }
  for (; j < j1; ++j) {
    if (shaded(j)) shaded_pixel[num_shaded++] = j;
  }
  if (num_shaded == 0) return;
  // The planes (and the paint's terms) as many floats apart as there are shaded pixels, rounded
  // up to an odd number of cache lines: a multiple of 4 KB would put every plane's k-th float
  // in one set of the L1 cache, and two dozen planes evict each other.
  const int lines = (num_shaded + 15) / 16;
  const int stride = 16 * (lines | 1);
  float* plane[kLabPlanes];
  for (int p = 0; p < kLabPlanes; ++p) plane[p] = lab + p * stride;
  int num_shadow = 0;
  for (int k = 0; k < num_shaded; ++k) {
    const int j = shaded_pixel[k], o = object[j] + 1;
    const float in[kLabLambert] = {nx[j],  ny[j],    nz[j],   dx[j],  dy[j],  dz[j],
                                   red[o], green[o], blue[o], g_r[j], g_g[j], g_b[j]};
    for (int p = 0; p < kLabLambert; ++p) plane[p][k] = in[p];
    const Eigen::Vector3f n(nx[j], ny[j], nz[j]);
    const Eigen::Vector3f point = s.origin_B + t[j] * Eigen::Vector3f(dx[j], dy[j], dz[j]);
    if (paint_variation) paint_field.Terms(inv_scale * point, paint_terms, stride, k);
    lit[k] = 1;
    if (shadows && n.dot(to_light) > 0) {
      c.shadow_of[num_shadow] = k;
      c.shadow_from[num_shadow++] = point + 1e-3f * n;  // off the surface it leaves
    }
  }
  if (num_shadow > 0) {
    s.scene.Blocked(c.shadow_from.data(), to_light, num_shadow, c.blocked.data());
    for (int i = 0; i < num_shadow; ++i) lit[c.shadow_of[i]] = !c.blocked[i];
  }
  // Without the paint's variation its field is 0 and its sigma 0: a paint of exactly 1.
  float* field = c.paint.data();
  if (paint_variation) {
    BlendPaint(num_shaded, paint_terms, stride, field);
  } else {
    std::fill_n(field, num_shaded, 0.0f);
  }
  float *lambert = plane[kLabLambert], *nh = plane[kLabNh], *highlight = plane[kLabHighlight];
  LabTerms(num_shaded, plane[kLabNx], plane[kLabNy], plane[kLabNz], plane[kLabDx], plane[kLabDy],
           plane[kLabDz], lit, to_light.x(), to_light.y(), to_light.z(), lambert, nh);
  for (int k = 0; k < num_shaded; ++k) {
    highlight[k] =
        specular && nh[k] > lobe_cos ? diffuse * lambert[k] * lobe * std::pow(nh[k], shininess) : 0;
  }
  std::uint8_t* rgb = c.lab_rgb.data();
  LabColours(num_shaded, lambert, highlight, field,
             paint_variation ? static_cast<float>(colour.paint_sigma) : 0.0f,
             static_cast<float>(s.sensor.ambient), diffuse, plane[kLabAr], plane[kLabAg],
             plane[kLabAb], s.gain[0], s.gain[1], s.gain[2], s.sensor.noise.colour_sigma,
             plane[kLabGr], plane[kLabGg], plane[kLabGb], rgb, rgb + num_shaded,
             rgb + 2 * num_shaded);
  std::uint8_t *r8 = c.r8.data(), *g8 = c.g8.data(), *b8 = c.b8.data();
  for (int k = 0; k < num_shaded; ++k) {
    const int j = shaded_pixel[k];
    r8[j] = rgb[k];
    g8[j] = rgb[num_shaded + k];
    b8[j] = rgb[2 * num_shaded + k];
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
