#include "estimator/model_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/error.h"
#include "core/units.h"
#include "estimator/internal/fast_stages.h"
#include "estimator/internal/model_fit_geometry.h"

namespace cylpose::estimator {

using model_fit::FitGeometry;
using model_fit::kJoints;
using model_fit::Residuals;
using model_fit::ThreadWorkspace;
using model_fit::Verdict;
using model_fit::Workspace;
using model_fit::WrapRad;

namespace {

// Chi-square's 99.9 % quantile for 6 per camera degrees of freedom (Wilson and Hilferty's
// approximation: within 1 % for 6 to 60 degrees of freedom).
double ChiSquare999(size_t cameras) {
  const double k = 6.0 * static_cast<double>(cameras), z = 3.090;  // z: 99.9 % of the normal
  const double a = 2 / (9 * k);
  return k * std::pow(1 - a + z * std::sqrt(a), 3);
}

}  // namespace

struct ModelFit::Impl : FitGeometry {
  using FitGeometry::FitGeometry;

  // The whole fit of `points` from q and its verdict. With camera refinement, the cameras'
  // corrections are kept only when significant (a Wald test at 0.1 %); else the rig is taken as
  // calibrated and the joints fitted through it alone, which a frame's 12 extra unknowns would
  // otherwise make about twice as noisy (robustness_base.yaml's perfect rig: q1-q3 MAE 0.048
  // deg against 0.025). The estimate reports the largest correction and the statistic.
  Verdict FitAndJudge(const std::vector<model_fit::FitPoint>& points, const Eigen::VectorXd& q,
                      Workspace* w) const {
    model_fit::FitResult fitted = Fit(points, q, w);
    double rotation_deg = 0, translation_mm = 0;
    for (const model_fit::CameraState& c : w->cameras) {
      rotation_deg = std::max(rotation_deg, RadToDeg(c.xi.head<3>().norm()));
      translation_mm = std::max(translation_mm, 1e3 * c.xi.tail<3>().norm());
    }
    const double chi2 = fitted.camera_chi2;
    // Corrections the stated uncertainty makes implausible (beyond its 99.9 % region): the fit
    // found a wrong posture and rig together, or the rig is worse than stated; either way no
    // measurement.
    double prior_chi2 = 0, sigma_deg = 0, sigma_mm = 0;
    for (const model_fit::CameraState& c : w->cameras) {
      prior_chi2 += c.xi.dot(c.precision * c.xi);
      sigma_deg = std::max(sigma_deg, RadToDeg(c.sigma_rad));
      sigma_mm = std::max(sigma_mm, 1e3 * c.sigma_m);
    }
    if (!w->cameras.empty() && prior_chi2 > ChiSquare999(w->cameras.size())) {
      Verdict rejected;
      rejected.rejected = true;
      rejected.estimate.num_joints = model_fit::kJoints;
      rejected.estimate.camera_rotation_deg = rotation_deg;
      rejected.estimate.camera_translation_mm = translation_mm;
      rejected.estimate.camera_chi2 = chi2;
      char text[200];
      std::snprintf(text, sizeof text,
                    "the cameras' corrections (up to %.2f deg, %.1f mm) lie beyond the stated "
                    "calibration uncertainty (%.2f deg, %.1f mm per camera)",
                    rotation_deg, translation_mm, sigma_deg, sigma_mm);
      rejected.estimate.note = text;
      return rejected;
    }
    // The statistic runs about twice chi-square on calibrated rigs (median 21 for 12 degrees of
    // freedom, where chi-square's is 11.3, on robustness_base.yaml's calibrated 100 frames: the
    // noise model and the pairing are not exact), so the test's quantile is doubled; that set
    // chose the factor, paper_table1 was not looked at. A correction of 0.05 deg / 0.5 mm
    // still gives 700-1,800.
    constexpr double kInflation = 2.0;
    const std::vector<CameraCorrection> corrections = fitted.corrections;
    if (!w->cameras.empty() &&
        !(std::isfinite(chi2) && chi2 > kInflation * ChiSquare999(w->cameras.size()))) {
      // The refined joints are within the last gate of the nominal fit's (the corrections
      // being insignificant), so that gate alone re-fits them through the nominal rig, from
      // the refined fit's pairing.
      w->cameras.clear();
      Unrefine(points, fitted.q_rad, w);
      fitted = Fit(points, fitted.q_rad, w, nullptr, Gates::kLastPaired);
      rotation_deg = translation_mm = 0;
    }
    Verdict verdict = Judge(points, fitted, w);
    if (options().refine_cameras) {
      if (!verdict.rejected) verdict.estimate.camera_corrections = corrections;
      verdict.estimate.camera_rotation_deg = rotation_deg;
      verdict.estimate.camera_translation_mm = translation_mm;
      verdict.estimate.camera_chi2 = chi2;
    }
    return verdict;
  }
};

void ModelFitOptions::Validate(const std::string& source) const {
  start.Validate(source);
  if (start.method == Method::kModelFit) {
    throw InputError(source, "start", "must be original or proposed");
  }
  if (max_points_per_paint < 10) throw InputError(source, "max_points_per_paint", "must be >= 10");
  if (max_unpainted_points < 10) throw InputError(source, "max_unpainted_points", "must be >= 10");
  auto positive = [&](double v, const char* field) {
    if (!(v > 0 && std::isfinite(v))) throw InputError(source, field, "must be finite and > 0");
  };
  positive(huber_sigmas, "huber_sigmas");
  positive(lateral_sigma_rad, "lateral_sigma_rad");
  for (double a : axial_sigma_mm) {
    if (!std::isfinite(a)) throw InputError(source, "axial_sigma_mm", "must be finite");
  }
  positive(informative_m_per_rad, "informative_m_per_rad");
  positive(max_sigma_deg, "max_sigma_deg");
  if (!(static_margin_m >= 0 && std::isfinite(static_margin_m))) {
    throw InputError(source, "static_margin_m", "must be finite and >= 0");
  }
  if (gates_m.empty()) throw InputError(source, "gates_m", "needs at least one gate");
  for (double g : gates_m) positive(g, "gates_m");
  if (max_evaluations < 1) throw InputError(source, "max_evaluations", "must be >= 1");
  if (wrist_steps < 2) throw InputError(source, "wrist_steps", "must be >= 2");
  if (min_informative_points < 1)
    throw InputError(source, "min_informative_points", "must be >= 1");
  positive(max_spread_sigmas, "max_spread_sigmas");
  positive(camera_sigma_deg, "camera_sigma_deg");
  positive(camera_sigma_mm, "camera_sigma_mm");
  if (!(min_paired_fraction >= 0 && min_paired_fraction <= 1)) {
    throw InputError(source, "min_paired_fraction", "must be in [0, 1]");
  }
}

ModelFit::ModelFit(const robots::KinematicModel& model, ModelFitOptions options)
    : impl_(std::make_unique<Impl>(model, std::move(options))) {}
ModelFit::~ModelFit() = default;

void ModelFit::Distances(const std::vector<Eigen::Vector3d>& p_B, const std::vector<int>& visual,
                         const Eigen::VectorXd& q_rad, Eigen::VectorXd* distance_m,
                         Eigen::MatrixXd* jacobian) const {
  impl_->model().CheckJointVector(q_rad);
  for (int v : visual) {
    if (v < 0 || v >= static_cast<int>(impl_->num_visuals())) {
      throw std::invalid_argument("ModelFit::Distances: no visual " + std::to_string(v));
    }
  }
  if (p_B.size() != visual.size()) {
    throw std::invalid_argument("ModelFit::Distances: points and visuals differ in number");
  }
  Residuals r;
  impl_->Distances(p_B, visual, q_rad,
                   jacobian ? model_fit::Derivatives::kJacobian : model_fit::Derivatives::kNone,
                   &r);
  *distance_m =
      Eigen::Map<const Eigen::VectorXd>(r.d.data(), static_cast<Eigen::Index>(r.d.size()));
  if (jacobian) {
    *jacobian = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, kJoints, Eigen::RowMajor>>(
        r.J.data(), static_cast<Eigen::Index>(r.d.size()), kJoints);
  }
}

JointEstimate ModelFit::FitFrom(const Observation& observation,
                                const Eigen::VectorXd& q0_rad) const {
  impl_->model().CheckJointVector(q0_rad);
  const auto start = Clock::now();
  Workspace& w = ThreadWorkspace();
  impl_->Collect(observation, &w);
  JointEstimate out = impl_->FitAndJudge(w.points, q0_rad, &w).estimate;
  out.times.total_ms = MsSince(start);
  return out;
}

JointEstimate ModelFit::Estimate(const Observation& observation) const {
  const auto start = Clock::now();
  // The fit's points first: the start's segmentation takes the returns in the box from them
  // instead of reading the clouds again.
  Workspace& w = ThreadWorkspace();
  impl_->Collect(observation, &w);
  const double collect_ms = MsSince(start);
  EstimatorOptions start_options = impl_->options().start;
  const JointEstimate first = EstimateFromCrop(observation, start_options, &w.crop);
  JointEstimate out;
  out.num_joints = kJoints;
  for (int j = 0; j < kPaperJoints; ++j) {
    if (first.status[j] != JointStatus::kUnmeasurable) continue;
    out.note = "no start: " + std::string(ToString(start_options.method)) + " did not measure q" +
               std::to_string(j + 1) + (first.note.empty() ? "" : " (" + first.note + ")");
  }
  const auto model_start = Clock::now();
  if (out.note.empty()) {
    // q1-q3 are fitted on the painted points first: the wrist's search needs its base where it
    // is (proposed's q1-q3, a degree or so off, put it a centimetre or two away, and the search
    // then explains the wrist's points with q4 and q5 in a minimum of their own).
    // (With camera refinement the anchors too: they fix the cameras while the arm is fitted.)
    w.painted.clear();
    for (size_t i = 0; i < w.points.size(); ++i) {
      if (w.points[i].paint != model_fit::kUnpainted || i + w.num_anchors >= w.points.size()) {
        w.painted.push_back(w.points[i]);
      }
    }
    const std::array<bool, kJoints> arm{true, true, true, false, false, false};
    const std::vector<model_fit::CameraState> nominal = w.cameras;
    // The fit from a start's q1-q3; false when every flip of it was rejected. The start's axes
    // may point the wrong way (proposed orients them by the clusters' centres, which a folded
    // arm confuses): when the fit cannot pair the paint, the start with link 5's axis flipped
    // (q3 + 180), link 3's (q2 + 180, q3 + 180) or both (q2 + 180) is tried.
    // With camera refinement and `register_first`, each start first registers the cameras on
    // the anchors alone (every joint held, the static visuals their only partners): a rig
    // degrees off otherwise meets the arm's coarse fit with all of its error, which the fit
    // then shares between cameras and joints in a wrong minimum (robustness_base on the
    // detailed UR5 at 2 deg / 20 mm: 84 -> 93 % of q1-q3 measured). The anchors leave some of
    // a camera's directions to its prior (a round pedestal's turn about its axis), and in a few
    // frames that registration leads the arm astray where the nominal rig does not: the
    // starts are then tried again without it.
    auto fit_from = [&](const JointEstimate& from, bool register_first) {
      const double flips[4][2] = {{0, 0}, {0, 180}, {180, 180}, {180, 0}};
      for (const auto& flip : flips) {
        Eigen::VectorXd q0 = Eigen::VectorXd::Zero(kJoints);
        for (int j = 0; j < kPaperJoints; ++j) q0[j] = DegToRad(from.q_deg[j]);
        q0[1] = WrapRad(q0[1] + DegToRad(flip[0]));
        q0[2] = WrapRad(q0[2] + DegToRad(flip[1]));
        q0 = impl_->Clamp(q0);
        w.cameras = nominal;  // each start from the nominal rig
        if (register_first && !w.cameras.empty()) {
          const std::array<bool, kJoints> none{};
          impl_->Fit(w.anchors, q0, &w, &none, model_fit::FitGeometry::Gates::kCoarse);
        }
        q0 = impl_->Fit(w.painted, q0, &w, &arm, model_fit::FitGeometry::Gates::kCoarse).q_rad;
        impl_->NearWrist(q0, &w);  // through the cameras as the arm's fit corrected them
        std::array<bool, 2> ambiguous{};
        const Eigen::VectorXd wrist = impl_->ChooseWrist(
            impl_->SearchWrist(w.near, q0, impl_->options().wrist_alternatives), &w, &ambiguous);
        impl_->WithWrist(wrist, &w, &w.with_wrist);
        const Verdict verdict = impl_->FitAndJudge(w.with_wrist, wrist, &w);
        out = verdict.estimate;
        if (verdict.rejected) continue;
        for (int j = 3; j <= 4; ++j) {
          if (!ambiguous[j - 3] || out.status[j] != JointStatus::kMeasured) continue;
          out.status[j] = JointStatus::kUnmeasurable;
          out.q_deg[j] = out.sigma_deg[j] = kNaN;
          out.note += std::string(out.note.empty() ? "" : "; ") + "q" + std::to_string(j + 1) +
                      ": ambiguous, another wrist posture fits the wrist's points as well";
        }
        return true;
      }
      return false;
    };
    // A start without proposed's wall fit (ModelFitOptions::start) is faster and as good in
    // nearly every frame; where every fit from it is rejected, proposed's full start is tried.
    const bool refine = !nominal.empty();
    auto fit_all = [&](const JointEstimate& from) {
      return fit_from(from, refine) || (refine && fit_from(from, false));
    };
    if (!fit_all(first) && !start_options.wall_fit) {
      start_options.wall_fit = true;
      const JointEstimate second = EstimateFromCrop(observation, start_options, &w.crop);
      bool measured = true;
      for (int j = 0; j < kPaperJoints; ++j) {
        measured &= second.status[j] != JointStatus::kUnmeasurable;
      }
      if (measured) fit_all(second);
    }
  }
  out.cluster_points = first.cluster_points;
  out.filtered_points = first.filtered_points;
  out.cylinders = first.cylinders;
  out.times = first.times;
  out.times.model_ms = collect_ms + MsSince(model_start);
  out.times.total_ms = MsSince(start);
  return out;
}

}  // namespace cylpose::estimator
