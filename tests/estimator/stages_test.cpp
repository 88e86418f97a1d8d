// Each estimator stage on inputs whose answer is known.
#include "estimator/internal/pcl_stages.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "core/units.h"
#include "estimator/internal/fast_stages.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"

namespace cylpose::estimator {
namespace {

pcl::PointXYZRGB Point(const Eigen::Vector3d& p, std::uint8_t r = 200, std::uint8_t g = 20,
                       std::uint8_t b = 20) {
  pcl::PointXYZRGB q;
  q.getVector3fMap() = p.cast<float>();
  q.r = r;
  q.g = g;
  q.b = b;
  return q;
}

// The side of a cylinder facing one way (half its circumference), with radial Gaussian noise.
Cloud HalfCylinder(const Eigen::Vector3d& axis, double radius, double length, int n, double noise_m,
                   std::mt19937_64* rng) {
  const Eigen::Vector3d a = axis.normalized(), u = a.unitOrthogonal(), v = a.cross(u);
  std::uniform_real_distribution<double> along(-length / 2, length / 2), angle(0, kPi);
  std::normal_distribution<double> radial(0, noise_m);
  Cloud cloud;
  for (int i = 0; i < n; ++i) {
    const double t = angle(*rng);
    cloud.push_back(Point(Eigen::Vector3d(0.1, -0.2, 0.4) + along(*rng) * a +
                          (radius + radial(*rng)) * (std::cos(t) * u + std::sin(t) * v)));
  }
  return cloud;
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
    const double error_deg =
        RadToDeg(std::acos(std::min(1.0, std::abs(fit.axis_B.dot(axis.normalized())))));
    std::printf("%s: axis error %.4f deg, radius %.4f m, k %d\n", ToString(method), error_deg,
                fit.radius_m, k);
    EXPECT_LT(error_deg, 0.2);
    EXPECT_NEAR(fit.radius_m, 0.055, 0.003);  // 2 sigma of the noise
  }
}

// The fast implementation's RANSAC + Gauss-Newton on the same points and normals: as accurate
// as PCL's (the same bars), deterministic for a seed, and no cylinder from too little.
TEST(SmallestEigenvector, AgreesWithEigensSolverOnCovariances) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1, 1);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Matrix3d R = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng))
                                  .normalized()
                                  .toRotationMatrix();
    // Scales from a patch of millimetres to a metre; the smallest eigenvalue from exactly 0 (a
    // noise-free plane) to half the middle one (a noisy patch), the gap that sets the accuracy.
    const double scale = std::pow(10.0, -6 + 6 * (unit(rng) + 1) / 2);
    const double l2 = scale, l1 = scale * (0.05 + 0.95 * (unit(rng) + 1) / 2);
    const double l0 = trial % 10 == 0 ? 0.0 : l1 * 0.5 * (unit(rng) + 1) / 2;
    const Eigen::Matrix3d c = R * Eigen::Vector3d(l0, l1, l2).asDiagonal() * R.transpose();
    const Eigen::Vector3d n = fast::SmallestEigenvector(c);
    ASSERT_NEAR(n.norm(), 1.0, 1e-12);
    // The eigenvector is known to rounding over the gap: 1e-9 leaves a margin of about 100
    // over double rounding at a gap of half the eigenvalue.
    EXPECT_GT(std::abs(n.dot(R.col(0))), 1 - 1e-9) << "trial " << trial;
  }
  // Two smallest eigenvalues equal (points on a line): any unit vector orthogonal to the line.
  const Eigen::Matrix3d line = Eigen::Vector3d(1e-4, 1e-4, 1.0).asDiagonal();
  EXPECT_NEAR(fast::SmallestEigenvector(line).z(), 0.0, 1e-9);
  EXPECT_NEAR(fast::SmallestEigenvector(line).norm(), 1.0, 1e-12);
}

// The fast normals' window sums by summed-area table equal the sums taken point by point (the
// path a cluster sparse in its image box takes), and the normals are the surface's: on a
// noise-free frame, perpendicular to link 2's axis for most points (the caps' are not).
TEST(FastStages, NormalsByTableEqualDirectSumsAndArePerpendicularToTheAxis) {
  const robots::KinematicModel robot(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  simulator::SensorModel sensor = simulator::KinectV2Sensor();
  sensor.noise = simulator::NoiseOptions::None();
  simulator::Simulator sim(robot, simulator::PaperRig(sensor), simulator::SimulatorOptions{});
  Eigen::VectorXd q(6);
  q << DegToRad(30), DegToRad(-70), DegToRad(40), DegToRad(-90), 0, 0;
  const simulator::RenderedFrame frame = sim.Render(0, q);
  // The upper arm's cylinder runs along its link frame's z.
  const Eigen::Vector3d axis =
      robot.LinkPoses(q)[robot.LinkIndex("upper_arm_link")].linear().col(2);
  fast::Stages stages;
  stages.Segment(frame.observation, EstimatorOptions::ForMethod(Method::kProposed));
  ASSERT_GE(stages.num_points(0), 500);
  stages.EstimateNormals(0, 50, /*direct_sums=*/true);
  const std::vector<Eigen::Vector3f> direct = stages.normals(0);
  stages.EstimateNormals(0, 50);
  const std::vector<Eigen::Vector3f>& table = stages.normals(0);
  std::vector<double> dots;
  for (size_t i = 0; i < table.size(); ++i) {
    ASSERT_EQ(table[i].allFinite(), direct[i].allFinite()) << i;
    if (!table[i].allFinite()) continue;
    // Sums in double either way; the difference of large prefix sums costs a few digits, far
    // below float's resolution of the normals.
    EXPECT_GT(std::abs(table[i].dot(direct[i])), 1 - 1e-6) << i;
    dots.push_back(std::abs(table[i].cast<double>().dot(axis)));
  }
  std::sort(dots.begin(), dots.end());
  // Noise-free points of a 128-facet cylinder: the median normal within 3 degrees of
  // perpendicular (cos 87 deg = 0.052).
  EXPECT_LT(dots[dots.size() / 2], 0.052);
}

TEST(FastFitCylinder, RecoversTheAxisAsPclDoesAndIsDeterministic) {
  std::mt19937_64 rng(42);
  const Eigen::Vector3d axis(-0.6, 0.3, 0.74);
  const Cloud cloud = HalfCylinder(axis, 0.055, 0.3, 3000, 1.4e-3, &rng);
  const EstimatorOptions o = EstimatorOptions::ForMethod(Method::kProposed);
  const Normals::Ptr normals = EstimateNormals(cloud, 30);
  std::vector<Eigen::Vector3f> p, n;
  for (size_t i = 0; i < cloud.size(); ++i) {
    p.push_back(cloud[i].getVector3fMap());
    n.push_back((*normals)[i].getNormalVector3fMap());
  }
  const CylinderFit fit = fast::FitCylinder(p, n, o, 7);
  ASSERT_TRUE(fit.valid);
  const double error_deg =
      RadToDeg(std::acos(std::min(1.0, std::abs(fit.axis_B.dot(axis.normalized())))));
  std::printf("fast: axis error %.4f deg, radius %.4f m, %d inliers\n", error_deg, fit.radius_m,
              fit.inliers);
  EXPECT_LT(error_deg, 0.2);
  EXPECT_NEAR(fit.radius_m, 0.055, 0.003);
  EXPECT_GT(fit.inliers, 2900);  // a 5 cm threshold on 1.4 mm noise takes nearly every point
  // The fitted segment spans the points: 0.3 m long, within the noise.
  EXPECT_NEAR(fit.length_m, 0.3, 0.01);
  const CylinderFit again = fast::FitCylinder(p, n, o, 7);
  EXPECT_EQ(again.axis_B, fit.axis_B);
  EXPECT_EQ(again.radius_m, fit.radius_m);
  // Two points, or normals all NaN: nothing to fit.
  EXPECT_FALSE(fast::FitCylinder({p[0], p[1]}, {n[0], n[1]}, o, 7).valid);
  const std::vector<Eigen::Vector3f> nan(p.size(), Eigen::Vector3f::Constant(std::nanf("")));
  EXPECT_FALSE(fast::FitCylinder(p, nan, o, 7).valid);
}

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

TEST(CropToBox, KeepsExactlyThePointsInside) {
  Cloud cloud;
  cloud.push_back(Point(Eigen::Vector3d(0, 0, 0)));
  cloud.push_back(Point(Eigen::Vector3d(0, 0, -0.69)));  // the floor
  cloud.push_back(Point(Eigen::Vector3d(1.5, 0, 0.2)));
  const Cloud::Ptr kept =
      CropToBox(cloud, Eigen::Vector3d(-1.2, -1.2, -0.65), Eigen::Vector3d(1.2, 1.2, 1.3));
  ASSERT_EQ(kept->size(), 1u);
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

}  // namespace
}  // namespace cylpose::estimator
