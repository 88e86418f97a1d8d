// The rig tracker (estimator/rig_tracker.h) on synthetic evidence: frames whose fits see the
// true rig's offset through a known information must move the tracked rig onto the true one,
// shrink its covariance, and widen it again after frames that found nothing.
#include "estimator/rig_tracker.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/units.h"

namespace cylpose::estimator {
namespace {

using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

Eigen::Isometry3d Pose(double x, double y, double z, const Eigen::Vector3d& axis, double deg) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(DegToRad(deg), axis.normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// The correction (rotation vector, centre shift) that takes `from` onto `to` about from's
// centre.
Vector6 Offset(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to) {
  const Eigen::AngleAxisd a(to.linear() * from.linear().transpose());
  Vector6 xi;
  xi.head<3>() = a.angle() * a.axis();
  xi.tail<3>() = to.translation() - from.translation();
  return xi;
}

Observation TwoViews(const std::vector<Eigen::Isometry3d>& X_BC) {
  Observation o;
  for (const Eigen::Isometry3d& X : X_BC) {
    View v;
    v.X_BC = X;
    o.views.push_back(v);
  }
  return o;
}

// What a refined fit reports when its points determine the offset exactly with information
// `data` and it was given the prior the view carries: the posterior mean and covariance.
JointEstimate Fitted(const Observation& o, const std::vector<Eigen::Isometry3d>& truth,
                     const Matrix6& data) {
  JointEstimate e;
  e.num_joints = 6;
  e.camera_rotation_deg = e.camera_translation_mm = 0;  // the Wald test kept the nominal rig
  for (size_t c = 0; c < o.views.size(); ++c) {
    const Matrix6 posterior = (o.views[c].X_BC_covariance.inverse() + data).inverse();
    CameraCorrection k;
    k.covariance = posterior;
    k.xi = posterior * data * Offset(o.views[c].X_BC, truth[c]);
    e.camera_corrections.push_back(k);
  }
  return e;
}

TEST(RigTracker, ConvergesOntoTheTrueRigAndTightensItsPrior) {
  const std::vector<Eigen::Isometry3d> stated = {Pose(0, -1.55, 0.63, {1, 0, 0}, 90),
                                                 Pose(1.5, 0.2, 0.7, {0, 1, 0}, -80)};
  // 1.5 deg and 25 mm off, about axes the views see differently.
  const std::vector<Eigen::Isometry3d> truth = {
      Pose(0.02, 0.01, -0.015, {0.3, 1, 0.2}, 1.5) * stated[0],
      Pose(-0.01, 0.02, 0.01, {1, -0.4, 0.5}, -1.2) * stated[1]};
  RigTrackerOptions options;
  RigTracker tracker(stated, options);
  // A frame's fit: 0.05 deg and 0.5 mm of sigma per direction, about what one model_fit frame
  // determines.
  Vector6 d;
  d << 1 / std::pow(DegToRad(0.05), 2), 1 / std::pow(DegToRad(0.05), 2),
      1 / std::pow(DegToRad(0.05), 2), 1 / std::pow(5e-4, 2), 1 / std::pow(5e-4, 2),
      1 / std::pow(5e-4, 2);
  const Matrix6 data = d.asDiagonal();
  double first_sigma = 0;
  for (int frame = 0; frame < 40; ++frame) {
    Observation o = TwoViews(stated);
    tracker.Prepare(&o);
    if (frame == 1) first_sigma = std::sqrt(o.views[0].X_BC_covariance(0, 0));
    JointEstimate e = Fitted(o, truth, data);
    tracker.Update(&e);
  }
  Observation o = TwoViews(stated);
  tracker.Prepare(&o);
  for (size_t c = 0; c < stated.size(); ++c) {
    // Noise-free evidence: the first frame takes the rig 100/101 of the way (its information
    // against the stated 1 deg / 10 mm), and the filter's mean halves, thirds... what is
    // left: 1.5 deg / 101 / 40 = 4e-4 deg and 25 mm / 101 / 40 = 6e-3 mm after 40 frames;
    // twice that allowed, far below the 0.05 deg / 0.5 mm one frame resolves.
    const Vector6 left = Offset(o.views[c].X_BC, truth[c]);
    EXPECT_LT(RadToDeg(left.head<3>().norm()), 1e-3) << c;
    EXPECT_LT(1e3 * left.tail<3>().norm(), 1.5e-2) << c;
  }
  // 40 frames, each worth a quarter of its information (information_divisor 4): the sigma
  // falls as 0.05 deg * sqrt(4 / n), 0.016 deg after 40 frames; after the first, 0.1 deg.
  const double sigma_deg = RadToDeg(std::sqrt(o.views[0].X_BC_covariance(0, 0)));
  EXPECT_NEAR(sigma_deg, 0.05 * std::sqrt(4.0 / 40), 0.002);
  EXPECT_GT(RadToDeg(first_sigma), 2 * sigma_deg);
  EXPECT_EQ(tracker.resets(), 0);
}

TEST(RigTracker, ReportsTheTotalCorrectionOfTheRigAFrameWasMeasuredThrough) {
  const std::vector<Eigen::Isometry3d> stated = {Pose(0, -1.5, 0.6, {1, 0, 0}, 90)};
  RigTracker tracker(stated, RigTrackerOptions{});
  Observation o = TwoViews(stated);
  tracker.Prepare(&o);
  JointEstimate e;
  e.num_joints = 6;
  CameraCorrection k;
  k.xi << DegToRad(0.8), 0, 0, 0.003, 0.004, 0;  // kept: 0.8 deg and a 5 mm centre shift
  k.covariance = Matrix6::Identity() * 1e-8;
  e.camera_corrections = {k};
  e.camera_rotation_deg = 0.8;
  e.camera_translation_mm = 5;
  tracker.Update(&e);
  EXPECT_NEAR(e.camera_rotation_deg, 0.8, 1e-9);
  EXPECT_NEAR(e.camera_translation_mm, 5.0, 1e-9);
}

TEST(RigTracker, WidensAgainAfterFramesWithoutACorrection) {
  const std::vector<Eigen::Isometry3d> stated = {Pose(0, -1.5, 0.6, {1, 0, 0}, 90)};
  RigTrackerOptions options;
  options.reset_after = 3;
  RigTracker tracker(stated, options);
  Observation o = TwoViews(stated);
  tracker.Prepare(&o);
  JointEstimate fitted;
  CameraCorrection k;
  k.covariance = Matrix6::Identity() * 1e-10;  // a very confident frame
  fitted.camera_corrections = {k};
  fitted.camera_rotation_deg = fitted.camera_translation_mm = 0;
  tracker.Update(&fitted);
  const double tight = tracker.covariances()[0](0, 0);
  const double stated_variance = std::pow(DegToRad(options.rotation_deg), 2);
  EXPECT_LT(tight, 1e-3 * stated_variance);
  for (int miss = 0; miss < 3; ++miss) {
    tracker.Prepare(&o);
    JointEstimate refused;  // a fit rejected whole: no corrections
    tracker.Update(&refused);
    if (miss < 2) {
      EXPECT_LT(tracker.covariances()[0](0, 0), 1e-2 * stated_variance);
    }
  }
  EXPECT_EQ(tracker.resets(), 1);
  EXPECT_DOUBLE_EQ(tracker.covariances()[0](0, 0), stated_variance);
}

TEST(RigTracker, RefusesAnotherRigAndBadOptions) {
  RigTracker tracker({Eigen::Isometry3d::Identity()}, RigTrackerOptions{});
  Observation two = TwoViews({Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()});
  EXPECT_THROW(tracker.Prepare(&two), std::invalid_argument);
  RigTrackerOptions bad;
  bad.information_divisor = 0.5;
  EXPECT_THROW(bad.Validate("t"), InputError);
  bad = RigTrackerOptions{};
  bad.drift_mm_per_frame = std::nan("");
  EXPECT_THROW(bad.Validate("t"), InputError);
}

}  // namespace
}  // namespace cylpose::estimator
