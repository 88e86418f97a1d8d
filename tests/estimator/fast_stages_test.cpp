// The fast stages on inputs whose answer is known, PCL's stages their oracle.
#include "estimator/internal/fast_stages.h"
#include "estimator/internal/pcl_stages.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "core/units.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"
#include "tests/support/clouds.h"

namespace cylpose::estimator {
namespace {

using testing::HalfCylinder;
using testing::Point;

// The box's candidates hold every return that the exact test (IsReturn, then R p + t in Eigen's
// float order, InBox) finds in the box, including points within an ulp or two of its faces, where
// a transform summed in another order could land either side; and, where the CPU has AVX2 (the
// eight-lane path), no point that is not a return and none more than the margin (1e-5 of the
// coordinates' scale, here 3e-5 m; tested at 1e-4) outside the box. No tolerance on the first
// property: it is what lets Collect test only the candidates.
TEST(BoxCandidateMasks, HoldEveryReturnInTheBoxAndNoFarPoint) {
  const Eigen::Matrix3f R =
      Eigen::AngleAxisf(0.7f, Eigen::Vector3f(0.3f, -0.8f, 0.5f).normalized()).toRotationMatrix();
  const Eigen::Vector3f t(0.2f, -0.1f, 0.8f);  // inside the box: (0, 0, 0) would be in it
  const Eigen::Vector3f lo(-0.5f, -0.6f, 0.0f), hi(0.7f, 0.5f, 1.2f);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> wide(-2.0f, 2.0f), unit(0.0f, 1.0f);
  std::vector<pcl::PointXYZRGB> points;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 40000; ++k) {
    pcl::PointXYZRGB p;
    if (k % 4 == 0) {  // anywhere, most outside the box
      p.getVector3fMap() = Eigen::Vector3f(wide(rng), wide(rng), wide(rng));
    } else {  // on a face, then a few ulps either way: exactly at the test's edge
      Eigen::Vector3f p_B =
          lo + (hi - lo).cwiseProduct(Eigen::Vector3f(unit(rng), unit(rng), unit(rng)));
      const int axis = k % 3;
      p_B[axis] = (k / 3) % 2 ? lo[axis] : hi[axis];
      for (int step = static_cast<int>(rng() % 5); step > 0; --step) {
        p_B[axis] = std::nextafter(p_B[axis], rng() % 2 ? inf : -inf);
      }
      p.getVector3fMap() = R.transpose() * (p_B - t);
    }
    if (k % 97 == 0) p.x = nan;
    if (k % 89 == 0) p.z = -inf;
    if (k % 83 == 0) p.getVector3fMap().setZero();
    points.push_back(p);
  }
  const size_t groups = points.size() / 8;
  std::vector<std::uint8_t> masks(groups);
  fast::BoxCandidateMasks(reinterpret_cast<const float*>(points.data()), 8, groups, R, t, lo, hi,
                          masks.data());
#if defined(__x86_64__) && defined(__GNUC__)
  const bool eight_lanes = __builtin_cpu_supports("avx2");
#else
  const bool eight_lanes = false;
#endif
  const Eigen::Vector3f far(1e-4f, 1e-4f, 1e-4f);
  int inside = 0, candidates = 0;
  for (size_t i = 0; i < 8 * groups; ++i) {
    const pcl::PointXYZRGB& p = points[i];
    const bool candidate = (masks[i / 8] >> (i % 8)) & 1;
    candidates += candidate;
    const bool is_return = IsReturn(p);
    const Eigen::Vector3f p_B = R * p.getVector3fMap() + t;
    if (is_return && InBox(p_B, lo, hi)) {
      ++inside;
      ASSERT_TRUE(candidate) << "point " << i << " at " << p_B.transpose();
    } else if (eight_lanes && candidate) {
      ASSERT_TRUE(is_return) << "point " << i;
      ASSERT_TRUE(InBox(p_B, lo - far, hi + far)) << "point " << i << " at " << p_B.transpose();
    }
  }
  // Not an empty test: about half of the points on the faces are inside (rounded either way).
  EXPECT_GT(inside, 10000);
  EXPECT_LT(inside, 30000);
  if (eight_lanes) {
    EXPECT_LT(candidates, 31000);
  }
}

// The prefilter stands for the double comparisons it replaces on every (max, spread) a pixel
// can have, and never rejects a colour ClassifyColour would take: every one of the 2^24 colours
// (exhaustive, so no tolerance), for the default thresholds and three others.
TEST(ColourPrefilter, RejectsExactlyTheDarkAndUnsaturatedOfEveryColour) {
  ColourThresholds other, strict, half;
  other.min_value = 0.3;
  other.min_saturation = 0.55;
  strict.min_value = 0.999;
  strict.min_saturation = 1.0;
  half.min_saturation = 0.5;  // bounds within the margin of whole spreads, at every even max
  for (const ColourThresholds& t : {ColourThresholds{}, other, strict, half}) {
    const fast::ColourPrefilter prefilter(t);
    for (int max = 0; max < 256; ++max) {
      for (int min = 0; min <= max; ++min) {
        const bool doubles =
            max < t.min_value * 255 - 1e-6 || max - min < t.min_saturation * max - 1e-6;
        ASSERT_EQ(prefilter.Rejects(max, min, min), doubles) << max << " " << min;
      }
    }
    long rejected = 0;
    for (int c = 0; c < (1 << 24); ++c) {
      const std::uint8_t r = c >> 16, g = (c >> 8) & 255, b = c & 255;
      if (!prefilter.Rejects(r, g, b)) continue;
      ++rejected;
      ASSERT_EQ(ClassifyColour(r, g, b, t), Paint::kNone)
          << int(r) << " " << int(g) << " " << int(b);
    }
    EXPECT_GT(rejected, 1 << 21);  // not an empty test: the defaults reject a quarter (4.17 M)
    // Eight at a time (the AVX2 path on this machine), every colour, packed as PCL packs rgba
    // and strided as in a cloud of PointXYZRGB (eight words a point; the alpha byte set, as
    // PCL sets it, which the test must ignore).
    constexpr int kGroups = 64;
    std::vector<std::uint32_t> packed(8 * 8 * kGroups);
    std::array<std::uint8_t, kGroups> masks{};
    for (int c = 0; c < (1 << 24); c += 8 * kGroups) {
      for (int j = 0; j < 8 * kGroups; ++j) {
        packed[8 * j] = 0xff000000u | static_cast<std::uint32_t>(c + j);
      }
      prefilter.PassingMasks(packed.data(), 8, kGroups, masks.data());
      for (int group = 0; group < kGroups; ++group) {
        unsigned expected = 0;
        for (int j = 0; j < 8; ++j) {
          const int colour = c + 8 * group + j;
          expected |= static_cast<unsigned>(
                          !prefilter.Rejects(colour >> 16, (colour >> 8) & 255, colour & 255))
                      << j;
        }
        ASSERT_EQ(masks[group], expected) << "colours from " << c + 8 * group;
      }
    }
  }
}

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

// Four at a time, each lane stopping where the one-by-one iteration stops: the same vectors, bit
// for bit (EXPECT_EQ, no tolerance), over well-separated, coincident, zero and tiny spectra and a
// count that leaves a partial group of four.
TEST(SmallestEigenvectors, AreSmallestEigenvectorsOneByOne) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::vector<Eigen::Matrix3d> covariances;
  for (int trial = 0; trial < 1001; ++trial) {
    const Eigen::Matrix3d R = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng))
                                  .normalized()
                                  .toRotationMatrix();
    const double scale = std::pow(10.0, -8 + 8 * (unit(rng) + 1) / 2);
    double l0 = scale * (unit(rng) + 1) / 4, l1 = scale * (0.5 + (unit(rng) + 1) / 4), l2 = scale;
    if (trial % 7 == 0) l0 = 0;    // a plane without noise
    if (trial % 11 == 0) l0 = l1;  // coincident: Eigen's solver decides
    if (trial % 13 == 0) l0 = l1 = l2 = 0;
    covariances.push_back(R * Eigen::Vector3d(l0, l1, l2).asDiagonal() * R.transpose());
  }
  std::vector<Eigen::Vector3d> batched;
  fast::SmallestEigenvectors(covariances, batched);
  ASSERT_EQ(batched.size(), covariances.size());
  for (size_t i = 0; i < covariances.size(); ++i) {
    const Eigen::Vector3d one = fast::SmallestEigenvector(covariances[i]);
    for (int k = 0; k < 3; ++k) {
      if (std::isnan(one[k])) {
        EXPECT_TRUE(std::isnan(batched[i][k])) << i;
      } else {
        EXPECT_EQ(batched[i][k], one[k]) << i;
      }
    }
  }
}

// Four windows at a time, the Eigen expression's bits (EXPECT_EQ, no tolerance): windows of 3
// to 49 points around centres 0.1 to 3 m away (where the difference of second / m and mean mean'
// cancels most of their digits), and a count that leaves a partial group of four.
TEST(Covariances, AreEigensCovariancesWindowByWindow) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::vector<double> sums;
  const int n = 1003;
  for (int w = 0; w < n; ++w) {
    const Eigen::Vector3d centre = (0.1 + 2.9 * (unit(rng) + 1) / 2) * Eigen::Vector3d::Random();
    const int count = 3 + w % 47;
    double sum[fast::kWindowSums] = {};
    for (int k = 0; k < count; ++k) {
      const Eigen::Vector3d p = centre + 0.01 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
      fast::AddToWindowSums(p, sum);
    }
    sums.insert(sums.end(), sum, sum + fast::kWindowSums);
  }
  std::vector<Eigen::Matrix3d> batched(n);
  fast::root_kernels::Covariances(sums.data(), n, batched.data());
  for (int w = 0; w < n; ++w) {
    const double* s = &sums[static_cast<size_t>(w) * fast::kWindowSums];
    const double m = s[0];
    const Eigen::Vector3d mean(s[1] / m, s[2] / m, s[3] / m);
    Eigen::Matrix3d second;
    second << s[4], s[5], s[6], s[5], s[7], s[8], s[6], s[8], s[9];
    const Eigen::Matrix3d expected = second / m - mean * mean.transpose();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) EXPECT_EQ(batched[w](r, c), expected(r, c)) << w;
    }
  }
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

// The points of each cluster of more than k points that the rule written out plainly keeps:
// each point's k nearest cluster neighbours in its image (pixel offsets within 6 pixels, nearest
// first, ties in raster order), their distances summed one after another in float, the mean, and
// the cluster's mean + alpha standard deviations over those means in double. Checked against
// RemoveOutliers' (ASSERT_EQ on each kept point); returns how many points the rule dropped.
int ExpectThePlainRulesPoints(const Observation& observation, const EstimatorOptions& o) {
  std::vector<std::pair<int, int>> offsets;  // (du, dv), nearest first, ties in raster order
  for (int dv = -6; dv <= 6; ++dv) {
    for (int du = -6; du <= 6; ++du) {
      if (du * du + dv * dv <= 36 && (du != 0 || dv != 0)) offsets.emplace_back(du, dv);
    }
  }
  std::stable_sort(offsets.begin(), offsets.end(), [](const auto& a, const auto& b) {
    return a.first * a.first + a.second * a.second < b.first * b.first + b.second * b.second;
  });
  int dropped = 0;
  for (int c = 0; c < 3; ++c) {
    fast::Stages stages;
    stages.Segment(observation, o);
    const std::vector<Eigen::Vector3f> p = stages.points(c);
    const std::vector<int> view = stages.views(c), pixel = stages.pixels(c);
    const int n = static_cast<int>(p.size());
    if (n <= o.outlier_k) continue;         // the filter keeps such a cluster whole
    std::map<std::pair<int, int>, int> at;  // (view, pixel) -> point
    for (int i = 0; i < n; ++i) at[{view[i], pixel[i]}] = i;
    std::vector<float> mean(n);
    double sum = 0, sum_sq = 0;
    int finite = 0;
    for (int i = 0; i < n; ++i) {
      const pcl::PointCloud<pcl::PointXYZRGB>& cloud = *observation.views[view[i]].cloud;
      const int W = static_cast<int>(cloud.width), H = static_cast<int>(cloud.height);
      const int u = pixel[i] % W, v = pixel[i] / W;
      float total = 0;
      int found = 0;
      for (const auto& [du, dv] : offsets) {
        if (found == o.outlier_k) break;
        if (u + du < 0 || v + dv < 0 || u + du >= W || v + dv >= H) continue;
        const auto it = at.find({view[i], (v + dv) * W + u + du});
        if (it == at.end()) continue;
        total += (p[it->second] - p[i]).norm();
        ++found;
      }
      mean[i] = found > 0 ? total / found : std::numeric_limits<float>::infinity();
      if (found > 0) sum += mean[i], sum_sq += static_cast<double>(mean[i]) * mean[i], ++finite;
    }
    const double threshold =
        sum / finite +
        o.outlier_alpha * std::sqrt(std::max(0.0, (sum_sq - sum * sum / finite) / (finite - 1)));
    std::vector<Eigen::Vector3f> expected;
    for (int i = 0; i < n; ++i) {
      if (mean[i] <= threshold) expected.push_back(p[i]);
    }
    stages.RemoveOutliers(c, o);
    EXPECT_EQ(stages.points(c).size(), expected.size()) << "cluster " << c;
    for (size_t i = 0; i < std::min(expected.size(), stages.points(c).size()); ++i) {
      EXPECT_EQ(stages.points(c)[i], expected[i]) << "cluster " << c << " point " << i;
      if (stages.points(c)[i] != expected[i]) break;
    }
    dropped += n - static_cast<int>(expected.size());
  }
  return dropped;
}

// The filter keeps exactly the points the plain rule keeps, on a noisy frame whose clusters have
// flying pixels and edges to drop. It fails when a point's mean is taken over k rather than over
// the neighbours it has. (An ulp's change in the means, from summing in another order, moves no
// point across the threshold on this frame: the datasets' errors.csv, identical before and after,
// is the check of the order.)
TEST(FastStages, RemoveOutliersKeepsWhatThePlainRuleKeeps) {
  const robots::KinematicModel robot(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  simulator::Simulator sim(robot, simulator::PaperRig(simulator::KinectV2Sensor()),
                           simulator::SimulatorOptions{});
  Eigen::VectorXd q(6);
  q << DegToRad(30), DegToRad(-70), DegToRad(40), DegToRad(-90), 0, 0;
  const simulator::RenderedFrame frame = sim.Render(3, q);
  const EstimatorOptions o = EstimatorOptions::ForMethod(Method::kProposed);
  for (int c = 0; c < 3; ++c) {
    fast::Stages stages;
    stages.Segment(frame.observation, o);
    ASSERT_GT(stages.num_points(c), 4 * o.outlier_k) << "cluster " << c;
  }
  // The frame exercises the rule: some points are outliers.
  EXPECT_GT(ExpectThePlainRulesPoints(frame.observation, o), 0);
}

// The same where the points' spirals leave the image (within 6 pixels of its edges) and where
// dropouts break a row's consecutive pixels: a small red patch that fills its image, with noise,
// holes and flying pixels. Most of its points are in the image's border; the pass takes those one
// by one and the rows' runs eight at a time, and both must be the rule's.
TEST(FastStages, RemoveOutliersKeepsWhatThePlainRuleKeepsAtTheImagesEdges) {
  constexpr int W = 40, H = 30;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0, 0.002);
  std::uniform_real_distribution<double> unit(0, 1);
  auto cloud = std::make_shared<CloudXYZRGB>();
  cloud->width = W;
  cloud->height = H;
  cloud->is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const double roll = unit(rng);
      Eigen::Vector3d p((u - W / 2) * 0.004, (v - H / 2) * 0.004, 0.8 + noise(rng));
      if (roll < 0.05) p.z() += 0.05 + 0.1 * unit(rng);  // a flying pixel
      pcl::PointXYZRGB point = Point(p);
      if (roll > 0.9) point.x = point.y = point.z = nan;  // a dropout
      cloud->push_back(point);
    }
  }
  Observation observation;
  observation.views.emplace_back();
  observation.views.back().cloud = cloud;
  const EstimatorOptions o = EstimatorOptions::ForMethod(Method::kProposed);
  fast::Stages stages;
  stages.Segment(observation, o);
  int largest = 0;
  for (int c = 0; c < 3; ++c) largest = std::max(largest, stages.num_points(c));
  ASSERT_GT(largest, W * H / 2);                            // the patch is one cluster
  EXPECT_GT(ExpectThePlainRulesPoints(observation, o), 0);  // the flying pixels at least
}

}  // namespace
}  // namespace cylpose::estimator
