// Multipath interference (NoiseOptions::multipath, simulator/internal/multipath.h): returns at a
// concave corner come out too far, by the order a Lambertian bounce gives; a convex surface
// alone and the floor keep their depths; off, nothing moves.
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "robots/kinematic_model.h"
#include "robots/urdf.h"
#include "simulator/internal/multipath.h"
#include "simulator/rig.h"
#include "simulator/scene.h"
#include "simulator/view_renderer.h"
#include "tests/support/ur5_view.h"

namespace cylpose::simulator {
namespace {

// The camera's view of a scene without noise (exact depths), multipath on at `scale` (0: off).
RenderedView Render(const Scene& scene, const Eigen::Isometry3d& X_BC, double scale) {
  SensorModel s = KinectV2Sensor();
  s.noise = NoiseOptions::None();
  s.noise.multipath = scale > 0;
  s.noise.multipath_scale = scale > 0 ? scale : 1;
  return RenderView(scene, s, X_BC, 3, 0, 0);
}

// A 0.3 x 0.3 x 0.4 m box standing on the floor 3 m from the robot (which is out of view), seen
// from 1.6 m in front and 1 m above the floor: its front face and the floor before it make a
// concave corner.
struct BoxOnFloor {
  robots::KinematicModel robot{robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5"))};
  Scene scene{robot};
  static constexpr double kFloorZ = -0.7;
  Eigen::Isometry3d X_BC = LookAt({3, -1.6, 0.3}, {3, 0, -0.5});
  BoxOnFloor() {
    scene.SetPosture(Eigen::VectorXd::Zero(6));
    Occluder box;
    box.box_size_m = {0.3, 0.3, 0.4};
    box.X_BO.translation() = Eigen::Vector3d(3, 0, kFloorZ + 0.2);
    scene.SetOccluders({box});
  }
};

// Per pixel of the box's front face (y = -0.15): the height above the floor and the range bias.
struct FaceSample {
  double height_m, bias_m;
};
std::vector<FaceSample> FrontFace(const BoxOnFloor& w, const RenderedView& plain,
                                  const RenderedView& bounced) {
  std::vector<FaceSample> out;
  for (size_t i = 0; i < plain.label.size(); ++i) {
    if (plain.label[i] != kLabelOccluder || !(plain.cloud->points[i].z > 0)) continue;
    const pcl::PointXYZRGB& a = plain.cloud->points[i];
    const Eigen::Vector3d p_B = w.X_BC * Eigen::Vector3d(a.x, a.y, a.z);
    if (std::abs(p_B.y() + 0.15) > 2e-3) continue;  // the top face or a side
    const pcl::PointXYZRGB& b = bounced.cloud->points[i];
    const double range_a = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
    const double range_b = std::sqrt(b.x * b.x + b.y * b.y + b.z * b.z);
    out.push_back({p_B.z() - BoxOnFloor::kFloorZ, range_b - range_a});
  }
  return out;
}

double MeanBiasBetween(const std::vector<FaceSample>& face, double h0, double h1) {
  double sum = 0;
  int n = 0;
  for (const FaceSample& f : face) {
    if (f.height_m >= h0 && f.height_m < h1) {
      sum += f.bias_m;
      ++n;
    }
  }
  EXPECT_GT(n, 50) << "too few face pixels between " << h0 << " and " << h1 << " m";
  return n > 0 ? sum / n : NAN;
}

// MultipathSources::Build as it was written first, pixel by pixel into the block's
// accumulators: the oracle of the vectorized sums (each sum in the pixels' order, so the same
// bits).
internal::MultipathSources ReferenceSources(const internal::MultipathView& v) {
  struct Accumulator {
    float a{0}, qx{0}, qy{0}, qz{0}, wx{0}, wy{0}, wz{0}, range{0};
  };
  internal::MultipathSources s;
  const internal::MultipathPixels& px = *v.pixels;
  const float inv_f = 1.0f / v.focal_px;
  auto emit = [&](const Accumulator& c, int block) {
    if (!(c.a > 0)) return;
    s.qx.push_back(c.qx / c.a);
    s.qy.push_back(c.qy / c.a);
    s.qz.push_back(c.qz / c.a);
    s.wx.push_back(c.wx);
    s.wy.push_back(c.wy);
    s.wz.push_back(c.wz);
    const float r = c.range / c.a;
    s.range.push_back(r);
    const float half = 0.5f * block * inv_f * r;
    s.soft2.push_back(half * half);
  };
  constexpr int kBlock = internal::kMultipathBlock, kFloor = 2 * kBlock;
  for (int b0 = 0; b0 < v.H; b0 += kFloor) {
    for (int a0 = 0; a0 < v.W; a0 += kFloor) {
      Accumulator floor;
      std::array<Accumulator, 4> object{};
      for (int row = b0; row < std::min(v.H, b0 + kFloor); ++row) {
        for (int u = a0; u < std::min(v.W, a0 + kFloor); ++u) {
          const int i = row * v.W + u;
          const int o = px.object[i];
          if (o < 0) continue;
          const float a = v.albedo[o + 1] * v.solid_angle[i], at = a * px.t[i];
          Accumulator& c =
              o == v.floor_object ? floor : object[2 * (row - b0 >= kBlock) + (u - a0 >= kBlock)];
          c.a += a;
          c.qx += at * v.x[i];
          c.qy += at * v.y[i];
          c.qz += at;
          c.wx += a * px.nx[i];
          c.wy += a * px.ny[i];
          c.wz += a * px.nz[i];
          c.range += at * v.ray[i];
        }
      }
      emit(floor, kFloor);
      for (const Accumulator& c : object) emit(c, kBlock);
    }
  }
  while (s.qx.size() % internal::kMultipathLanes != 0) {
    for (auto* a : {&s.qx, &s.qy, &s.qz, &s.wx, &s.wy, &s.wz, &s.range}) a->push_back(0);
    s.soft2.push_back(1);
  }
  return s;
}

// The planes of a synthetic view of n pixels as multipath reads them.
struct SyntheticPixels {
  internal::MultipathPixels px;
  std::vector<float> x, y, ray, solid;  // normalized coordinates, |(x, y, 1)|, solid angle
  explicit SyntheticPixels(int n) : x(n), y(n), ray(n), solid(n) { px.Resize(n); }
};

// A view that is not whole blocks (the last row and column of blocks are cut), with sky, floor
// and two objects mixed pixel by pixel, some blocks all sky and one object with albedo 0 (a
// source that emits nothing is left out): every source bit-identical to the reference's.
TEST(Multipath, SourcesAreEachBlocksSumsInPixelOrder) {
  constexpr int W = 100, H = 70;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  SyntheticPixels planes(W * H);
  auto& [px, x, y, ray, solid] = planes;
  for (int i = 0; i < W * H; ++i) {
    const int u = i % W, v = i / W;
    const float r = unit(rng);
    px.object[i] = (u < 32 && v < 32) ? -1 : r < 0.2f ? -1 : r < 0.6f ? 0 : r < 0.9f ? 1 : 2;
    px.t[i] = 0.5f + 3 * unit(rng);
    px.nx[i] = unit(rng) - 0.5f;
    px.ny[i] = unit(rng) - 0.5f;
    px.nz[i] = -unit(rng);
    x[i] = (u - 50) / 365.0f;
    y[i] = (v - 35) / 365.0f;
    ray[i] = std::sqrt(1 + x[i] * x[i] + y[i] * y[i]);
    solid[i] = 7.5e-6f * unit(rng);
  }
  const std::vector<float> albedo = {0.0f, 0.55f, 0.8f, 0.0f};  // by object + 1
  const internal::MultipathView view{
      W, H, x.data(), y.data(), ray.data(), solid.data(), &px, albedo.data(), 0, 365.5f};
  internal::MultipathSources sources;
  sources.Build(view);
  const internal::MultipathSources expected = ReferenceSources(view);
  ASSERT_GT(expected.size(), 8);
  EXPECT_EQ(sources.qx, expected.qx);
  EXPECT_EQ(sources.qy, expected.qy);
  EXPECT_EQ(sources.qz, expected.qz);
  EXPECT_EQ(sources.wx, expected.wx);
  EXPECT_EQ(sources.wy, expected.wy);
  EXPECT_EQ(sources.wz, expected.wz);
  EXPECT_EQ(sources.range, expected.range);
  EXPECT_EQ(sources.soft2, expected.soft2);
}

// A receiver's bias as it was written first: the receiver against the sources eight lanes at a
// time, each lane's sums in the sources' order; the oracle of the grouped, culled sums, which
// must give these bits (a pair the bounds leave out wrongly would change them).
float ReferenceBias(const internal::MultipathView& v, const internal::MultipathSources& s,
                    float scale, int i) {
  const internal::MultipathPixels& px = *v.pixels;
  const float x = v.x[i], y = v.y[i], t = px.t[i];
  const float px_ = t * x, py = t * y, pz = t;
  const float nx = px.nx[i], ny = px.ny[i], nz = px.nz[i];
  const float r = t * v.ray[i];
  const float cos_theta = std::max(1e-3f, -(nx * px_ + ny * py + nz * pz) / r);
  float lane_w[internal::kMultipathLanes] = {}, lane_we[internal::kMultipathLanes] = {};
  for (int j = 0; j < s.size(); ++j) {
    const float dx = px_ - s.qx[j], dy = py - s.qy[j], dz = pz - s.qz[j];
    const float d2 = std::max(dx * dx + dy * dy + dz * dz, 1e-12f);
    const float emit = std::max(0.0f, s.wx[j] * dx + s.wy[j] * dy + s.wz[j] * dz);
    const float take = std::max(0.0f, -(nx * dx + ny * dy + nz * dz));
    const float w = emit * take / (d2 * (d2 + s.soft2[j]));
    lane_w[j % internal::kMultipathLanes] += w;
    lane_we[j % internal::kMultipathLanes] += w * std::max(0.0f, s.range[j] + std::sqrt(d2) - r);
  }
  float sum_w = 0, sum_we = 0;
  for (int l = 0; l < internal::kMultipathLanes; ++l) {
    sum_w += lane_w[l];
    sum_we += lane_we[l];
  }
  const float k = scale * r * r / (3.14159265f * cos_theta);
  return k * sum_we / (2 * (1 + k * sum_w));
}

// A view like a camera's over a floor (the lower rows, tilted away) with two objects before it
// whose normals face the camera within 60 degrees, sky above, some returns dropped: every
// receiver sample's bias (the groups, ordered by normal, with the sources their bounds keep)
// bit-identical to the reference's, and every other sample NaN.
TEST(Multipath, GroupedReceiversGiveEachReceiversOwnBits) {
  constexpr int W = 320, H = 240;
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  SyntheticPixels planes(W * H);
  auto& [px, x, y, ray, solid] = planes;
  std::vector<float> depth(W * H);
  for (int i = 0; i < W * H; ++i) {
    const int u = i % W, v = i / W;
    x[i] = (u - W / 2) / 240.0f;
    y[i] = (v - H / 2) / 240.0f;
    ray[i] = std::sqrt(1 + x[i] * x[i] + y[i] * y[i]);
    solid[i] = 1.7e-5f;
    const bool object = std::abs(u - 120) < 50 + 10 * unit(rng) || std::abs(u - 230) < 24;
    if (object && v > 40) {
      px.object[i] = u < 180 ? 1 : 2;
      px.t[i] = 1.8f + 0.3f * std::abs(u - 120) / 50.0f + 0.05f * unit(rng);
      const float a = 1.0f * (unit(rng) - 0.5f), b = 1.0f * (unit(rng) - 0.5f);
      const float n = std::sqrt(a * a + b * b + 1);
      px.nx[i] = a / n;
      px.ny[i] = b / n;
      px.nz[i] = -1 / n;
    } else if (v > 100) {  // the floor, 1 m below the camera, tilted: y t = 1 - 0.2 t
      px.object[i] = 0;
      px.t[i] = 1.0f / (y[i] + 0.2f);
      px.nx[i] = 0;
      px.ny[i] = -0.98058f;
      px.nz[i] = -0.19612f;
    } else {
      px.object[i] = -1;
    }
    depth[i] = px.object[i] >= 0 && unit(rng) > 0.05f ? px.t[i] : 0.0f;
  }
  const std::vector<float> albedo = {0.0f, 0.5f, 0.7f, 0.6f};  // by object + 1
  const internal::MultipathView view{
      W, H, x.data(), y.data(), ray.data(), solid.data(), &px, albedo.data(), 0, 240.0f};
  internal::MultipathSources sources;
  sources.Build(view);
  ASSERT_GT(sources.size(), 150);
  internal::MultipathReceivers receivers;
  std::vector<float> bias(W * H, 12345.0f);
  receivers.Collect(view, depth.data(), bias.data());
  internal::ComputeMultipathSamples(view, sources, 1.0f, receivers, 0, receivers.groups(),
                                    bias.data());
  int compared = 0, differ = 0, not_nan = 0, positive = 0;
  for (int v = 0; v < H; v += 2) {
    for (int u = 0; u < W; u += 2) {
      const int i = v * W + u;
      const bool receiver = px.object[i] > 0 && depth[i] > 0;
      if (!receiver) {
        not_nan += !std::isnan(bias[i]);
        continue;
      }
      ++compared;
      positive += bias[i] > 0;
      differ += bias[i] != ReferenceBias(view, sources, 1.0f, i);
    }
  }
  EXPECT_GT(compared, 2000);          // receivers enough to fill many groups
  EXPECT_GT(positive, compared / 4);  // and a bounce that reaches many of them
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(not_nan, 0);
}

TEST(Multipath, ABoxFaceOverTheFloorLooksFartherByWhatOneBounceGives) {
  const BoxOnFloor w;
  const RenderedView plain = Render(w.scene, w.X_BC, 0);
  const RenderedView bounced = Render(w.scene, w.X_BC, 1);
  const std::vector<FaceSample> face = FrontFace(w, plain, bounced);
  ASSERT_GT(face.size(), 1000u);
  // A bounce only lengthens a path: no return comes nearer (1 um: float rounding of the cloud).
  for (const FaceSample& f : face) EXPECT_GT(f.bias_m, -1e-6);
  const double bottom = MeanBiasBetween(face, 0.0, 0.05);
  const double top = MeanBiasBetween(face, 0.35, 0.40);
  // A vertical face over a floor sees the floor over half its view at every height (an
  // infinite floor's view factor from a wall is 1/2), so the indirect light's share is about
  // m = rho / 2 * cos(theta_floor) / cos(theta_face) = 0.55 / 2 * 0.5 / 0.85 = 0.16 all the way
  // up, while its excess path grows with the height h, of the order h: the bias grows upwards,
  // to about m h / (2 (1 + m)) = 28 mm at the top (h = 0.4 m). Bounds: 5 to 60 mm, for the
  // excess path known only to its order; millimetres to centimetres, as the Kinect v2's errors
  // at concave corners are (Sarbolandi et al. 2015).
  EXPECT_GT(top, 5e-3);
  EXPECT_LT(top, 0.06);
  EXPECT_GT(bottom, 1e-4);
  EXPECT_LT(bottom, top);
  // The indirect light scales the bias, not linearly: its share of the light saturates
  // (2 (1 + m) / (1 + 2 m) = 1.76 for m = 0.16).
  const double doubled =
      MeanBiasBetween(FrontFace(w, plain, Render(w.scene, w.X_BC, 2)), 0.35, 0.4);
  EXPECT_GT(doubled, 1.3 * top);
  EXPECT_LT(doubled, 2.0 * top);
}

TEST(Multipath, TheFloorAndTheBoxTopKeepTheirDepths) {
  const BoxOnFloor w;
  const RenderedView plain = Render(w.scene, w.X_BC, 0);
  const RenderedView bounced = Render(w.scene, w.X_BC, 1);
  int floor = 0, top = 0;
  for (size_t i = 0; i < plain.label.size(); ++i) {
    const pcl::PointXYZRGB& a = plain.cloud->points[i];
    if (!(a.z > 0)) continue;
    const float dz = bounced.cloud->points[i].z - a.z;
    if (plain.label[i] == kLabelFloor) {
      ++floor;
      EXPECT_EQ(dz, 0.0f);  // not modelled: no estimator reads the floor
    }
    const Eigen::Vector3d p_B = w.X_BC * Eigen::Vector3d(a.x, a.y, a.z);
    if (plain.label[i] == kLabelOccluder &&
        std::abs(p_B.z() - (BoxOnFloor::kFloorZ + 0.4)) < 2e-3) {
      ++top;
      // The top looks at the sky: no lit surface is in front of its plane (the face below it
      // is behind it). 0.1 mm: the softened blocks at the box's edge.
      EXPECT_LT(std::abs(dz), 1e-4);
    }
  }
  EXPECT_GT(floor, 10000);
  EXPECT_GT(top, 500);
}

TEST(Multipath, AConvexObjectAloneMovesByNothing) {
  // A sphere in the air with no floor: every patch it sees lies behind its tangent planes.
  const robots::KinematicModel robot(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  SceneOptions options;
  options.floor = false;
  Scene scene(robot, options);
  scene.SetPosture(Eigen::VectorXd::Zero(6));
  Occluder ball;
  ball.shape = OccluderShape::kSphere;
  ball.radius_m = 0.2;
  ball.X_BO.translation() = Eigen::Vector3d(3, 0, 0);
  scene.SetOccluders({ball});
  const Eigen::Isometry3d X_BC = LookAt({3, -1.5, 0.2}, {3, 0, 0});
  const RenderedView plain = Render(scene, X_BC, 0);
  const RenderedView bounced = Render(scene, X_BC, 1);
  int seen = 0;
  for (size_t i = 0; i < plain.label.size(); ++i) {
    if (!(plain.cloud->points[i].z > 0)) continue;
    ++seen;
    // 0.1 mm: the tessellation's facets (64 x 32) against their block's softened centroid.
    EXPECT_LT(std::abs(bounced.cloud->points[i].z - plain.cloud->points[i].z), 1e-4) << i;
  }
  EXPECT_GT(seen, 5000);
}

TEST(Multipath, OnTheFoldedArmReturnsMoveBackByMillimetresToCentimetres) {
  // The UR5 folded over its pedestal (tests/support/ur5_view.h), noise off: links over links and
  // over the floor. Some returns move; none nearer; 99 % of the robot's by under 5 cm (the
  // Kinect v2's corner errors are centimetres; the rest are grazing returns, whose direct light
  // is weakest, and which the amplitude threshold mostly drops when noise is on).
  const testing::Ur5View view;
  SensorModel s = KinectV2Sensor();
  s.noise = NoiseOptions::None();
  const RenderedView plain = view.Render(s);
  s.noise.multipath = true;
  const RenderedView bounced = view.Render(s);
  std::vector<float> robot;
  for (size_t i = 0; i < plain.label.size(); ++i) {
    const float a = plain.cloud->points[i].z, b = bounced.cloud->points[i].z;
    if (!(a > 0)) continue;
    EXPECT_GT(b, a - 1e-6f);
    if (plain.label[i] >= 1 && plain.label[i] <= 10) robot.push_back(b - a);
  }
  ASSERT_GT(robot.size(), 3000u);
  std::sort(robot.begin(), robot.end());
  EXPECT_LT(robot[robot.size() * 99 / 100], 0.05f);
  EXPECT_GT(robot[robot.size() * 95 / 100], 1e-3f);  // measured 3 mm at the 90th percentile
}

}  // namespace
}  // namespace cylpose::simulator
