// The ray-cast Kinect against geometry whose images are known in closed form.
#include "simulator/view_renderer.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/error.h"
#include "core/units.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"
#include "simulator/occluder.h"
#include "simulator/rig.h"
#include "simulator/scene.h"
#include "tests/support/ur5_view.h"

namespace cylpose::simulator {
namespace {
using ::testing::HasSubstr;

// A robot of one link carrying the given visuals.
robots::KinematicModel OneLinkRobot(const std::vector<robots::Visual>& visuals) {
  robots::RobotDescription d;
  d.name = "test";
  d.source = "test";
  d.links = {{"base", visuals}};
  return robots::KinematicModel(d);
}

robots::Visual Cylinder(double radius, double length, const Eigen::Isometry3d& X_LG, int paper_link,
                        const Eigen::Vector4d& rgba = {0.6, 0.6, 0.6, 1}) {
  robots::Visual v;
  v.type = robots::ShapeType::kCylinder;
  v.radius_m = radius;
  v.length_m = length;
  v.X_LG = X_LG;
  v.paper_link = paper_link;
  v.rgba = rgba;
  return v;
}

SensorModel Clean() {
  SensorModel s = KinectV2Sensor();
  s.noise = NoiseOptions::None();
  return s;
}

// Camera at height h above the floor (z = -0.7) looking straight down.
Eigen::Isometry3d LookingDown(double height_m) {
  return LookAt(Eigen::Vector3d(0, 0, -0.7 + height_m), Eigen::Vector3d(0, 0, -0.7),
                Eigen::Vector3d::UnitY());
}

TEST(RenderView, PlaneDepthIsUnbiasedAndItsSpreadMatchesTheAxialModel) {
  const robots::KinematicModel robot = OneLinkRobot({});
  const Scene scene(robot);
  const double distance = 1.5;
  SensorModel sensor = KinectV2Sensor();  // every noise part on; a plane has no edges
  const RenderedView view = RenderView(scene, sensor, LookingDown(distance), 11, 0, 0);
  const CameraIntrinsics& K = sensor.intrinsics;
  double sum = 0, sum_sq = 0, expected_var = 0;
  int n = 0;
  for (int v = K.height_px / 2 - 100; v < K.height_px / 2 + 100; ++v) {
    for (int u = K.width_px / 2 - 100; u < K.width_px / 2 + 100; ++u) {
      const float z = (*view.cloud)[v * K.width_px + u].z;
      ASSERT_TRUE(std::isfinite(z));
      const double e = z - distance;
      sum += e;
      sum_sq += e * e;
      // A ray through (u, v) meets the plane at incidence theta = angle to the optical axis.
      const double theta = std::atan(std::hypot((u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px));
      // Fankhauser et al. 2015, eq. 6, written out here rather than taken from sensor.h so that
      // wrong coefficients there fail: 1.5 - 0.5 z + 0.3 z^2 + 0.1 z^1.5 theta^2/(pi/2-theta)^2
      // mm (1.425 mm frontal at 1.5 m, their fig. 8).
      const double sigma = 1e-3 * (1.5 - 0.5 * distance + 0.3 * distance * distance +
                                   0.1 * std::pow(distance, 1.5) * theta * theta /
                                       ((kPi / 2 - theta) * (kPi / 2 - theta)));
      expected_var += sigma * sigma + 1e-6 / 12;  // plus 1 mm quantisation: uniform variance
      ++n;
    }
  }
  const double mean = sum / n, spread = std::sqrt(sum_sq / n - mean * mean);
  const double expected = std::sqrt(expected_var / n);
  std::printf("plane at %.1f m: mean error %.4f mm, spread %.4f mm, model %.4f mm\n", distance,
              1e3 * mean, 1e3 * spread, 1e3 * expected);
  // 40,000 samples of sigma ~1.5 mm: the mean's standard error is 0.0075 mm, so 0.04 mm (5
  // standard errors) catches a bias; the spread's relative standard error is sqrt(1/(2n)) =
  // 0.35 %, so 2 % (6 of them, leaving room for the lateral jitter's share) catches a 5 % error
  // in any coefficient that matters at 1.5 m, a wrong model (v1's is 3 mm here) or a missing
  // quantisation (it adds 0.1 mm here: 7 %).
  EXPECT_LT(std::abs(mean), 0.04e-3);
  EXPECT_NEAR(spread, expected, 0.02 * expected);
}

TEST(RenderView, CylinderSideOnHasThePinholeWidthAndItsPointsLieOnTheSurface) {
  const double r = 0.06, distance = 1.3;
  // Axis along B's x at height 0, camera on -y looking along +y, level.
  Eigen::Isometry3d X_LG = Eigen::Isometry3d::Identity();
  X_LG.linear() = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const robots::KinematicModel robot = OneLinkRobot({Cylinder(r, 0.6, X_LG, 3)});
  SceneOptions options;
  options.floor = false;
  const Scene scene(robot, options);
  const SensorModel sensor = Clean();
  const Eigen::Isometry3d X_BC =
      LookAt(Eigen::Vector3d(0, -distance, 0), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  const RenderedView view = RenderView(scene, sensor, X_BC, 1, 0, 0);
  const CameraIntrinsics& K = sensor.intrinsics;
  // Across the axis (a column through the centre) the silhouette spans 2 f r / sqrt(D^2 - r^2)
  // pixels: the tangent rays' half-angle is asin(r / D).
  const int u = static_cast<int>(std::lround(K.cx_px));
  int width = 0;
  for (int v = 0; v < K.height_px; ++v) width += view.label[v * K.width_px + u] == 3;
  const double expected = 2 * K.fy_px * r / std::sqrt(distance * distance - r * r);
  EXPECT_NEAR(width, expected, 1.0);  // pixel centres sample the edge: at most 1 px either way
  double worst = 0;
  int points = 0;
  for (int i = 0; i < K.num_pixels(); ++i) {
    const pcl::PointXYZRGB& p = (*view.cloud)[i];
    if (!std::isfinite(p.z)) continue;
    const Eigen::Vector3d p_B = X_BC * Eigen::Vector3d(p.x, p.y, p.z);
    if (std::abs(p_B.x()) > 0.29) continue;  // the side, not the caps
    worst = std::max(worst, std::abs(std::hypot(p_B.y(), p_B.z()) - r));
    ++points;
  }
  EXPECT_GT(points, 1000);
  // Tessellation's chord error at r = 0.06 with 128 facets is 0.018 mm; float storage 0.1 um.
  EXPECT_LT(worst, 0.1e-3);
}

// A capsule (the operator's parts) tilted 60 degrees from the view axis, so that the camera sees
// its tube and one end: every point lies on the surface (no crack at the seams lets a ray through
// to the inside), and its nearest point is the end's apex.
TEST(RenderView, CapsulePointsLieOnItsSurface) {
  const double r = 0.08, length = 0.4, distance = 1.2;
  Occluder capsule;
  capsule.shape = OccluderShape::kCapsule;
  capsule.radius_m = r;
  capsule.length_m = length;
  capsule.X_BO.linear() =
      Eigen::AngleAxisd(DegToRad(30), Eigen::Vector3d::UnitX()).toRotationMatrix();
  SceneOptions options;
  options.floor = false;
  const robots::KinematicModel robot = OneLinkRobot({});
  Scene scene(robot, options);
  scene.SetOccluders({capsule});
  const SensorModel sensor = Clean();
  // On -y looking at the centre: the axis is 60 degrees from the line of sight.
  const Eigen::Isometry3d X_BC =
      LookAt(Eigen::Vector3d(0, -distance, 0), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  const RenderedView view = RenderView(scene, sensor, X_BC, 1, 0, 0);
  const Eigen::Vector3d a = capsule.X_BO * Eigen::Vector3d(0, 0, -length / 2);
  const Eigen::Vector3d b = capsule.X_BO * Eigen::Vector3d(0, 0, length / 2);
  double worst = 0;
  int points = 0, on_end = 0, facing_away = 0;
  for (int i = 0; i < sensor.intrinsics.num_pixels(); ++i) {
    const pcl::PointXYZRGB& p = (*view.cloud)[i];
    if (!std::isfinite(p.z)) continue;
    const Eigen::Vector3d p_B = X_BC * Eigen::Vector3d(p.x, p.y, p.z);
    const double s = std::clamp((p_B - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    on_end += s == 0.0 || s == 1.0;
    const Eigen::Vector3d outward = p_B - (a + s * (b - a));
    worst = std::max(worst, std::abs(outward.norm() - r));
    // A ray through a crack would meet the inside of the far wall, whose outward normal faces
    // away from the camera; facets at the silhouette may turn away by a few degrees.
    facing_away += outward.normalized().dot((X_BC.translation() - p_B).normalized()) < -0.05;
    ++points;
  }
  EXPECT_GT(points, 5000);
  EXPECT_GT(on_end, 500);
  EXPECT_EQ(facing_away, 0);
  // Occluders are exact shapes (SceneOptions' tessellation is the robot's): what is left is float
  // arithmetic, whose quadratic cancels near the silhouette (3.3 um seen here, the worst grazing
  // ray); the old tessellation at 7.5 degrees left 0.342 mm, which this bound would catch.
  EXPECT_LT(worst, 10e-6);
}

// Noise-free, two cameras see the same surfaces: each point of camera 1 on the arm,
// looked up in camera 2's depth image (bilinear, where camera 2 sees the same link at all four
// neighbours), agrees with camera 2's depth.
TEST(RenderView, TwoCamerasNoiseFreeCloudsAgreeWhereTheyOverlap) {
  const robots::KinematicModel robot(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  Scene scene(robot);
  Eigen::VectorXd q(6);
  q << DegToRad(-30), DegToRad(-60), DegToRad(40), DegToRad(-90), 0, 0;
  scene.SetPosture(q);
  // Two cameras 30 degrees apart around the arm, so that much of the arm faces both (the paper
  // rig's cameras are about 100 degrees apart: what one sees squarely the other sees edge-on).
  Rig rig = PaperRig(Clean());
  const Eigen::Vector3d target(-0.2, -0.1, 0.3);
  const Eigen::Vector3d p1 = rig.cameras[0].X_BC.translation();
  rig.cameras[0].X_BC = LookAt(p1, target);
  rig.cameras[1].X_BC = LookAt(
      target + Eigen::AngleAxisd(DegToRad(30), Eigen::Vector3d::UnitZ()) * (p1 - target), target);
  const RenderedView a = RenderView(scene, rig.cameras[0].sensor, rig.cameras[0].X_BC, 1, 0, 0);
  const RenderedView b = RenderView(scene, rig.cameras[1].sensor, rig.cameras[1].X_BC, 1, 0, 1);
  const CameraIntrinsics& K = rig.cameras[1].sensor.intrinsics;
  const Eigen::Isometry3d X_C2C1 = rig.cameras[1].X_BC.inverse() * rig.cameras[0].X_BC;
  std::vector<double> errors;
  for (int i = 0; i < K.num_pixels(); ++i) {
    const pcl::PointXYZRGB& p = (*a.cloud)[i];
    const std::uint8_t label = a.label[i];
    if (!std::isfinite(p.z) || label < 1 || label > 8) continue;
    const Eigen::Vector3d p_C2 = X_C2C1 * Eigen::Vector3d(p.x, p.y, p.z);
    const Eigen::Vector2d uv = K.Project(p_C2);
    const int u0 = static_cast<int>(std::floor(uv.x())), v0 = static_cast<int>(std::floor(uv.y()));
    if (u0 < 0 || v0 < 0 || u0 + 1 >= K.width_px || v0 + 1 >= K.height_px) continue;
    // Away from silhouettes and steps: camera 2 sees the same link, with a return, over the
    // 4 x 4 pixels around the look-up.
    bool same = true;
    for (int dv = -1; dv <= 2 && same; ++dv) {
      for (int du = -1; du <= 2 && same; ++du) {
        const int uu = u0 + du, vv = v0 + dv;
        if (uu < 0 || vv < 0 || uu >= K.width_px || vv >= K.height_px) {
          same = false;
          break;
        }
        const int j = vv * K.width_px + uu;
        same = b.label[j] == label && std::isfinite((*b.cloud)[j].z);
      }
    }
    if (!same) continue;
    double z = 0, z_min = 1e9, z_max = -1e9;
    for (int dv = 0; dv < 2; ++dv) {
      for (int du = 0; du < 2; ++du) {
        const int j = (v0 + dv) * K.width_px + u0 + du;
        const double w =
            (du ? uv.x() - u0 : 1 - (uv.x() - u0)) * (dv ? uv.y() - v0 : 1 - (uv.y() - v0));
        z += w * (*b.cloud)[j].z;
        z_min = std::min<double>(z_min, (*b.cloud)[j].z);
        z_max = std::max<double>(z_max, (*b.cloud)[j].z);
      }
    }
    // Where camera 2 sees the surface at a steep angle its pixels are centimetres apart on it and
    // bilinear interpolation cuts the curve by more than a millimetre: compare only where the
    // cell's depth varies by under 4 mm (incidence below about 45 degrees at 4 mm pixels).
    if (z_max - z_min > 0.004) continue;
    if (std::abs(z - p_C2.z()) > 0.01) continue;  // occluded from camera 2
    errors.push_back(std::abs(z - p_C2.z()));
  }
  ASSERT_GT(errors.size(), 500u);
  std::sort(errors.begin(), errors.end());
  const double p99 = errors[errors.size() * 99 / 100];
  std::printf("%zu overlapping points, median %.4f mm, p99 %.4f mm\n", errors.size(),
              1e3 * errors[errors.size() / 2], 1e3 * p99);
  // Bilinear interpolation over a curved surface sampled every ~4 mm errs by ~0.03 mm, and near
  // silhouettes by more; 1 mm for 99 % of points is the bound with room for those.
  EXPECT_LT(p99, 1e-3);
}

// The renderer sends to Embree only the rays that may meet an object (a frustum grid of the
// objects' projected boxes), intersects the rest with the floor plane itself, and skips blocks of
// sky (rays that can meet neither) altogether. That must be exact: a noise-free render equals,
// pixel for pixel, a direct cast of every pixel-centre ray, here with the arm, an operator beside
// it, the floor and the sky all in view.
TEST(RenderView, CullingRaysThatMissEveryObjectChangesNoPixel) {
  const robots::KinematicModel robot(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  Scene scene(robot);
  Eigen::VectorXd q(6);
  q << DegToRad(-30), DegToRad(-90), DegToRad(20), DegToRad(-90), 0, 0;
  scene.SetPosture(q);
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  X_BF.translation() = Eigen::Vector3d(0.2, -0.8, -0.7);
  scene.SetOccluders(HumanOperator(X_BF));
  const Rig rig = PaperRig(Clean());
  for (const RigCamera& camera : rig.cameras) {
    SensorModel sensor = camera.sensor;
    sensor.min_range_m = 0;
    sensor.max_range_m = 1e3;
    const RenderedView view = RenderView(scene, sensor, camera.X_BC, 1, 0, 0);
    const CameraIntrinsics& K = sensor.intrinsics;
    std::vector<Eigen::Vector3f> dirs;
    for (int v = 0; v < K.height_px; ++v) {
      for (int u = 0; u < K.width_px; ++u) {
        const Eigen::Vector2d xy = K.Undistort(u, v);
        dirs.push_back(camera.X_BC.linear().cast<float>() *
                       Eigen::Vector3f(static_cast<float>(xy.x()), static_cast<float>(xy.y()), 1));
      }
    }
    std::vector<RayHit> hits(dirs.size());
    scene.Intersect(camera.X_BC.translation().cast<float>(), dirs.data(),
                    static_cast<int>(dirs.size()), hits.data());
    int floor = 0, objects = 0, sky = 0, wrong = 0;
    for (size_t i = 0; i < dirs.size(); ++i) {
      const std::uint8_t label =
          hits[i].object < 0 ? std::uint8_t{kLabelNothing} : scene.object(hits[i].object).label;
      floor += label == kLabelFloor;
      objects += label != kLabelFloor && label != kLabelNothing;
      sky += label == kLabelNothing;
      // Depth is stored in uint16 millimetres: nothing beyond 65.535 m (the far floor).
      const float z = (*view.cloud)[i].z;
      const bool returned = label != kLabelNothing && hits[i].t <= 65.535f;
      const bool same = view.label[i] == label && (returned ? z == hits[i].t : !std::isfinite(z));
      wrong += !same;
    }
    // Every kind of ray is in the view in numbers, so every path was taken.
    EXPECT_GT(floor, 10000);
    EXPECT_GT(objects, 10000);
    EXPECT_GT(sky, 10000);
    EXPECT_EQ(wrong, 0) << camera.name;
  }
}

// The UR5 from camera 1 (tests/support/ur5_view.h) through a Kinect v2 with `noise`.
RenderedView RenderUr5(const testing::Ur5View& world, const NoiseOptions& noise) {
  SensorModel s = KinectV2Sensor();
  s.noise = noise;
  return world.Render(s);
}

TEST(RenderView, FlyingPixelsAppearOnlyAtDepthEdges) {
  const testing::Ur5View world;
  const RenderedView clean = RenderUr5(world, NoiseOptions::None());
  NoiseOptions noise = NoiseOptions::None();
  noise.flying_pixels = true;
  const RenderedView flying = RenderUr5(world, noise);
  const int W = world.rig.cameras[0].sensor.intrinsics.width_px;
  const int H = world.rig.cameras[0].sensor.intrinsics.height_px;
  int changed = 0;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const int i = v * W + u;
      const float z0 = (*clean.cloud)[i].z, z1 = (*flying.cloud)[i].z;
      if (!std::isfinite(z0) || z0 == z1) continue;
      ++changed;
      float jump = 0;
      for (int j : {i - 1, i + 1, i - W, i + W}) {
        if (j >= 0 && j < W * H && std::isfinite((*clean.cloud)[j].z)) {
          jump = std::max(jump, std::abs((*clean.cloud)[j].z - z0));
        }
      }
      EXPECT_GT(jump, noise.flying_edge_m) << "pixel " << u << "," << v;
      // A mixed pixel lies between the two sides.
      EXPECT_LE(std::abs(z1 - z0), jump + 1e-6);
    }
  }
  EXPECT_GT(changed, 50);
}

TEST(RenderView, DarkLinksLoseReturnsAndGrazingDropoutGrowsWithAngle) {
  const testing::Ur5View world;
  NoiseOptions noise = NoiseOptions::None();
  noise.dropouts = true;
  const RenderedView view = RenderUr5(world, noise);
  auto lost = [&](int label) {
    return 1.0 - static_cast<double>(view.visible_points[label]) / view.labelled_pixels[label];
  };
  const int black_pixels =
      view.labelled_pixels[6] + view.labelled_pixels[7] + view.labelled_pixels[8];
  ASSERT_GT(black_pixels, 200);
  const double black = 1.0 - static_cast<double>(view.visible_points[6] + view.visible_points[7] +
                                                 view.visible_points[8]) /
                                 black_pixels;
  std::printf("returns lost: black wrist %.3f, red %.3f, green %.3f, grey %.3f\n", black, lost(3),
              lost(5), lost(4));
  EXPECT_GT(black, 0.3);  // albedo 0.05 at ~1.4 m: amplitude near the threshold
  for (int bright : {1, 2, 3, 4, 5}) EXPECT_LT(lost(bright), 0.1) << "paper link " << bright;

  // Grazing: the floor seen from camera 1 at ever flatter angles. Dropout fraction per band of
  // incidence angle must not fall as the angle grows, and must go from none to most.
  const CameraIntrinsics& K = world.rig.cameras[0].sensor.intrinsics;
  const Eigen::Isometry3d& X_BC = world.rig.cameras[0].X_BC;
  const double edges_deg[] = {0, 60, 70, 80, 85, 90};
  int total[5] = {}, dropped[5] = {};
  for (int v = 0; v < K.height_px; ++v) {
    for (int u = 0; u < K.width_px; ++u) {
      const int i = v * K.width_px + u;
      if (view.label[i] != kLabelFloor) continue;
      const Eigen::Vector3d d_B =
          X_BC.linear() *
          Eigen::Vector3d(K.Undistort(u, v).x(), K.Undistort(u, v).y(), 1).normalized();
      const double theta = RadToDeg(std::acos(std::abs(d_B.z())));
      for (int b = 0; b < 5; ++b) {
        if (theta >= edges_deg[b] && theta < edges_deg[b + 1]) {
          ++total[b];
          dropped[b] += !std::isfinite((*view.cloud)[i].z);
        }
      }
    }
  }
  double previous = -1, fractions[5] = {};
  for (int b = 0; b < 5; ++b) {
    ASSERT_GE(total[b], 100) << "band " << b;  // camera 1 sees the floor at every band's angles
    const double fraction = static_cast<double>(dropped[b]) / total[b];
    fractions[b] = fraction;
    std::printf("floor incidence %2.0f-%2.0f deg: %5d px, %.3f dropped\n", edges_deg[b],
                edges_deg[b + 1], total[b], fraction);
    EXPECT_GE(fraction, previous - 0.02);  // bands of a few hundred pixels: 2 % of slack
    previous = fraction;
  }
  // From none to most: the floor's amplitude (albedo 0.55 cos(theta) / z^2) passes the 0.02
  // threshold below 60 deg at these ranges (0 of 371 pixels lost) and fails for nearly all of
  // them from 70 deg (0.99 lost). Without dropouts every band reads 0; with a threshold ten
  // times lower, the 70-80 deg band keeps most of its returns.
  EXPECT_LT(fractions[0], 0.02);
  EXPECT_GT(fractions[2], 0.5);
  EXPECT_GT(fractions[4], 0.5);
}

TEST(RenderView, LateralNoiseMovesEdgesButNotAFrontoParallelPlane) {
  const testing::Ur5View world;
  NoiseOptions noise = NoiseOptions::None();
  noise.lateral = true;
  const RenderedView clean = RenderUr5(world, NoiseOptions::None());
  const RenderedView lateral = RenderUr5(world, noise);
  int label_changes = 0;
  for (size_t i = 0; i < clean.label.size(); ++i)
    label_changes += clean.label[i] != lateral.label[i];
  EXPECT_GT(label_changes, 100);  // silhouettes shift by ~0.8 px

  const robots::KinematicModel empty = OneLinkRobot({});
  const Scene plane(empty);
  SensorModel s = Clean();
  const RenderedView a = RenderView(plane, s, LookingDown(1.2), 1, 0, 0);
  s.noise.lateral = true;
  const RenderedView b = RenderView(plane, s, LookingDown(1.2), 1, 0, 0);
  for (size_t i = 0; i < a.depth_mm.size(); i += 97) {
    // Fronto-parallel: every ray still meets z = 1.2 m; float rounding only.
    EXPECT_NEAR((*a.cloud)[i].z, (*b.cloud)[i].z, 1e-5);
  }
}

TEST(RenderView, AxialNoiseChangesDepthOnly) {
  const testing::Ur5View world;
  NoiseOptions noise = NoiseOptions::None();
  noise.axial = AxialNoise::kKinectV2;
  const RenderedView clean = RenderUr5(world, NoiseOptions::None());
  const RenderedView axial = RenderUr5(world, noise);
  EXPECT_EQ(clean.label, axial.label);
  std::vector<double> changes;
  for (size_t i = 0; i < clean.label.size(); ++i) {
    const float z0 = (*clean.cloud)[i].z, z1 = (*axial.cloud)[i].z;
    EXPECT_EQ(std::isfinite(z0), std::isfinite(z1));
    const bool arm = clean.label[i] >= 1 && clean.label[i] <= 8;
    if (std::isfinite(z0) && arm) changes.push_back(std::abs(z1 - z0));
  }
  std::sort(changes.begin(), changes.end());
  const double median = changes[changes.size() / 2];
  std::printf("axial noise alone: median |dz| %.3f mm, p90 %.3f mm over %zu px\n", 1e3 * median,
              1e3 * changes[changes.size() * 9 / 10], changes.size());
  // The arm is 1.3-1.8 m away, where sigma is 1.4-1.8 mm at normal incidence: the median of
  // |N(0, sigma)| is 0.67 sigma, about 1 mm, a little more for the cylinders' oblique sides.
  // The model grows without bound at grazing incidence, so the tail is not bounded here.
  EXPECT_GT(median, 0.5e-3);
  EXPECT_LT(median, 2.0e-3);
}

TEST(RenderView, KinectV1QuantisesDisparity) {
  const robots::KinematicModel empty = OneLinkRobot({});
  const Scene plane(empty);
  SensorModel s = KinectV1Sensor();
  s.noise = NoiseOptions::None();
  s.noise.quantise = true;
  const RenderedView view = RenderView(plane, s, LookingDown(2.0), 1, 0, 0);
  EXPECT_EQ(view.depth_mm.size(), 640u * 480u);
  // z = f b / (k / 8): at 2 m the disparity 21.75 px is a multiple of 1/8, so depth is exact;
  // a plane at 2.01 m falls between steps and snaps to one of them.
  const RenderedView off = RenderView(plane, s, LookingDown(2.01), 1, 0, 0);
  const double fb = s.intrinsics.fx_px * s.disparity_baseline_m;
  const double k = std::round(fb / 2.01 * 8);
  EXPECT_EQ(off.depth_mm[240 * 640 + 320],
            static_cast<std::uint16_t>(std::lround(1000 * fb / (k / 8))));
  EXPECT_EQ(view.depth_mm[240 * 640 + 320], 2000);
}

}  // namespace
}  // namespace cylpose::simulator
