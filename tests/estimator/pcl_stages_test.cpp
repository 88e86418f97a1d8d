// PCL's stock stages on inputs whose answer is known.
#include "estimator/internal/pcl_stages.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <pcl/filters/crop_box.h>
#include <Eigen/Geometry>

#include "core/units.h"
#include "estimator/internal/pcl_module.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"
#include "tests/support/clouds.h"

namespace cylpose::estimator {
namespace {

using testing::HalfCylinder;
using testing::Point;

// ClassifyColour is the HSV windows' rule as written with the formula's fmod, on every one of
// the 2^24 colours (exhaustive, so no tolerance), for the default thresholds and for windows and
// a saturation of 0 that take the colours whose max - min is 0 (a hue of NaN).
TEST(ClassifyColour, IsTheHsvRuleOnEveryColour) {
  const auto rule = [](std::uint8_t r8, std::uint8_t g8, std::uint8_t b8,
                       const ColourThresholds& t) {
    const double r = r8 / 255.0, g = g8 / 255.0, b = b8 / 255.0;
    const double max = std::max({r, g, b}), min = std::min({r, g, b}), delta = max - min;
    if (max < t.min_value || max <= 0 || delta / max < t.min_saturation) return Paint::kNone;
    const double hue = max == r   ? 60.0 * std::fmod((g - b) / delta, 6.0)
                       : max == g ? 60.0 * ((b - r) / delta + 2.0)
                                  : 60.0 * ((r - g) / delta + 4.0);
    const auto in = [&](const double(&w)[2]) {
      return (hue >= w[0] && hue <= w[1]) || (hue - 360 >= w[0] && hue - 360 <= w[1]) ||
             (hue + 360 >= w[0] && hue + 360 <= w[1]);
    };
    return in(t.blue_hue_deg)    ? Paint::kBlue
           : in(t.red_hue_deg)   ? Paint::kRed
           : in(t.green_hue_deg) ? Paint::kGreen
                                 : Paint::kNone;
  };
  ColourThresholds wide;
  wide.min_saturation = 0;
  wide.min_value = 0;
  wide.red_hue_deg[0] = -60;
  wide.red_hue_deg[1] = 60.5;
  for (const ColourThresholds& t : {ColourThresholds{}, wide}) {
    long red = 0;
    for (int c = 0; c < (1 << 24); ++c) {
      const std::uint8_t r = c >> 16, g = (c >> 8) & 255, b = c & 255;
      const Paint paint = ClassifyColour(r, g, b, t);
      ASSERT_EQ(paint, rule(r, g, b, t)) << int(r) << " " << int(g) << " " << int(b);
      red += paint == Paint::kRed;
    }
    EXPECT_GT(red, 1 << 18);  // not an empty test: the red window takes a share of the colours
  }
}

TEST(FitCylinder, RecoversTheAxisOfAHalfVisibleNoisyCylinder) {
  std::mt19937_64 rng(42);
  const Eigen::Vector3d axis(-0.6, 0.3, 0.74);
  // The upper arm's radius and visible length, with the Kinect v2's axial sigma at 1.3 m.
  const Cloud cloud = HalfCylinder(axis, 0.055, 0.3, 3000, 1.4e-3, &rng);
  for (Method method : {Method::kOriginal, Method::kProposed}) {
    const EstimatorOptions o = EstimatorOptions::ForMethod(method);
    const int k = o.adaptive_normals ? AdaptiveNeighbourCount(cloud, 0.055, o.patch_fraction,
                                                              o.adaptive_k_min, o.adaptive_k_max)
                                     : o.normal_k;
    const CylinderFit fit = FitCylinder(cloud, *EstimateNormals(cloud, k), o);
    ASSERT_TRUE(fit.valid);
    const double error_deg = testing::AxisErrorDeg(fit.axis_B, axis);
    std::printf("%s: axis error %.4f deg, radius %.4f m, k %d\n", ToString(method), error_deg,
                fit.radius_m, k);
    // On 20 such clouds (cylinder_ransac_test's AgreesWithPclsFitOnTheSameClouds) PCL's axis
    // error has an RMS of 0.034 deg and its radius reads 0.14 mm small with a spread of about
    // 0.04 mm: 0.15 deg is 4.5 RMS, 0.3 mm the bias and 4 spreads.
    EXPECT_LT(error_deg, 0.15);
    EXPECT_NEAR(fit.radius_m, 0.055, 0.3e-3);
  }
}

// The fast implementation's RANSAC + Gauss-Newton on the same points and normals: as accurate
// as PCL's (the same bars), deterministic for a seed, and no cylinder from too little.

TEST(RemoveStatisticalOutliers, RemovesInjectedOutliersAndKeepsTheSurface) {
  std::mt19937_64 rng(7);
  Cloud cloud = HalfCylinder(Eigen::Vector3d::UnitX(), 0.04, 0.3, 2000, 1e-3, &rng);
  const size_t inliers = cloud.size();
  std::uniform_real_distribution<double> box(-0.3, 0.3);
  for (int i = 0; i < 100; ++i) {  // 5 % scattered points, as flying pixels scatter
    cloud.push_back(Point(Eigen::Vector3d(0.1 + box(rng), -0.2 + box(rng), 0.4 + box(rng))));
  }
  const Cloud::Ptr kept = RemoveStatisticalOutliers(cloud, 30, 1.0);
  int kept_inliers = 0, kept_outliers = 0;
  for (const pcl::PointXYZRGB& p : *kept) {
    const Eigen::Vector3d q = p.getVector3fMap().cast<double>() - Eigen::Vector3d(0.1, -0.2, 0.4);
    const bool on_surface =
        std::abs(std::hypot(q.y(), q.z()) - 0.04) < 0.005 && std::abs(q.x()) <= 0.15;
    (on_surface ? kept_inliers : kept_outliers) += 1;
  }
  std::printf("kept %d of %zu surface points and %d of 100 outliers\n", kept_inliers, inliers,
              kept_outliers);
  EXPECT_GE(kept_inliers, 0.9 * inliers);  // alpha = 1 trims the sparse tail of the surface too
  EXPECT_LE(kept_outliers, 5);
}

TEST(MergeViews, TransformsIntoTheBaseFrameAndDropsInvalidPoints) {
  auto cloud = std::make_shared<CloudXYZRGB>();
  cloud->push_back(Point(Eigen::Vector3d(0.1, 0.2, 1.5)));
  cloud->push_back(Point(Eigen::Vector3d::Zero()));  // a driver's "no return"
  pcl::PointXYZRGB nan = Point(Eigen::Vector3d(1, 1, 1));
  nan.z = std::numeric_limits<float>::quiet_NaN();
  cloud->push_back(nan);
  Observation o;
  View v;
  v.cloud = cloud;
  v.X_BC = simulator::LookAt(Eigen::Vector3d(0, -1.5, 0.6), Eigen::Vector3d(0, 0, 0.3));
  o.views = {v, v};
  const Cloud::Ptr merged = MergeViews(o);
  ASSERT_EQ(merged->size(), 2u);
  const Eigen::Vector3d expected = v.X_BC * Eigen::Vector3d(0.1, 0.2, 1.5);
  EXPECT_LT(((*merged)[0].getVector3fMap().cast<double>() - expected).norm(), 1e-6);  // float
  EXPECT_EQ((*merged)[0].r, 200);
}

// Against PCL's CropBox filter (inclusive bounds, as ours) on random points, some on the box's
// faces and corners: the same points, in the same order. A bound off by one face, an exclusive
// comparison or a swapped axis keeps other points.
TEST(CropToBox, KeepsExactlyThePointsPclsCropBoxKeeps) {
  const Eigen::Vector3d lo(-1.2, -1.1, -0.65), hi(1.2, 1.3, 1.3);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.6, 1.6);
  Cloud cloud;
  for (int i = 0; i < 4000; ++i) cloud.push_back(Point(Eigen::Vector3d(u(rng), u(rng), u(rng))));
  // On each face, and just outside it by a float step.
  for (int axis = 0; axis < 3; ++axis) {
    for (const Eigen::Vector3d& bound : {lo, hi}) {
      Eigen::Vector3d p = 0.5 * (lo + hi);
      p[axis] = bound[axis];
      cloud.push_back(Point(p));
      const float f = static_cast<float>(bound[axis]);
      p[axis] = std::nextafter(f, bound == lo ? -10.0f : 10.0f);
      cloud.push_back(Point(p));
    }
  }
  cloud.push_back(Point(lo));
  cloud.push_back(Point(hi));
  const Cloud::Ptr kept = CropToBox(cloud, lo, hi);

  pcl::CropBox<pcl::PointXYZRGB> box;
  box.setInputCloud(std::make_shared<Cloud>(cloud));
  box.setMin(Eigen::Vector4f(lo.x(), lo.y(), lo.z(), 1));
  box.setMax(Eigen::Vector4f(hi.x(), hi.y(), hi.z(), 1));
  Cloud expected;
  box.filter(expected);
  std::printf("kept %zu of %zu points (PCL: %zu)\n", kept->size(), cloud.size(), expected.size());
  ASSERT_EQ(kept->size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ((*kept)[i].getVector3fMap(), expected[i].getVector3fMap()) << i;
  }
  // The 8 points on faces and corners are inside; the 6 a float step outside are not.
  const auto on_boundary = std::count_if(kept->begin(), kept->end(), [&](const auto& p) {
    const Eigen::Vector3f v = p.getVector3fMap();
    return ((v - lo.cast<float>()).cwiseAbs().minCoeff() == 0) ||
           ((v - hi.cast<float>()).cwiseAbs().minCoeff() == 0);
  });
  EXPECT_EQ(on_boundary, 8);
}

// Against the simulator's label image, with its shading and colour noise: every pixel with a
// return, classified by colour, compared to what the ray hit.

TEST(SegmentByColour, MatchesTheLabelImageOnARenderedFrame) {
  const robots::KinematicModel robot(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  simulator::SimulatorOptions options;
  options.seed = 11;
  simulator::Simulator sim(robot, simulator::PaperRig(), options);
  Eigen::VectorXd q(6);
  q << DegToRad(35), DegToRad(-110), DegToRad(60), DegToRad(-90), 0, 0;
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  X_BF.translation() = Eigen::Vector3d(0.6, -0.6, -0.7);
  const simulator::RenderedFrame frame = sim.Render(0, q, simulator::HumanOperator(X_BF));
  const int links[3] = {2, 3, 5};
  int tp[3] = {}, fp[3] = {}, fn[3] = {};
  for (size_t v = 0; v < frame.observation.views.size(); ++v) {
    const CloudXYZRGB& cloud = *frame.observation.views[v].cloud;
    for (size_t i = 0; i < cloud.size(); ++i) {
      if (!std::isfinite(cloud[i].z)) continue;
      const Paint paint = ClassifyColour(cloud[i].r, cloud[i].g, cloud[i].b, ColourThresholds{});
      for (int c = 0; c < 3; ++c) {
        const bool truth = frame.labels[v][i] == links[c];
        const bool said = static_cast<int>(paint) == c;
        tp[c] += truth && said;
        fp[c] += !truth && said;
        fn[c] += truth && !said;
      }
    }
  }
  for (int c = 0; c < 3; ++c) {
    const double precision = tp[c] / static_cast<double>(tp[c] + fp[c]);
    const double recall = tp[c] / static_cast<double>(tp[c] + fn[c]);
    std::printf("link %d: precision %.4f recall %.4f (%d points)\n", links[c], precision, recall,
                tp[c] + fn[c]);
    EXPECT_GT(tp[c] + fn[c], 100);
    EXPECT_GT(precision, 0.99);
    EXPECT_GT(recall, 0.99);
  }
}

TEST(AdaptiveNeighbourCount, GrowsWithDensityAndStaysInItsBounds) {
  std::mt19937_64 rng(1);
  const Cloud sparse = HalfCylinder(Eigen::Vector3d::UnitZ(), 0.055, 0.3, 300, 0, &rng);
  const Cloud dense = HalfCylinder(Eigen::Vector3d::UnitZ(), 0.055, 0.3, 3000, 0, &rng);
  const int k_sparse = AdaptiveNeighbourCount(sparse, 0.055, 0.5, 12, 80);
  const int k_dense = AdaptiveNeighbourCount(dense, 0.055, 0.5, 12, 80);
  // 3000 points over pi r L = 0.052 m^2, a patch of pi (r/2)^2 = 0.0024 m^2: about 137, clamped.
  EXPECT_EQ(k_dense, 80);
  EXPECT_LT(k_sparse, k_dense);
  EXPECT_GE(k_sparse, 12);
  EXPECT_NEAR(k_sparse, 14, 2);  // 300 points: a tenth of the density, about 14
}

// The module of PCL's stages is looked for where `cmake --install` puts it from the binary the
// code is in (bin/cylpose and the Python package's extension find the same file,
// <prefix>/<libdir>/cylpose/), then at the configured prefix and in the build tree;
// CYLPOSE_PCL_MODULE alone when it is set.
TEST(PclModule, IsLookedForBesideTheInstalledBinariesThenThePrefixAndTheBuildTree) {
  EXPECT_EQ(pcl_module::Candidates("/x/stages.so", "/p/bin/cylpose"),
            std::vector<std::string>{"/x/stages.so"});
  const std::vector<std::string> bin = pcl_module::Candidates(nullptr, "/p/bin/cylpose");
  const std::vector<std::string> python =
      pcl_module::Candidates(nullptr, "/p/lib/python3/dist-packages/cylpose/_cylpose.so");
  ASSERT_EQ(bin.size(), 4u);
  ASSERT_EQ(python.size(), 4u);
  EXPECT_EQ(bin[0], python[1]);
  EXPECT_EQ(bin[0].rfind("/p/", 0), 0u) << bin[0];
  EXPECT_NE(bin[0].find("/cylpose/libcylpose_pcl_stages.so"), std::string::npos) << bin[0];
  EXPECT_EQ(bin[0].find(".."), std::string::npos) << bin[0];
  EXPECT_EQ(bin[2], python[2]);  // the configured prefix's
  // This test runs in the build tree, where the last is the module itself.
  EXPECT_TRUE(std::filesystem::exists(bin[3])) << bin[3];
  EXPECT_EQ(pcl_module::Loaded().abi, pcl_module::kAbi);
}

}  // namespace
}  // namespace cylpose::estimator
