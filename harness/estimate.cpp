#include "harness/estimate.h"

#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "core/dataset_paths.h"
#include "core/error.h"
#include "core/files.h"
#include "estimator/dataset.h"
#include "estimator/rig_tracker.h"
#include "harness/progress.h"
#include "reports/csv.h"
#include "reports/summary.h"
#include "reports/summary_json.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"

namespace cylpose::harness {

EstimateOutcome EstimateDataset(const std::filesystem::path& dataset_dir,
                                const EstimateOptions& options) {
  // model_fit fits the robot; the paper's methods take its dimensions (crop box, radii, where
  // its joints can put the links) from it: the given one, else the shipped UR5, as evaluate does.
  const auto model = std::make_unique<robots::KinematicModel>(robots::ParseUrdfFile(
      options.robot_urdf.empty() ? robots::ShippedUrdfPath("ur5") : options.robot_urdf));
  const estimator::MethodEstimator estimator(options.method, options.implementation, model.get(),
                                             "--camera-sigma", options.cameras);
  const estimator::Dataset dataset = estimator::OpenDataset(dataset_dir, options.cameras_json);
  std::unique_ptr<estimator::RigTracker> tracker;
  if (options.track_cameras) {
    if (options.method != estimator::Method::kModelFit || !options.cameras.refine) {
      throw InputError("--track-cameras", "", "needs --method model_fit with camera refinement");
    }
    estimator::RigTrackerOptions t;
    t.rotation_deg = options.cameras.rotation_deg;
    t.translation_mm = options.cameras.translation_mm;
    std::vector<Eigen::Isometry3d> stated;
    for (const auto& camera : dataset.cameras) stated.push_back(camera.X_BC);
    tracker = std::make_unique<estimator::RigTracker>(stated, t);
  }
  std::ostringstream csv;
  csv << reports::EstimatesCsvHeader(estimator::NumJoints(options.method)) << "\n";
  EstimateOutcome out;
  out.frames = static_cast<int>(dataset.frames.size());
  int done = 0;
  const Progress progress(out.frames);
  estimator::FrameReader reader(dataset);
  Observation observation;  // its clouds read into again, frame after frame
  for (int frame : dataset.frames) {
    progress.Update(done++);
    try {
      reader.Read(frame, &observation);
    } catch (const InputError& error) {
      if (!options.skip_bad_frames) throw;
      std::cerr << error.what() << " (frame " << frame << " skipped)\n";
      ++out.skipped;
      continue;
    }
    if (tracker) tracker->Prepare(&observation);
    JointEstimate estimate = estimator.Estimate(observation);
    if (tracker) tracker->Update(&estimate);
    csv << reports::EstimatesCsvRow(frame, estimate) << "\n";
  }
  progress.Update(done);
  if (tracker) {
    for (size_t c = 0; c < dataset.cameras.size(); ++c) {
      const estimator::CorrectionSize size = tracker->TrackedSize(c);
      out.tracked_rotation_deg.push_back(size.rotation_deg);
      out.tracked_translation_mm.push_back(size.shift_mm);
    }
    out.tracker_resets = tracker->resets();
  }
  WriteFileAtomically(options.out, csv.str());
  return out;
}

std::string ScoreEstimates(const std::filesystem::path& dataset_dir,
                           const std::filesystem::path& estimates_csv, const std::string& method) {
  const auto truth = reports::ReadTruth(DatasetPaths(dataset_dir).frames_csv());
  const auto estimates = reports::ReadEstimates(estimates_csv);
  for (const auto& [frame, e] : estimates) {
    if (!truth.count(frame)) {
      throw InputError(estimates_csv.string(), "frame",
                       "frame " + std::to_string(frame) + " has no truth in frames.csv");
    }
  }
  reports::MethodResults results;
  for (const auto& [frame, t] : truth) {
    const auto it = estimates.find(frame);
    results.Add(t, it != estimates.end() ? it->second : JointEstimate{});
  }
  return reports::SummaryJson(dataset_dir.filename().string(), static_cast<int>(truth.size()),
                              {{method, reports::Summarize(results)}}, {});
}

}  // namespace cylpose::harness
