#include "simulator/internal/view_setup.h"

#include <algorithm>
#include <cmath>

#include "simulator/random.h"

namespace cylpose::simulator::internal {
namespace {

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

}  // namespace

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
  w->grid.Reset(scene.ObjectBoundsCorners(), scene.ObjectBoundsBits(), X_BC, s.centre->extent);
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

}  // namespace cylpose::simulator::internal
