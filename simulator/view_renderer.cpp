#include "simulator/view_renderer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/units.h"
#include "simulator/internal/frustum_grid.h"
#include "simulator/internal/link_visibility.h"
#include "simulator/internal/multipath.h"
#include "simulator/internal/pixel_kernels.h"
#include "simulator/internal/render_buffers.h"
#include "simulator/random.h"

namespace cylpose::simulator {

struct ViewWorkspace::Impl {
  internal::CentreTable centres;
  internal::FrustumGrid grid;
  std::vector<float> depth_m;  // before flying pixels; 0: no return
  // Colour registration (ColourOptions::registration): per colour-camera bin the nearest
  // depth and the pixel it came from; the colours before registration.
  std::vector<float> bin_z;
  std::vector<int> bin_pixel;
  std::vector<std::uint8_t> shaded_rgb;
  // Multipath (NoiseOptions::multipath): each pixel's hit, and the view's lit blocks.
  internal::MultipathPixels multipath;
  internal::MultipathSources multipath_sources;
  std::vector<float> multipath_bias;  // at each 2 x 2 cell's sample
  tbb::enumerable_thread_specific<internal::Chunk> chunks;
  tbb::enumerable_thread_specific<internal::RowScratch> rows;
};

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

// Blocks of a row checked for sky, in pixels.
constexpr int kSkyBlock = 64;

// What shading needs of each object, at index + 1 (0: nothing hit): its label, its albedo, and
// the infrared albedo approximated by the mean of the visible one.
struct Materials {
  std::vector<std::uint8_t> label;
  std::vector<float> red, green, blue, albedo;
};

// What every step reads of one view; fixed while it renders.
struct ViewSetup {
  const Scene& scene;
  const SensorModel& sensor;
  const Eigen::Isometry3d& X_BC;
  int W{0}, H{0};
  Eigen::Matrix3f R_BC{Eigen::Matrix3f::Identity()};
  Eigen::Vector3f origin_B{Eigen::Vector3f::Zero()};
  std::uint64_t view_key{0};
  const CentreTable* centre{nullptr};
  bool distorted{false};
  float inv_fx{0}, inv_fy{0};
  float recast_cos{0};  // sigma_L(theta) exceeds its theta-free part by 0.05 px below this
  const FrustumGrid* grid{nullptr};
  FloorPlane floor{};
  Eigen::Vector3f light_B{Eigen::Vector3f::Zero()};
  Materials materials{};
  std::vector<AloneBox> alone_boxes{};
  int blocks_per_row{0};
  std::vector<std::uint8_t> surely_sky{};  // per row and block
  // ColourOptions: this frame's gains per channel (exposure times white balance), the camera's
  // registration offset (depth pixels), the key of the paint's random field.
  std::array<float, 3> gain{1, 1, 1};
  float registration_du{0}, registration_dv{0};
  std::uint64_t paint_key{0};
};

// Where a view's pixels go.
struct ViewTarget {
  RenderedView& out;
  CloudXYZRGB& cloud;
  std::vector<float>& depth_m;
  MultipathPixels* multipath;  // nullptr unless NoiseOptions::multipath
};

// Normalized coordinates of every pixel centre, computed once per workspace and intrinsics.
const CentreTable& Centres(const CameraIntrinsics& K, CentreTable* table) {
  const int W = K.width_px, H = K.height_px, N = W * H;
  if (table->intrinsics == K && table->x.size() == static_cast<size_t>(N)) return *table;
  table->x.resize(N);
  table->y.resize(N);
  table->ray.resize(N);
  table->solid_angle.resize(N);
  const double pixel_sr = 1 / (K.fx_px * K.fy_px);
  Eigen::AlignedBox2f extent;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector2f xy = K.Undistort(u, v).cast<float>();
      table->x[v * W + u] = xy.x();
      table->y[v * W + u] = xy.y();
      const double s2 = 1 + xy.squaredNorm();
      table->ray[v * W + u] = static_cast<float>(std::sqrt(s2));
      table->solid_angle[v * W + u] = static_cast<float>(pixel_sr / (s2 * std::sqrt(s2)));
      extent.extend(xy);
    }
  }
  const Eigen::Vector2f margin = 0.1f * extent.sizes();
  table->extent = Eigen::AlignedBox2f(extent.min() - margin, extent.max() + margin);
  table->intrinsics = K;
  return *table;
}

Materials MaterialsOf(const Scene& scene) {
  const int n = scene.num_objects() + 1;
  Materials m{std::vector<std::uint8_t>(n, kLabelNothing), std::vector<float>(n),
              std::vector<float>(n), std::vector<float>(n), std::vector<float>(n)};
  for (int o = 0; o < scene.num_objects(); ++o) {
    const Scene::Object& object = scene.object(o);
    m.label[o + 1] = object.label;
    m.red[o + 1] = object.rgb.x();
    m.green[o + 1] = object.rgb.y();
    m.blue[o + 1] = object.rgb.z();
    m.albedo[o + 1] = object.rgb.mean();
  }
  return m;
}

// Blocks of a row whose rays, however the lateral noise displaces them (by under 4.3 px:
// 0.8 px times the normal table's 5.3 sigma), meet nothing: no object's projected box is near
// and they point away from the floor. They skip every pass (sky, in most views' upper half).
// None with lens distortion, where the displacement is not linear in normalized coordinates.
std::vector<std::uint8_t> SkyBlocks(const ViewSetup& s) {
  std::vector<std::uint8_t> sky(s.H * s.blocks_per_row, 0);
  if (s.distorted) return sky;
  const CameraIntrinsics& K = s.sensor.intrinsics;
  const Eigen::Matrix3d& R = s.X_BC.linear();
  const float rise = s.floor.z_m - s.origin_B.z();  // as FloorHits computes it
  constexpr double kMargin = 5.0;                   // px
  for (int v = 0; v < s.H; ++v) {
    for (int b = 0; b < s.blocks_per_row; ++b) {
      const double u_lo = b * kSkyBlock - kMargin;
      const double u_hi = std::min(s.W, (b + 1) * kSkyBlock) - 1 + kMargin;
      const double x_lo = (u_lo - K.cx_px) / K.fx_px, x_hi = (u_hi - K.cx_px) / K.fx_px;
      const double y_lo = (v - kMargin - K.cy_px) / K.fy_px;
      const double y_hi = (v + kMargin - K.cy_px) / K.fy_px;
      // dz is linear in (x, y): its extremes over the block are at the corners. With the camera
      // above the floor a ray meets it only pointing down (dz < 0), and below it only pointing
      // up; a margin covers the rays' float rounding.
      bool floor_clear = s.floor.object < 0 || rise == 0;
      if (!floor_clear) {
        floor_clear = true;
        for (const double x : {x_lo, x_hi}) {
          for (const double y : {y_lo, y_hi}) {
            const double dz = R(2, 0) * x + R(2, 1) * y + R(2, 2);
            floor_clear = floor_clear && (rise < 0 ? dz > 1e-6 : dz < -1e-6);
          }
        }
      }
      sky[v * s.blocks_per_row + b] = floor_clear && s.grid->ClearOver(x_lo, y_lo, x_hi, y_hi);
    }
  }
  return sky;
}

ViewSetup PrepareView(const Scene& scene, const SensorModel& sensor, const Eigen::Isometry3d& X_BC,
                      std::uint64_t seed, int frame, int camera, ViewWorkspace::Impl* w) {
  const CameraIntrinsics& K = sensor.intrinsics;
  ViewSetup s{scene, sensor, X_BC};
  s.W = K.width_px;
  s.H = K.height_px;
  s.R_BC = X_BC.linear().cast<float>();
  s.origin_B = X_BC.translation().cast<float>();
  s.view_key =
      StreamKey(seed, static_cast<std::uint64_t>(frame), static_cast<std::uint64_t>(camera));
  s.centre = &Centres(K, &w->centres);
  s.distorted = K.HasDistortion();
  s.inv_fx = static_cast<float>(1 / K.fx_px);
  s.inv_fy = static_cast<float>(1 / K.fy_px);
  s.recast_cos = static_cast<float>(std::cos(0.05 / (0.035 + 0.05) * (kPi / 2)));
  w->grid.Reset(scene.ObjectBoundsCorners(), X_BC, s.centre->extent);
  s.grid = &w->grid;
  s.floor = scene.floor();
  s.light_B = sensor.light_direction_B.normalized().cast<float>();
  s.materials = MaterialsOf(scene);
  s.alone_boxes = AloneBoxes(scene, K, X_BC);
  s.blocks_per_row = (s.W + kSkyBlock - 1) / kSkyBlock;
  s.surely_sky = SkyBlocks(s);
  // Streams of their own, apart from the pixels' (keyed by pixel index under the view key):
  // the gains per frame and camera, the registration offset per camera alone (a device's
  // calibration), the paint per seed alone (the same robot in every view and frame).
  const ColourOptions& colour = sensor.colour;
  if (colour.exposure) {
    const CounterRng rng(StreamKey(seed, 0xC0105E7ULL, static_cast<std::uint64_t>(frame),
                                   static_cast<std::uint64_t>(camera)));
    const double exposure = std::exp(colour.exposure_sigma * rng.Normal(0));
    for (int k = 0; k < 3; ++k) {
      s.gain[k] =
          static_cast<float>(exposure * std::exp(colour.white_balance_sigma * rng.Normal(1 + k)));
    }
    // The gains scale what the colour camera sees of every surface (not the infrared albedo).
    for (size_t o = 0; o < s.materials.red.size(); ++o) {
      s.materials.red[o] *= s.gain[0];
      s.materials.green[o] *= s.gain[1];
      s.materials.blue[o] *= s.gain[2];
    }
  }
  if (colour.registration) {
    const CounterRng rng(StreamKey(seed, 0x4E617374ULL, static_cast<std::uint64_t>(camera)));
    s.registration_du = static_cast<float>(colour.registration_error_px * rng.Normal(0));
    s.registration_dv = static_cast<float>(colour.registration_error_px * rng.Normal(1));
  }
  s.paint_key = StreamKey(seed, 0x9A1E7ULL);
  return s;
}

// A smooth random field of standard deviation 1 at the nodes of a lattice of spacing 1
// (trilinear value noise, smoothstep weights, node values uniform in [-sqrt 3, sqrt 3]): the
// paint's variation at p / scale.
float PaintField(std::uint64_t key, const Eigen::Vector3f& p) {
  const Eigen::Vector3f f = p.array().floor();
  const Eigen::Vector3f w = p - f;
  const Eigen::Vector3f s = w.array().square() * (3.0f - 2.0f * w.array());
  const std::uint64_t x0 = static_cast<std::uint64_t>(static_cast<std::int64_t>(f.x()));
  const std::uint64_t y0 = static_cast<std::uint64_t>(static_cast<std::int64_t>(f.y()));
  const std::uint64_t z0 = static_cast<std::uint64_t>(static_cast<std::int64_t>(f.z()));
  float value = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const int i = corner & 1, j = (corner >> 1) & 1, k = corner >> 2;
    const std::uint64_t node =
        Mix64(key ^ ((x0 + i) * 0x9E3779B97F4A7C15ULL) ^ ((y0 + j) * 0xC2B2AE3D27D4EB4FULL) ^
              ((z0 + k) * 0x165667B19E3779F9ULL));
    const float weight =
        (i ? s.x() : 1 - s.x()) * (j ? s.y() : 1 - s.y()) * (k ? s.z() : 1 - s.z());
    value += weight * (2 * CounterRng::UniformFFromBits(node) - 1);
  }
  return 1.7320508f * value;
}

// The lab's shading of the robot's and occluders' pixels among chunk pixels [j0, j1), over
// what ShadeColours gave (ColourOptions; the frame's gains are in the materials already): the
// paint's variation, the shadow of whatever lies between a point and the light, the glossy
// highlight; the same colour noise draws. The floor keeps ShadeColours' colour.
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
  auto shaded = [&](int j) { return c.object[j] >= 0 && c.object[j] != s.floor.object; };
  // The lit points' rays to the light, with shadows.
  int num_shadow = 0;
  for (int j = j0; j < j1; ++j) {
    c.lit[j] = 1;
    if (!shaded(j)) continue;
    const Eigen::Vector3f n(c.nx[j], c.ny[j], c.nz[j]);
    c.points[j] = s.origin_B + c.t[j] * Eigen::Vector3f(c.dx[j], c.dy[j], c.dz[j]);
    if (colour.shadows && n.dot(to_light) > 0) {
      c.shadow_of[num_shadow] = j;
      c.shadow_from[num_shadow++] = c.points[j] + 1e-3f * n;  // off the surface it leaves
    }
  }
  if (num_shadow > 0) {
    s.scene.Blocked(c.shadow_from.data(), to_light, num_shadow, c.blocked.data());
    for (int k = 0; k < num_shadow; ++k) c.lit[c.shadow_of[k]] = !c.blocked[k];
  }
  const double sigma = s.sensor.noise.colour_sigma;
  const float* g[3] = {c.g_r.data(), c.g_g.data(), c.g_b.data()};
  std::uint8_t* out[3] = {c.r8.data(), c.g8.data(), c.b8.data()};
  const float* albedo[3] = {mat.red.data(), mat.green.data(), mat.blue.data()};
  for (int j = j0; j < j1; ++j) {
    if (!shaded(j)) continue;
    const int o = c.object[j] + 1;
    const Eigen::Vector3f n(c.nx[j], c.ny[j], c.nz[j]);
    const float lambert = c.lit[j] ? std::max(0.0f, n.dot(to_light)) : 0.0f;
    float paint = 1;
    if (colour.paint_variation) {
      paint = std::max(0.0f, 1 + paint_sigma * PaintField(s.paint_key, inv_scale * c.points[j]));
    }
    float highlight = 0;
    if (colour.specular && lambert > 0) {
      const Eigen::Vector3f dir = Eigen::Vector3f(c.dx[j], c.dy[j], c.dz[j]).normalized();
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

// A cloud point's rgba: opaque, 8 bits a channel.
std::uint32_t PackedRgb(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  return 0xff000000u | static_cast<std::uint32_t>(r) << 16 | static_cast<std::uint32_t>(g) << 8 | b;
}

// Pixels [i0, i1) of the view as sky: no label, black, no return. Every pixel of every buffer is
// written by this or by the passes, so reused buffers need no clearing.
void FillSky(const ViewTarget& t, int i0, int i1) {
  std::fill(t.out.label.begin() + i0, t.out.label.begin() + i1, kLabelNothing);
  std::fill(t.out.rgb.begin() + 3 * i0, t.out.rgb.begin() + 3 * i1, 0);
  std::fill(t.depth_m.begin() + i0, t.depth_m.begin() + i1, 0.0f);
  for (int i = i0; i < i1; ++i) t.cloud.points[i].rgba = 0xff000000u;
  if (t.multipath)
    std::fill(t.multipath->object.begin() + i0, t.multipath->object.begin() + i1, -1);
}

// The rays (x/z, y/z, 1) through pixels [base, base + n) displaced by sigma (nu, nv) pixels: not
// unit length, so a hit's t is its z-depth. Without distortion the displacement is exact in
// normalized coordinates; with it, the full undistortion runs. Then the floor, for the pixels of
// the pass (all when `first`, else the num_recast of c.recast); the grid sends those it does not
// clear to Embree. Last, each hit's incidence.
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
      if (s.grid->MayHitObject(c.cell[j])) {
        c.cast[num_cast++] = j;
      } else {
        c.object[j] = c.floor_object[j];
        c.t[j] = c.floor_t[j];
        c.nx[j] = c.ny[j] = 0;
        c.nz[j] = c.floor_nz[j];
      }
    }
  }
  for (int k = 0; k < num_cast; ++k) {
    const int j = c.cast[k];
    c.cast_dirs[k] = Eigen::Vector3f(c.dx[j], c.dy[j], c.dz[j]);
  }
  s.scene.Intersect(s.origin_B, c.cast_dirs.data(), num_cast, c.cast_hits.data());
  for (int k = 0; k < num_cast; ++k) {
    const int j = c.cast[k];
    const RayHit& hit = c.cast_hits[k];
    c.object[j] = hit.object;
    c.t[j] = hit.t;
    c.nx[j] = hit.normal_B.x();
    c.ny[j] = hit.normal_B.y();
    c.nz[j] = hit.normal_B.z();
  }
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
  pcl::PointXYZRGB* points = t.cloud.points.data() + base;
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
  for (int j = j0; j < j1; ++j) label[j] = mat.label[c.object[j] + 1];
  // Colour: the RGB camera sees the surface whether or not the depth camera gets a return.
  ShadeColours(m, c.object.data() + j0, c.nx.data() + j0, c.ny.data() + j0, c.nz.data() + j0,
               s.light_B, s.sensor.ambient, s.sensor.diffuse, mat.red.data(), mat.green.data(),
               mat.blue.data(), noise.colour_sigma, c.g_r.data() + j0, c.g_g.data() + j0,
               c.g_b.data() + j0, c.r8.data() + j0, c.g8.data() + j0, c.b8.data() + j0);
  if (s.sensor.colour.LabShading()) LabShade(s, c, j0, j1);
  for (int j = j0; j < j1; ++j) {
    rgb[3 * j] = c.r8[j];
    rgb[3 * j + 1] = c.g8[j];
    rgb[3 * j + 2] = c.b8[j];
    points[j].rgba = PackedRgb(c.r8[j], c.g8[j], c.b8[j]);
  }
  const double threshold =
      noise.dropouts ? noise.amplitude_threshold : -std::numeric_limits<double>::infinity();
  NoisyDepths(noise.axial, m, c.object.data() + j0, c.t.data() + j0, c.cos_theta.data() + j0,
              mat.albedo.data(), c.g_amplitude.data() + j0, c.g_axial.data() + j0,
              s.sensor.min_range_m, s.sensor.max_range_m, noise.amplitude_noise, threshold,
              noise.axial_scale, t.depth_m.data() + base + j0);
  if (t.multipath) {  // the hits in the camera frame
    MultipathPixels& mp = *t.multipath;
    const Eigen::Matrix3f R_CB = s.R_BC.transpose();
    for (int j = j0; j < j1; ++j) {
      const Eigen::Vector3f n_C = R_CB * Eigen::Vector3f(c.nx[j], c.ny[j], c.nz[j]);
      mp.object[base + j] = c.object[j];
      mp.t[base + j] = c.t[j];
      mp.nx[base + j] = n_C.x();
      mp.ny[base + j] = n_C.y();
      mp.nz[base + j] = n_C.z();
    }
  }
}

// Every pass over the chunk's pixels [s0, s1) (from row v0's first pixel `chunk_base`): draws,
// cast, recast, then shading and depth over the blocks with a hit (much of a view is sky, whose
// pixels keep the defaults); the rays' directions are kept for the link-alone pass.
// The hits of pixels [base, base + n) into the chunk's first n slots: each pixel's keys, its
// lateral draws, the cast, the grazing recast. RenderSpan and CountLinkInView cast alike.
void CastSpan(const ViewSetup& s, Chunk& c, int base, int n) {
  for (int j = 0; j < n; ++j) {
    const std::uint64_t key = Mix64(s.view_key ^ static_cast<std::uint64_t>(base + j));
    c.lo[j] = static_cast<std::uint32_t>(key);
    c.hi[j] = static_cast<std::uint32_t>(key >> 32);
  }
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
// image and the cloud's points (from the pixel-centre rays, as a real driver computes them);
// r.valid says which have a return.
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
  for (int u = 0; u < W; ++u) {
    points[u].x = r.px[u];
    points[u].y = r.py[u];
    points[u].z = r.pz[u];
  }
}

template <typename F>
void ParallelRows(int rows, int threads, F body) {
  if (threads <= 1) {
    body(0, rows);
    return;
  }
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, rows, 8),
                      [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end()); });
  });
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

// ColourOptions::registration over the finished view: every colour-camera bin (a depth-grid
// column shifted by the parallax baseline fx / z, in the same row: the cameras' axes are
// parallel, so rows are epipolar lines) keeps the nearest return that the colour camera sees
// there; each return then takes the colour of the bin the driver's model maps it to (its own,
// moved by the camera's registration offset). Returns that another surface hides from the
// colour camera, or that the offset moves across an edge, take that surface's colour; pixels
// without a return are black.
void RegisterColour(const ViewSetup& s, ViewWorkspace::Impl* w, RenderedView* out, int threads) {
  const int W = s.W, H = s.H;
  const CloudXYZRGB& cloud = *out->cloud;
  const double fb = s.sensor.intrinsics.fx_px * s.sensor.colour.baseline_m;
  const int pad = static_cast<int>(std::ceil(fb / std::max(s.sensor.min_range_m, 0.05))) + 4;
  const int bins = W + 2 * pad;
  w->bin_z.assign(static_cast<size_t>(bins) * H, std::numeric_limits<float>::infinity());
  w->bin_pixel.assign(static_cast<size_t>(bins) * H, -1);
  w->shaded_rgb = out->rgb;
  auto bin_of = [&](int u, float z, float du) {
    const double b = u + fb / z + du + pad;
    return static_cast<int>(std::clamp(std::lround(b), 0L, static_cast<long>(bins - 1)));
  };
  ParallelRows(H, threads, [&](int r0, int r1) {
    for (int v = r0; v < r1; ++v) {
      for (int u = 0; u < W; ++u) {
        const float z = cloud.points[v * W + u].z;
        if (!(z > 0)) continue;
        const size_t b = static_cast<size_t>(v) * bins + bin_of(u, z, 0);
        if (z < w->bin_z[b]) {
          w->bin_z[b] = z;
          w->bin_pixel[b] = v * W + u;
        }
      }
    }
  });
  const int dv = static_cast<int>(std::lround(s.registration_dv));
  ParallelRows(H, threads, [&](int r0, int r1) {
    for (int v = r0; v < r1; ++v) {
      const int vm = v + dv;
      for (int u = 0; u < W; ++u) {
        const int i = v * W + u;
        const float z = cloud.points[i].z;
        int from = -1;
        if (z > 0 && vm >= 0 && vm < H) {
          const int b = bin_of(u, z, s.registration_du);
          // A bin nothing maps to (the colour camera sees there what the depth camera does not):
          // its nearest neighbour in the row.
          for (int d = 0; d <= 2 && from < 0; ++d) {
            for (const int bb : {b - d, b + d}) {
              if (from < 0 && bb >= 0 && bb < bins)
                from = w->bin_pixel[static_cast<size_t>(vm) * bins + bb];
            }
          }
        }
        std::uint8_t rgb[3] = {0, 0, 0};
        if (from >= 0) {
          for (int k = 0; k < 3; ++k) rgb[k] = w->shaded_rgb[3 * from + k];
        }
        for (int k = 0; k < 3; ++k) out->rgb[3 * i + k] = rgb[k];
        out->cloud->points[i].rgba = PackedRgb(rgb[0], rgb[1], rgb[2]);
      }
    }
  });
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
    ParallelRows(s.H, threads, [&](int r0, int r1) {
      ComputeMultipathSamples(view, w.multipath_sources, scale, r0, r1, t.depth_m.data(),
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
      const std::uint8_t* label = out->label.data() + v * s.W;
      for (int u = 0; u < s.W; ++u) {
        ++labelled_here[u & 3][label[u]];
        visible_here[u & 3][label[u]] += r.valid[u];
      }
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
  if (sensor.colour.registration) RegisterColour(s, &w, out, threads);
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
