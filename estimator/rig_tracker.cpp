#include "estimator/rig_tracker.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "core/error.h"
#include "core/units.h"
#include "estimator/internal/camera_fit.h"

namespace cylpose::estimator {
namespace {

using Matrix6 = Eigen::Matrix<double, 6, 6>;

Matrix6 Diagonal(double rotation_rad, double translation_m) {
  Eigen::Matrix<double, 6, 1> d;
  d << rotation_rad * rotation_rad, rotation_rad * rotation_rad, rotation_rad * rotation_rad,
      translation_m * translation_m, translation_m * translation_m, translation_m * translation_m;
  return d.asDiagonal();
}

// The symmetric part of m.
Matrix6 Symmetric(const Matrix6& m) { return (m + m.transpose()) / 2; }
// The symmetric part of m with its negative eigenvalues set to zero: the nearest positive
// semi-definite matrix, for a difference of informations that noise or rounding made
// indefinite.
Matrix6 ClipNegative(const Matrix6& m) {
  const Eigen::SelfAdjointEigenSolver<Matrix6> eig(Symmetric(m));
  return eig.eigenvectors() * eig.eigenvalues().cwiseMax(0).asDiagonal() *
         eig.eigenvectors().transpose();
}

}  // namespace

CorrectionSize SizeOf(const Eigen::Isometry3d& correction, const Eigen::Isometry3d& stated_X_BC) {
  const Eigen::Vector3d e = stated_X_BC.translation();
  return {RadToDeg(Eigen::AngleAxisd(correction.linear()).angle()),
          1e3 * (correction * e - e).norm()};
}

void RigTrackerOptions::Validate(const std::string& source) const {
  auto positive = [&](double v, const char* field) {
    if (!(v > 0 && std::isfinite(v))) throw InputError(source, field, "must be finite and > 0");
  };
  positive(rotation_deg, "rotation_deg");
  positive(translation_mm, "translation_mm");
  positive(drift_deg_per_frame, "drift_deg_per_frame");
  positive(drift_mm_per_frame, "drift_mm_per_frame");
  if (!(information_divisor >= 1 && std::isfinite(information_divisor))) {
    throw InputError(source, "information_divisor", "must be finite and >= 1");
  }
  if (reset_after < 1) throw InputError(source, "reset_after", "must be >= 1");
}

RigTracker::RigTracker(const std::vector<Eigen::Isometry3d>& stated_X_BC, RigTrackerOptions options)
    : options_(options), stated_(stated_X_BC) {
  options_.Validate("rig tracker");
  initial_ = Diagonal(DegToRad(options_.rotation_deg), 1e-3 * options_.translation_mm);
  drift_ = Diagonal(DegToRad(options_.drift_deg_per_frame), 1e-3 * options_.drift_mm_per_frame);
  correction_.assign(stated_.size(), Eigen::Isometry3d::Identity());
  covariance_.assign(stated_.size(), initial_);
}

void RigTracker::Prepare(Observation* observation) {
  if (observation->views.size() != stated_.size()) {
    throw std::invalid_argument("RigTracker: " + std::to_string(observation->views.size()) +
                                " views, tracking " + std::to_string(stated_.size()));
  }
  for (size_t c = 0; c < stated_.size(); ++c) {
    covariance_[c] += drift_;
    View& view = observation->views[c];
    view.X_BC = correction_[c] * stated_[c];
    view.X_BC_covariance = covariance_[c];
  }
}

void RigTracker::Update(JointEstimate* estimate) {
  const std::vector<CameraCorrection>& found = estimate->camera_corrections;
  const bool fused = found.size() == stated_.size();
  const bool kept = estimate->camera_rotation_deg > 0 || estimate->camera_translation_mm > 0;
  double rotation_deg = 0, translation_mm = 0;
  for (size_t c = 0; c < stated_.size(); ++c) {
    const Eigen::Vector3d e = (correction_[c] * stated_[c]).translation();
    // The rig this frame was measured through, relative to the stated one.
    const Eigen::Isometry3d used =
        fused && kept ? model_fit::IncrementAbout(found[c].xi, e) * correction_[c] : correction_[c];
    const CorrectionSize size = SizeOf(used, stated_[c]);
    rotation_deg = std::max(rotation_deg, size.rotation_deg);
    translation_mm = std::max(translation_mm, size.shift_mm);
    if (!fused) continue;
    // The fit's posterior information less the prior's is the frame's own evidence; the
    // prior's mean is the tracked correction (increment 0), so the information-weighted
    // increment is S^-1 xi / divisor over the fused information.
    const Matrix6 prior_information = covariance_[c].inverse();
    const Matrix6 posterior_information = Symmetric(found[c].covariance.inverse());
    const Matrix6 evidence =
        ClipNegative(posterior_information - prior_information) / options_.information_divisor;
    const Matrix6 information = Symmetric(prior_information + evidence);
    const Eigen::Matrix<double, 6, 1> delta =
        information.ldlt().solve(posterior_information * found[c].xi) /
        options_.information_divisor;
    if (!delta.allFinite() || !found[c].covariance.allFinite()) continue;
    correction_[c] = model_fit::IncrementAbout(delta, e) * correction_[c];
    covariance_[c] = Symmetric(information.inverse());
  }
  if (!std::isnan(estimate->camera_rotation_deg)) {
    estimate->camera_rotation_deg = rotation_deg;
    estimate->camera_translation_mm = translation_mm;
  }
  misses_ = fused ? 0 : misses_ + 1;
  if (misses_ >= options_.reset_after) {
    for (Matrix6& P : covariance_) P = initial_;
    misses_ = 0;
    ++resets_;
  }
}

}  // namespace cylpose::estimator
