#include "simulator/sensor.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/error.h"
#include "core/units.h"
#include "simulator/random.h"

namespace cylpose::simulator {
namespace {

// The rays a thread queues for Embree, reused across rows and calls.
thread_local std::vector<int> scratch_cast;
thread_local std::vector<Eigen::Vector3f> scratch_cast_dirs;
thread_local std::vector<RayHit> scratch_cast_hits;

// Draw indices within one pixel's stream; each is one uniform (and one normal made from it).
enum Draw : std::uint64_t {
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

// Scratch buffers reused across calls on the same thread: allocating (and page-faulting) a few
// megabytes per view cost more than the ray casting.
struct Scratch {
  CameraIntrinsics table_intrinsics;
  std::vector<Eigen::Vector2f> xy_centre;  // undistorted normalized pixel centres
  Eigen::AlignedBox2f xy_extent;           // theirs, widened by a margin for jittered rays
  std::vector<Eigen::Vector3f> dir_B;      // camera rays (x/z, y/z, 1) rotated into B
  std::vector<RayHit> hits;
  std::vector<float> cos_theta;            // of each hit, after the final cast
  std::vector<Eigen::Vector2f> lateral_n;  // each pixel's two lateral normal draws
  std::vector<float> depth_m, before;
  std::vector<Eigen::Vector3f> alone_dirs;
};

constexpr double kMaxTheta = kPi / 2 - 1e-3;  // keeps theta / (pi/2 - theta) finite
constexpr float kLateralSigma0 = 0.8f;        // sigma_L at normal incidence, px

// acos on [0, 1] to 2e-8 rad (Abramowitz and Stegun 4.4.46): a polynomial and a square root,
// several times cheaper than the library's.
inline float AcosUnit(float x) {
  const float p =
      ((((((-0.0012624911f * x + 0.0066700901f) * x - 0.0170881256f) * x + 0.0308918810f) * x -
         0.0501743046f) *
            x +
        0.0889789874f) *
           x -
       0.2145988016f) *
          x +
      1.5707963050f;
  return std::sqrt(std::max(0.0f, 1.0f - x)) * p;
}

// LateralSigmaPx in float, for theta from AcosUnit (at most pi / 2).
inline float LateralSigmaPxF(float theta) {
  theta = std::min(theta, static_cast<float>(kMaxTheta));
  return kLateralSigma0 + 0.035f * theta / (static_cast<float>(kPi / 2) - theta);
}

void RequireFiniteRange(double value, double lo, double hi, const std::string& source,
                        const char* field) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    throw InputError(source, field,
                     "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

// Which rays of a view may meet an object other than the floor: a grid over normalized camera
// coordinates (x/z, y/z), a cell marked when the projection of some object's bounding box
// overlaps it. A ray in an unmarked cell meets the floor or nothing, which FloorPlane answers
// without Embree; in the paper rig that is over 90 % of a view. Conservative: a box
// reaching behind the camera marks everything, and a ray outside the grid is always cast.
class FrustumGrid {
 public:
  FrustumGrid(const std::vector<Eigen::Vector3d>& corners_B, const Eigen::Isometry3d& X_BC,
              const Eigen::AlignedBox2f& extent) {
    lo_ = extent.min();
    const Eigen::Vector2f size = extent.sizes();
    inv_cell_ = Eigen::Vector2f(kCells / size.x(), kCells / size.y());
    marked_.assign(kCells * kCells, 0);
    const Eigen::Isometry3d X_CB = X_BC.inverse();
    for (size_t box = 0; box + 8 <= corners_B.size(); box += 8) {
      Eigen::AlignedBox2f rect;
      for (size_t c = box; c < box + 8; ++c) {
        const Eigen::Vector3d p_C = X_CB * corners_B[c];
        if (p_C.z() < 1e-3) {
          std::fill(marked_.begin(), marked_.end(), 1);
          return;
        }
        rect.extend(Eigen::Vector2f(static_cast<float>(p_C.x() / p_C.z()),
                                    static_cast<float>(p_C.y() / p_C.z())));
      }
      const Eigen::Vector2f a = (rect.min() - lo_).cwiseProduct(inv_cell_);
      const Eigen::Vector2f b = (rect.max() - lo_).cwiseProduct(inv_cell_);
      const int x0 = std::max(0, static_cast<int>(std::floor(a.x())));
      const int y0 = std::max(0, static_cast<int>(std::floor(a.y())));
      const int x1 = std::min(kCells - 1, static_cast<int>(std::floor(b.x())));
      const int y1 = std::min(kCells - 1, static_cast<int>(std::floor(b.y())));
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) marked_[y * kCells + x] = 1;
      }
    }
  }
  bool MayHitObject(float x, float y) const {
    const float cx = (x - lo_.x()) * inv_cell_.x(), cy = (y - lo_.y()) * inv_cell_.y();
    if (!(cx >= 0 && cy >= 0 && cx < kCells && cy < kCells)) return true;
    return marked_[static_cast<int>(cy) * kCells + static_cast<int>(cx)] != 0;
  }

 private:
  static constexpr int kCells = 128;
  Eigen::Vector2f lo_, inv_cell_;
  std::vector<std::uint8_t> marked_;
};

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

}  // namespace

AxialNoise ParseAxialNoise(const std::string& name, const std::string& source,
                           const std::string& field) {
  if (name == "none") return AxialNoise::kNone;
  if (name == "kinect_v2") return AxialNoise::kKinectV2;
  if (name == "kinect_v1") return AxialNoise::kKinectV1;
  throw InputError(source, field,
                   "unknown noise model '" + name + "' (none, kinect_v2 or kinect_v1)");
}

const char* ToString(AxialNoise model) {
  switch (model) {
    case AxialNoise::kNone:
      return "none";
    case AxialNoise::kKinectV2:
      return "kinect_v2";
    case AxialNoise::kKinectV1:
      return "kinect_v1";
  }
  return "?";
}

NoiseOptions NoiseOptions::None() {
  NoiseOptions n;
  n.axial = AxialNoise::kNone;
  n.lateral = false;
  n.flying_pixels = false;
  n.dropouts = false;
  n.colour_sigma = 0;
  n.quantise = false;
  return n;
}

void NoiseOptions::Validate(const std::string& source) const {
  RequireFiniteRange(axial_scale, 0, 100, source, "axial_scale");
  RequireFiniteRange(flying_edge_m, 0, 100, source, "flying_edge_m");
  RequireFiniteRange(flying_probability, 0, 1, source, "flying_probability");
  RequireFiniteRange(amplitude_threshold, 0, 1e6, source, "amplitude_threshold");
  RequireFiniteRange(amplitude_noise, 0, 10, source, "amplitude_noise");
  RequireFiniteRange(colour_sigma, 0, 255, source, "colour_sigma");
}

void SensorModel::Validate(const std::string& source) const {
  intrinsics.Validate(source);
  if (!(std::isfinite(min_range_m) && min_range_m >= 0)) {
    throw InputError(source, "min_range_m", "must be a finite number >= 0");
  }
  if (!(std::isfinite(max_range_m) && max_range_m > min_range_m)) {
    throw InputError(source, "max_range_m", "must be finite and > min_range_m");
  }
  if (quantisation == DepthQuantisation::kDisparity) {
    RequireFiniteRange(disparity_baseline_m, 1e-3, 10, source, "disparity_baseline_m");
    RequireFiniteRange(disparity_step_px, 1e-4, 10, source, "disparity_step_px");
  }
  noise.Validate(source);
  if (!light_direction_B.allFinite() || light_direction_B.norm() < 1e-9) {
    throw InputError(source, "light_direction", "must be a finite non-zero vector");
  }
  RequireFiniteRange(ambient, 0, 1, source, "ambient");
  RequireFiniteRange(diffuse, 0, 1, source, "diffuse");
}

SensorModel KinectV2Sensor() { return SensorModel{}; }

SensorModel KinectV1Sensor() {
  SensorModel s;
  s.name = "kinect_v1";
  s.intrinsics = KinectV1Intrinsics();
  s.min_range_m = 0.5;
  s.max_range_m = 4.0;
  s.quantisation = DepthQuantisation::kDisparity;
  s.noise.axial = AxialNoise::kKinectV1;
  s.noise.flying_pixels = false;  // structured light: no time-of-flight mixing
  return s;
}

SensorModel SensorByName(const std::string& name, const std::string& source,
                         const std::string& field) {
  if (name == "kinect_v2") return KinectV2Sensor();
  if (name == "kinect_v1") return KinectV1Sensor();
  throw InputError(source, field, "unknown sensor model '" + name + "' (kinect_v2 or kinect_v1)");
}

double AxialSigmaM(AxialNoise model, double z, double theta) {
  theta = std::min(std::abs(theta), kMaxTheta);
  const double t = theta * theta / ((kPi / 2 - theta) * (kPi / 2 - theta));
  switch (model) {
    case AxialNoise::kNone:
      return 0;
    case AxialNoise::kKinectV2:  // Fankhauser et al. 2015, in mm
      return 1e-3 * (1.5 - 0.5 * z + 0.3 * z * z + 0.1 * z * std::sqrt(z) * t);
    case AxialNoise::kKinectV1:  // Nguyen, Izadi, Lovell 2012, in m
      return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4) + 0.0001 / std::sqrt(z) * t;
  }
  return 0;
}

double LateralSigmaPx(double theta) {
  theta = std::min(std::abs(theta), kMaxTheta);
  return 0.8 + 0.035 * theta / (kPi / 2 - theta);
}

RenderedView RenderView(const Scene& scene, const SensorModel& sensor,
                        const Eigen::Isometry3d& X_BC, std::uint64_t seed, int frame, int camera,
                        int threads) {
  RenderedView out;
  RenderView(scene, sensor, X_BC, seed, frame, camera, threads, &out);
  return out;
}

void RenderView(const Scene& scene, const SensorModel& sensor, const Eigen::Isometry3d& X_BC,
                std::uint64_t seed, int frame, int camera, int threads, RenderedView* out_view) {
  RenderedView& out = *out_view;
  const CameraIntrinsics& K = sensor.intrinsics;
  const NoiseOptions& noise = sensor.noise;
  const int W = K.width_px, H = K.height_px, N = W * H;
  const Eigen::Matrix3f R_BC = X_BC.linear().cast<float>();
  const Eigen::Vector3f origin_B = X_BC.translation().cast<float>();
  const std::uint64_t view_key =
      StreamKey(seed, static_cast<std::uint64_t>(frame), static_cast<std::uint64_t>(camera));
  auto rng_of = [&](int pixel) {
    return PixelRng(Mix64(view_key ^ static_cast<std::uint64_t>(pixel)));
  };
  // Normalized coordinates of every pixel centre, computed once per thread and intrinsics.
  thread_local Scratch scratch;
  if (!(scratch.table_intrinsics == K) || scratch.xy_centre.size() != static_cast<size_t>(N)) {
    scratch.xy_centre.resize(N);
    for (int v = 0; v < H; ++v) {
      for (int u = 0; u < W; ++u) scratch.xy_centre[v * W + u] = K.Undistort(u, v).cast<float>();
    }
    Eigen::AlignedBox2f extent;
    for (const Eigen::Vector2f& xy : scratch.xy_centre) extent.extend(xy);
    const Eigen::Vector2f margin = 0.1f * extent.sizes();
    scratch.xy_extent = Eigen::AlignedBox2f(extent.min() - margin, extent.max() + margin);
    scratch.table_intrinsics = K;
  }
  const std::vector<Eigen::Vector2f>& xy_centre = scratch.xy_centre;
  const bool distorted = K.HasDistortion();
  const float inv_fx = static_cast<float>(1 / K.fx_px), inv_fy = static_cast<float>(1 / K.fy_px);
  // The ray (x/z, y/z, 1) through pixel i displaced by (du, dv) pixels: not unit length, so a
  // hit's t is its z-depth. Without distortion the displacement is exact in normalized
  // coordinates; with it, the full undistortion runs.
  auto ray_C = [&](int i, float du, float dv) -> Eigen::Vector3f {
    Eigen::Vector2f xy = xy_centre[i];
    if (du != 0 || dv != 0) {
      xy = distorted ? K.Undistort(i % W + du, i / W + dv).cast<float>()
                     : Eigen::Vector2f(xy.x() + du * inv_fx, xy.y() + dv * inv_fy);
    }
    return Eigen::Vector3f(xy.x(), xy.y(), 1.0f);
  };
  // sigma_L(theta) exceeds its theta-free part by 0.05 px where cos(theta) < this.
  const float kRecastCos = static_cast<float>(std::cos(0.05 / (0.035 + 0.05) * (kPi / 2)));

  // 1. Rays (jittered by the lateral noise's theta-free part) and the cast. The incidence-
  // dependent part of the lateral sigma matters only near grazing incidence: those pixels are
  // cast again with their full sigma (same normal draws: same direction of displacement). Rays
  // the frustum grid clears meet only the floor and skip Embree.
  std::vector<Eigen::Vector3f>& dir_B = scratch.dir_B;
  std::vector<RayHit>& hits = scratch.hits;
  std::vector<float>& cos_of = scratch.cos_theta;
  dir_B.resize(N);
  hits.resize(N);
  cos_of.resize(N);
  const FrustumGrid grid(scene.ObjectBoundsCorners(), X_BC, scratch.xy_extent);
  auto cos_theta_of = [&](int i) {
    return hits[i].object < 0
               ? 1.0f
               : std::clamp(-hits[i].normal_B.dot(dir_B[i]) / dir_B[i].norm(), 0.0f, 1.0f);
  };
  std::vector<Eigen::Vector2f>& lateral_n = scratch.lateral_n;
  lateral_n.resize(N);
  const FloorPlane floor = scene.floor();
  auto cast_rows = [&](int r0, int r1) {
    std::vector<int>& cast = scratch_cast;  // pixels whose rays go to Embree
    std::vector<Eigen::Vector3f>& cast_dirs = scratch_cast_dirs;
    std::vector<RayHit>& cast_hits = scratch_cast_hits;
    // Pixel i's ray dir_B[i], whose normalized coordinates are xy, meets the floor (or nothing)
    // now if the grid clears it, else is queued for Embree.
    auto shoot = [&](int i, const Eigen::Vector2f& xy) {
      if (grid.MayHitObject(xy.x(), xy.y())) {
        cast.push_back(i);
        cast_dirs.push_back(dir_B[i]);
      } else {
        hits[i] = floor.Intersect(origin_B, dir_B[i]);
      }
    };
    auto flush = [&] {
      cast_hits.resize(cast.size());
      scene.Intersect(origin_B, cast_dirs.data(), static_cast<int>(cast.size()), cast_hits.data());
      for (size_t k = 0; k < cast.size(); ++k) hits[cast[k]] = cast_hits[k];
      cast.clear();
      cast_dirs.clear();
    };
    const int i0 = r0 * W, i1 = r1 * W;
    for (int i = i0; i < i1; ++i) {
      Eigen::Vector2f n(0, 0);
      if (noise.lateral) {
        const PixelRng rng = rng_of(i);
        n = Eigen::Vector2f(rng.Normal(kDrawLateralU), rng.Normal(kDrawLateralV));
      }
      lateral_n[i] = n;
      const Eigen::Vector3f r = ray_C(i, kLateralSigma0 * n.x(), kLateralSigma0 * n.y());
      dir_B[i] = R_BC * r;
      shoot(i, r.head<2>());
    }
    flush();
    for (int i = i0; i < i1; ++i) {
      cos_of[i] = cos_theta_of(i);
      if (!noise.lateral || hits[i].object < 0 || cos_of[i] >= kRecastCos) continue;
      const float sigma = LateralSigmaPxF(AcosUnit(cos_of[i]));
      const Eigen::Vector3f r = ray_C(i, sigma * lateral_n[i].x(), sigma * lateral_n[i].y());
      dir_B[i] = R_BC * r;
      shoot(i, r.head<2>());
    }
    flush();
    if (!noise.lateral) return;
    for (int i = i0; i < i1; ++i) {
      if (cos_of[i] < kRecastCos) cos_of[i] = cos_theta_of(i);
    }
  };
  ParallelRows(H, threads, cast_rows);

  // 2. Per pixel: range, dropout, axial noise, colour.
  // Every pixel of every buffer is written below, so reused buffers need no clearing.
  out.depth_mm.resize(N);
  out.rgb.resize(3 * N);
  out.label.resize(N);
  std::vector<float>& depth_m = scratch.depth_m;  // 0: no return
  depth_m.assign(N, 0.0f);
  const Eigen::Vector3f light_B = sensor.light_direction_B.normalized().cast<float>();
  auto shade_rows = [&](int r0, int r1) {
    for (int i = r0 * W; i < r1 * W; ++i) {
      const RayHit& hit = hits[i];
      if (hit.object < 0) {
        out.label[i] = kLabelNothing;
        out.rgb[3 * i] = out.rgb[3 * i + 1] = out.rgb[3 * i + 2] = 0;
        continue;
      }
      const Scene::Object& object = scene.object(hit.object);
      out.label[i] = object.label;
      const PixelRng rng = rng_of(i);
      const float cos_theta = cos_of[i];
      const double theta = AcosUnit(cos_theta);
      // Colour: the RGB camera sees the surface whether or not the depth camera gets a return.
      const float lambert = std::max(0.0f, -hit.normal_B.dot(light_B));
      const float shade = static_cast<float>(sensor.ambient + sensor.diffuse * lambert);
      for (int c = 0; c < 3; ++c) {
        double level = 255.0 * object.rgb[c] * shade;
        if (noise.colour_sigma > 0) level += noise.colour_sigma * rng.Normal(kDrawColourR + c);
        out.rgb[3 * i + c] = static_cast<std::uint8_t>(std::clamp(level + 0.5, 0.0, 255.0));
      }
      const double z = hit.t;  // the ray's z component is 1
      if (z < sensor.min_range_m || z > sensor.max_range_m) continue;
      if (noise.dropouts) {
        // Infrared albedo approximated by the mean of the visible albedo.
        const double albedo = object.rgb.mean();
        double amplitude = albedo * cos_theta / (z * z);
        amplitude *= 1.0 + noise.amplitude_noise * rng.Normal(kDrawAmplitude);
        if (amplitude < noise.amplitude_threshold) continue;
      }
      double z_noisy = z;
      if (noise.axial != AxialNoise::kNone) {
        z_noisy += noise.axial_scale * AxialSigmaM(noise.axial, z, theta) * rng.Normal(kDrawAxial);
      }
      depth_m[i] = static_cast<float>(std::max(z_noisy, 1e-3));
    }
  };
  ParallelRows(H, threads, shade_rows);

  // 3. Flying pixels: an edge pixel's return mixes its depth with its neighbour's across the
  // edge. Reads the depths before mixing, so the result does not depend on visiting order.
  if (noise.flying_pixels && noise.flying_probability > 0) {
    std::vector<float>& before = scratch.before;
    before = depth_m;
    ParallelRows(H, threads, [&](int r0, int r1) {
      for (int v = r0; v < r1; ++v) {
        for (int u = 0; u < W; ++u) {
          const int i = v * W + u;
          if (before[i] == 0) continue;
          float other = 0, jump = 0;
          const int neighbours[4][2] = {{u - 1, v}, {u + 1, v}, {u, v - 1}, {u, v + 1}};
          for (const auto& n : neighbours) {
            if (n[0] < 0 || n[0] >= W || n[1] < 0 || n[1] >= H) continue;
            const float d = before[n[1] * W + n[0]];
            if (d != 0 && std::abs(d - before[i]) > jump) {
              jump = std::abs(d - before[i]);
              other = d;
            }
          }
          if (jump <= noise.flying_edge_m) continue;
          const PixelRng rng = rng_of(i);
          if (rng.UniformF(kDrawFlyingChance) >= noise.flying_probability) continue;
          depth_m[i] = before[i] + rng.UniformF(kDrawFlyingMix) * (other - before[i]);
        }
      }
    });
  }

  // 4. Quantisation, the cloud (from the depth image and the pixel-centre rays, as a real
  // driver computes it), counts.
  // A cloud nobody else holds is reused: a fresh one costs thousands of page faults.
  if (!out.cloud || out.cloud.use_count() > 1 || out.cloud->width != static_cast<unsigned>(W) ||
      out.cloud->height != static_cast<unsigned>(H)) {
    out.cloud = std::make_shared<CloudXYZRGB>(W, H);
  }
  CloudXYZRGB* cloud = out.cloud.get();
  cloud->is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::array<std::atomic<int>, kNumLabels> labelled{}, visible{};
  auto cloud_rows = [&](int r0, int r1) {
    std::array<int, kNumLabels> labelled_here{}, visible_here{};
    for (int v = r0; v < r1; ++v) {
      for (int u = 0; u < W; ++u) {
        const int i = v * W + u;
        pcl::PointXYZRGB& p = (*cloud)[i];
        p.r = out.rgb[3 * i];
        p.g = out.rgb[3 * i + 1];
        p.b = out.rgb[3 * i + 2];
        double z = depth_m[i];
        if (z > 0 && noise.quantise) {
          if (sensor.quantisation == DepthQuantisation::kDisparity) {
            const double fb = K.fx_px * sensor.disparity_baseline_m;
            const double step = sensor.disparity_step_px;
            z = fb / (std::round(fb / z / step) * step);
          }
          z = std::round(z * 1000.0) / 1000.0;
        }
        ++labelled_here[out.label[i]];
        if (!(z > 0) || z > 65.535) {
          p.x = p.y = p.z = nan;
          out.depth_mm[i] = 0;
          continue;
        }
        ++visible_here[out.label[i]];
        out.depth_mm[i] = static_cast<std::uint16_t>(std::lround(z * 1000.0));
        const Eigen::Vector2f& xy = xy_centre[i];
        p.x = static_cast<float>(xy.x() * z);
        p.y = static_cast<float>(xy.y() * z);
        p.z = static_cast<float>(z);
      }
    }
    for (int l = 0; l < kNumLabels; ++l) {  // integer sums: the same in any order
      labelled[l] += labelled_here[l];
      visible[l] += visible_here[l];
    }
  };
  ParallelRows(H, threads, cloud_rows);
  for (int l = 0; l < kNumLabels; ++l) {
    out.labelled_pixels[l] = labelled[l];
    out.visible_points[l] = visible[l];
    out.alone_pixels[l] = 0;
  }

  // 5. What each paper link would cover alone: the same rays, only inside the link's projected
  // bounds, against the link alone.
  for (int link = 1; link <= 8; ++link) {
    const std::vector<Eigen::Vector3d> corners =
        scene.LabelBoundsCorners(static_cast<std::uint8_t>(link));
    if (corners.empty()) continue;
    int u0 = 0, u1 = W - 1, v0 = 0, v1 = H - 1;
    bool in_front = true;
    Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
    for (const Eigen::Vector3d& p_B : corners) {
      const Eigen::Vector3d p_C = X_BC.inverse() * p_B;
      if (p_C.z() < 1e-3) {
        in_front = false;
        break;
      }
      const Eigen::Vector2d uv = K.Project(p_C);
      lo = lo.cwiseMin(uv);
      hi = hi.cwiseMax(uv);
    }
    if (in_front) {
      // The rays are jittered by up to a few sigma_L: widen the box by 8 px.
      u0 = std::max(0, static_cast<int>(std::floor(lo.x())) - 8);
      v0 = std::max(0, static_cast<int>(std::floor(lo.y())) - 8);
      u1 = std::min(W - 1, static_cast<int>(std::ceil(hi.x())) + 8);
      v1 = std::min(H - 1, static_cast<int>(std::ceil(hi.y())) + 8);
    }
    if (u0 > u1 || v0 > v1) continue;
    // A ray that hit the link in the full scene hits it alone: only the others need casting.
    std::vector<Eigen::Vector3f>& dirs = scratch.alone_dirs;
    dirs.clear();
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        if (out.label[v * W + u] != link) dirs.push_back(dir_B[v * W + u]);
      }
    }
    std::unique_ptr<bool[]> covered(new bool[dirs.size()]);
    scene.IntersectLabelAlone(static_cast<std::uint8_t>(link), origin_B, dirs.data(),
                              static_cast<int>(dirs.size()), covered.get());
    out.alone_pixels[link] =
        out.labelled_pixels[link] +
        static_cast<int>(std::count(covered.get(), covered.get() + dirs.size(), true));
  }
}

}  // namespace cylpose::simulator
