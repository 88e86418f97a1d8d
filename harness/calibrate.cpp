#include "harness/calibrate.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/dataset_paths.h"
#include "core/error.h"
#include "core/files.h"
#include "core/units.h"
#include "estimator/dataset.h"
#include "harness/progress.h"
#include "reports/csv.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"

namespace cylpose::harness {
namespace fs = std::filesystem;

std::vector<int> ParseFrameList(const std::string& text, const std::string& field) {
  std::set<int> frames;
  std::stringstream s(text);
  auto number = [&](const std::string& t) {
    if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos) {
      throw InputError(field, "", "'" + t + "' is not a frame number");
    }
    return std::stoi(t);
  };
  for (std::string item; std::getline(s, item, ',');) {
    const size_t dash = item.find('-');
    if (dash == std::string::npos) {
      frames.insert(number(item));
      continue;
    }
    const int from = number(item.substr(0, dash)), to = number(item.substr(dash + 1));
    if (to < from) throw InputError(field, "", "range '" + item + "' runs backwards");
    for (int f = from; f <= to; ++f) frames.insert(f);
  }
  if (frames.empty()) throw InputError(field, "", "names no frames");
  return {frames.begin(), frames.end()};
}

std::vector<estimator::CameraCalibration> CalibrateDataset(const fs::path& dataset_dir,
                                                           const CalibrateOptions& options) {
  const robots::KinematicModel model(robots::ParseUrdfFile(
      options.robot_urdf.empty() ? robots::ShippedUrdfPath("ur5") : options.robot_urdf));
  const estimator::Dataset dataset = estimator::OpenDataset(dataset_dir);
  const DatasetPaths paths(dataset_dir);
  const fs::path joints_csv = options.joints_csv.empty() ? paths.frames_csv() : options.joints_csv;
  if (!fs::exists(joints_csv)) {
    throw InputError(joints_csv.string(), "",
                     "file not found: calibration needs each frame's joint angles (frames.csv's "
                     "truth, or --joints with the controller's readings)");
  }
  const std::map<int, JointDeg> joints = reports::ReadTruth(joints_csv);
  std::vector<int> frames =
      options.frames.empty() ? dataset.frames : ParseFrameList(options.frames, "--frames");
  const std::set<int> present(dataset.frames.begin(), dataset.frames.end());
  std::vector<Observation> observations;
  std::vector<Eigen::VectorXd> q;
  estimator::FrameReader reader(dataset);  // its file buffers kept; each frame its own clouds
  const Progress progress(static_cast<int>(frames.size()));
  for (size_t k = 0; k < frames.size(); ++k) {
    progress.Update(static_cast<int>(k));
    const int f = frames[k];
    if (!present.count(f)) {
      throw InputError(dataset_dir.string(), "--frames",
                       "frame " + std::to_string(f) + " is not in the dataset");
    }
    const auto it = joints.find(f);
    if (it == joints.end()) {
      throw InputError(joints_csv.string(), "frame",
                       "frame " + std::to_string(f) + " has no joint angles");
    }
    Eigen::VectorXd qf(model.num_joints());
    for (int j = 0; j < model.num_joints(); ++j) {
      const double deg = j < kMaxJoints ? it->second[j] : kNaN;
      if (!std::isfinite(deg)) {
        throw InputError(joints_csv.string(), "q" + std::to_string(j + 1) + "_deg",
                         "frame " + std::to_string(f) +
                             ": calibration needs every joint's angle, the column is missing or "
                             "empty");
      }
      qf[j] = DegToRad(deg);
    }
    q.push_back(qf);
    reader.Read(f, &observations.emplace_back());
  }
  progress.Update(static_cast<int>(frames.size()));
  std::vector<estimator::CameraCalibration> result;
  try {
    result = estimator::CalibrateCameras(model, observations, q);
  } catch (const InputError& e) {  // name the dataset's camera as a field of its cameras.json
    throw InputError(paths.cameras_json().string(), "camera '" + e.source() + "'", e.problem());
  }
  // The dataset's cameras.json with the calibrated poses: every other field kept as it was.
  std::ifstream file(paths.cameras_json());
  nlohmann::ordered_json root = nlohmann::ordered_json::parse(file);
  nlohmann::ordered_json& cameras = root.is_array() ? root : root["cameras"];
  for (auto& c : cameras) {
    for (const estimator::CameraCalibration& r : result) {
      if (c["name"] != r.camera) continue;
      std::vector<double> X(16);
      for (int i = 0; i < 16; ++i) X[i] = r.X_BC.matrix()(i / 4, i % 4);
      c["X_BC"] = X;
      nlohmann::ordered_json cal;
      cal["frames"] = r.frames;
      cal["points"] = r.points;
      cal["residual_rms_mm"] = r.residual_rms_mm;
      cal["rotation_deg"] = r.Rotation_deg();
      cal["translation_mm"] = r.Translation_mm();
      cal["sigma_rotation_deg"] = {r.sigma_rotation_deg.x(), r.sigma_rotation_deg.y(),
                                   r.sigma_rotation_deg.z()};
      cal["sigma_translation_mm"] = {r.sigma_translation_mm.x(), r.sigma_translation_mm.y(),
                                     r.sigma_translation_mm.z()};
      c["calibration"] = cal;
    }
  }
  if (!options.out.parent_path().empty()) fs::create_directories(options.out.parent_path());
  WriteFileAtomically(options.out, root.dump(2) + "\n");
  return result;
}

}  // namespace cylpose::harness
