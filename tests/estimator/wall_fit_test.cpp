#include "estimator/internal/wall_fit.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/units.h"
#include "tests/support/clouds.h"

namespace cylpose::estimator {
namespace {

using cylpose::testing::AxisErrorDeg;

// A tube of radius r(t) along z, t in [0, length], seen over half its circumference (the side
// facing +x, as one camera sees it), with radial noise.
std::vector<Eigen::Vector3f> HalfTube(double (*radius)(double t), double length, int n,
                                      double noise_m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> along(0, length), angle(-kPi / 2, kPi / 2);
  std::normal_distribution<double> radial(0, noise_m);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < n; ++i) {
    const double t = along(rng), a = angle(rng), r = radius(t) + radial(rng);
    points.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)),
                        static_cast<float>(t));
  }
  return points;
}

// Where RANSAC leaves the axis: right on it, as its best case (the refit must not move a right
// axis), and tilted 2 degrees (it must come back).
CylinderFit Start(double tilt_deg, double radius) {
  CylinderFit fit;
  fit.valid = true;
  fit.axis_B = Eigen::Vector3d(std::sin(DegToRad(tilt_deg)), 0, std::cos(DegToRad(tilt_deg)));
  fit.point_B = Eigen::Vector3d::Zero();
  fit.radius_m = radius;
  fit.length_m = 0.4;
  return fit;
}

// Flared collars (the UR's, 25 % wider over 4 cm at both ends of a 0.4 m tube of 55 mm): a
// least-squares fit over every point within 5 cm, seen from one side, is pulled towards them;
// trimmed to the wall, the axis is the tube's. The noise, 1.5 mm, is Kinect v2's at 1.3 m; the
// axis of 3,000 such points is determined to about 0.05 deg, so 0.1 deg is the bound.
TEST(FitToWall, IgnoresTheCollarsOfATube) {
  auto flared = [](double t) {
    const double collar = 0.04, flare = 0.25 * 0.055;
    const double near = std::max(0.0, 1 - t / collar), far = std::max(0.0, 1 - (0.4 - t) / collar);
    return 0.055 + flare * (near * near + far * far);
  };
  const std::vector<Eigen::Vector3f> points = HalfTube(flared, 0.4, 3000, 0.0015, 1);
  for (double tilt : {0.0, 2.0}) {
    const CylinderFit fit = FitToWall(points, Start(tilt, 0.06));
    ASSERT_TRUE(fit.valid);
    EXPECT_LT(AxisErrorDeg(fit.axis_B, Eigen::Vector3d::UnitZ()), 0.1) << "tilt " << tilt;
    EXPECT_NEAR(fit.radius_m, 0.055, 0.001);
    EXPECT_GT(fit.axis_B.z(), 0);  // the start's sense kept
  }
}

// A forearm-like taper, 47 to 38 mm over 0.3 m: a cylinder fitted to one side of it tilts by
// about the half-angle, atan(0.009 / 0.3) = 1.7 deg; the cone does not.
TEST(FitToWall, FitsATaperAsACone) {
  auto taper = [](double t) { return 0.047 - 0.009 * t / 0.3; };
  const std::vector<Eigen::Vector3f> points = HalfTube(taper, 0.3, 3000, 0.0015, 2);
  const CylinderFit fit = FitToWall(points, Start(0, 0.043));
  EXPECT_LT(AxisErrorDeg(fit.axis_B, Eigen::Vector3d::UnitZ()), 0.15);
  WallFitOptions cylinder;
  cylinder.cone = false;
  EXPECT_GT(
      AxisErrorDeg(FitToWall(points, Start(0, 0.043), cylinder).axis_B, Eigen::Vector3d::UnitZ()),
      1.0);  // the bias the cone removes: the test can tell them apart
}

// A straight tube stays a cylinder (Schwarz's criterion refuses the slope the noise alone
// suggests) and its axis is not moved.
TEST(FitToWall, KeepsAStraightTubeACylinder) {
  auto straight = [](double) { return 0.055; };
  const std::vector<Eigen::Vector3f> points = HalfTube(straight, 0.2, 800, 0.0015, 3);
  const CylinderFit fit = FitToWall(points, Start(0, 0.055));
  EXPECT_LT(AxisErrorDeg(fit.axis_B, Eigen::Vector3d::UnitZ()), 0.3);
  EXPECT_NEAR(fit.radius_m, 0.055, 0.001);
}

// Refine's Levenberg-Marquardt as it was first written (a cost pass per attempt, the normal
// equations in a pass of their own at each iterate): the oracle for the one-pass form.
template <int kN>
Cone TwoPassRefine(Cone m, const std::vector<Eigen::Vector3f>& points,
                   const std::vector<int>& kept) {
  using Vec = Eigen::Matrix<double, kN, 1>;
  const auto cost = [&](const Cone& c) {
    double total = 0;
    for (int i : kept) total += std::pow(c.Residual(points[i]), 2);
    return total;
  };
  double current = cost(m), lambda = 1e-3;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::Vector3d u = m.axis.unitOrthogonal(), v = m.axis.cross(u);
    Eigen::Matrix<double, kN, kN> H = Eigen::Matrix<double, kN, kN>::Zero();
    Vec g = Vec::Zero();
    for (int i : kept) {
      const Eigen::Vector3d q = points[i].cast<double>() - m.point;
      const double t = q.dot(m.axis);
      const Eigen::Vector3d radial = q - t * m.axis;
      const double distance = radial.norm();
      if (distance <= 1e-12) continue;
      const Eigen::Vector3d e = radial / distance;
      Vec J;
      J.template head<5>() << -e.dot(u), -e.dot(v), -t * e.dot(u) - m.slope * q.dot(u),
          -t * e.dot(v) - m.slope * q.dot(v), -1.0;
      if constexpr (kN == 6) J[5] = -t;
      H += J * J.transpose();
      g += J * (distance - (m.radius + m.slope * t));
    }
    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      Eigen::Matrix<double, kN, kN> A = H;
      A.diagonal() *= 1 + lambda;
      const Vec step = A.ldlt().solve(-g);
      if (!step.allFinite()) return m;
      Cone next = m;
      next.point = m.point + step[0] * u + step[1] * v;
      next.axis = (m.axis + step[2] * u + step[3] * v).normalized();
      next.radius = m.radius + step[4];
      if constexpr (kN == 6) next.slope = m.slope + step[5];
      const double c = cost(next);
      if (c < current) {
        const bool converged = current - c < 1e-12 * (1 + current) || step.norm() < 1e-12;
        m = next;
        current = c;
        lambda = std::max(1e-9, lambda / 10);
        improved = true;
        if (converged) return m;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  return m;
}

// A refinement problem: a 0.3 m taper (47 to 38 mm) seen over half its circumference (n points,
// every stride-th kept), from a start tilted `tilt_deg` and a few millimetres off the axis.
struct TaperProblem {
  std::vector<Eigen::Vector3f> points;
  std::vector<int> kept;
  Cone start;
  TaperProblem(int n, int stride, double tilt_deg, std::uint64_t seed) {
    auto taper = [](double t) { return 0.047 - 0.009 * t / 0.3; };
    points = HalfTube(taper, 0.3, n, 0.0015, seed);
    for (int i = 0; i < n; i += stride) kept.push_back(i);
    start.point = Eigen::Vector3d(0.004, -0.003, 0);
    start.axis = Eigen::Vector3d(std::sin(DegToRad(tilt_deg)), 0, std::cos(DegToRad(tilt_deg)));
    start.radius = 0.05;
  }
};

// The one-pass Refine takes the same steps as the two-pass oracle: each point's terms are the
// same, only the order of the sums differs (four lanes of every fourth point), which moves a sum
// of 1,000 terms by about 1e-13 of itself; 1e-9 (m, or relative for the axis) allows for that
// carried through a few steps and the last step taken unconfirmed, while any change of step
// shows as 1e-6 or more.
TEST(Refine, TakesTheStepsOfTheTwoPassForm) {
  const TaperProblem p(2000, 2, 3.0, 4);
  for (bool cone : {false, true}) {
    const Cone ours = Refine(p.start, p.points, p.kept, cone);
    Cone from = p.start;
    if (!cone) from.slope = 0;
    const Cone oracle =
        cone ? TwoPassRefine<6>(from, p.points, p.kept) : TwoPassRefine<5>(from, p.points, p.kept);
    EXPECT_LT((ours.point - oracle.point).norm(), 1e-9) << "cone " << cone;
    EXPECT_LT((ours.axis - oracle.axis).norm(), 1e-9) << "cone " << cone;
    EXPECT_NEAR(ours.radius, oracle.radius, 1e-9) << "cone " << cone;
    EXPECT_NEAR(ours.slope, oracle.slope, 1e-9) << "cone " << cone;
    // The start was off by 3 deg and 5 mm: the oracle itself moved, so the comparison is of a
    // converged fit and not of two copies of the start.
    EXPECT_GT((oracle.point - p.start.point).norm() + (oracle.axis - p.start.axis).norm(), 1e-3);
  }
}

// The pass is built twice, for AVX2 and the baseline (target_clones); the same operations lane
// by lane and the lanes summed in one order, so the same fit bit for bit (EXPECT_EQ). On a CPU
// without AVX2 both are the baseline and the test says so.
TEST(Refine, TheAvx2AndBaselineBuildsAgreeBitForBit) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "no AVX2: one build only";
#endif
  const TaperProblem p(2001, 3, 2.0, 8);  // a kept count that leaves a partial group of four
  for (bool cone : {false, true}) {
    const Cone a = Refine(p.start, p.points, p.kept, cone),
               b = RefineOnBaseline(p.start, p.points, p.kept, cone);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(a.point[k], b.point[k]) << "cone " << cone;
      EXPECT_EQ(a.axis[k], b.axis[k]) << "cone " << cone;
    }
    EXPECT_EQ(a.radius, b.radius) << "cone " << cone;
    EXPECT_EQ(a.slope, b.slope) << "cone " << cone;
    EXPECT_NE(a.point, p.start.point);  // a fit was made, not the start handed back
  }
}

// The histogram's answer is nth_element's, exactly (EXPECT_EQ), for every k of small sets and
// for the median of large ones: spread evenly, crowded into the first bin (a wide bound), with
// ties, and with values just below the bound.
TEST(KthSmallest, IsWhatNthElementFinds) {
  std::mt19937_64 rng(7);
  std::vector<double> scratch;
  const auto check = [&](std::vector<double> values, double bound, size_t k) {
    const double ours = KthSmallest(values, k, bound, &scratch);
    std::nth_element(values.begin(), values.begin() + k, values.end());
    EXPECT_EQ(ours, values[k]) << "k " << k << " of " << values.size();
  };
  std::uniform_real_distribution<double> unit(0, 1);
  for (int n : {1, 2, 3, 10, 57}) {
    std::vector<double> values(n);
    for (double& v : values) v = 0.05 * unit(rng);
    for (int k = 0; k < n; ++k) check(values, 0.05, k);
  }
  std::vector<double> even(5000), crowded(5000), ties(5000), edge(5000);
  for (int i = 0; i < 5000; ++i) {
    even[i] = 0.05 * unit(rng);
    crowded[i] = 1e-6 * unit(rng);
    ties[i] = 0.001 * static_cast<int>(10 * unit(rng));
    edge[i] = std::nextafter(0.05, 0.0) * (1 - 1e-12 * unit(rng));
  }
  for (const std::vector<double>* values : {&even, &crowded, &ties, &edge}) {
    for (size_t k : {size_t{0}, size_t{2500}, size_t{4999}}) check(*values, 0.05, k);
  }
}

// Four points at a time, the residuals are Residual's, bit for bit (EXPECT_EQ): on a tapered,
// tilted cone's noisy points (so that no operation is trivially exact), points on its axis
// (radial 0) and a count that leaves a partial group of four.
TEST(AbsResiduals, AreResidualsMagnitudesOneByOne) {
  Cone m;
  m.point = Eigen::Vector3d(0.013, -0.021, 0.4);
  m.axis = Eigen::Vector3d(0.1, 0.2, 1).normalized();
  m.radius = 0.0551;
  m.slope = -0.0173;
  std::vector<Eigen::Vector3f> points =
      HalfTube([](double t) { return 0.05 + 0.02 * t; }, 0.4, 1003, 0.002, 11);
  for (int i = 0; i < 3; ++i) points.push_back((m.point + 0.1 * i * m.axis).cast<float>());
  std::vector<double> residuals;
  AbsResiduals(m, points, residuals);
  ASSERT_EQ(residuals.size(), points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(residuals[i], std::abs(m.Residual(points[i]))) << i;
  }
}

TEST(FitToWall, ReturnsTheStartWhenTooFewPointsRemain) {
  const std::vector<Eigen::Vector3f> points(5, Eigen::Vector3f(0.05f, 0, 0));
  const CylinderFit start = Start(1, 0.05);
  const CylinderFit fit = FitToWall(points, start);
  EXPECT_EQ(fit.axis_B, start.axis_B);
  CylinderFit invalid;
  EXPECT_FALSE(FitToWall(points, invalid).valid);
}

}  // namespace
}  // namespace cylpose::estimator
