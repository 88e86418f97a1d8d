#include "reports/summary.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace cylpose::reports {

void MethodResults::Add(const JointDeg& truth, const JointEstimate& e) {
  num_joints = std::max(num_joints, e.num_joints);
  for (int j = 0; j < kMaxJoints; ++j) {
    truth_deg[j].push_back(truth[j]);
    estimate_deg[j].push_back(e.q_deg[j]);
    status[j].push_back(e.status[j]);
  }
  ms.push_back(e.times.total_ms);
  camera_rotation_deg.push_back(e.camera_rotation_deg);
  camera_translation_mm.push_back(e.camera_translation_mm);
}

namespace {

// Joints [first, last) pooled.
ErrorStats Pooled(const MethodResults& r, int first, int last) {
  std::vector<double> truth, estimate;
  std::vector<JointStatus> status;
  for (int j = first; j < last; ++j) {
    truth.insert(truth.end(), r.truth_deg[j].begin(), r.truth_deg[j].end());
    estimate.insert(estimate.end(), r.estimate_deg[j].begin(), r.estimate_deg[j].end());
    status.insert(status.end(), r.status[j].begin(), r.status[j].end());
  }
  return ScoreJoint(truth, estimate, status);
}

double Median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

CorrectionSummary Corrections(const MethodResults& r) {
  CorrectionSummary s;
  std::vector<double> rotation, translation;
  for (size_t i = 0; i < r.camera_rotation_deg.size(); ++i) {
    const double a = r.camera_rotation_deg[i], t = r.camera_translation_mm[i];
    if (!std::isfinite(a) || !std::isfinite(t)) continue;
    ++s.frames;
    bool measured = false;  // a fit rejected whole reports the corrections it refused
    for (int j = 0; j < kMaxJoints; ++j) measured |= r.status[j][i] != JointStatus::kUnmeasurable;
    if (!measured) {
      ++s.refused;
      continue;
    }
    if (a == 0 && t == 0) continue;
    rotation.push_back(a);
    translation.push_back(t);
  }
  s.corrected = static_cast<int>(rotation.size());
  if (!rotation.empty()) {
    s.rotation_deg_median = Median(rotation);
    s.rotation_deg_max = *std::max_element(rotation.begin(), rotation.end());
    s.translation_mm_median = Median(translation);
    s.translation_mm_max = *std::max_element(translation.begin(), translation.end());
  }
  return s;
}

}  // namespace

MethodSummary Summarize(const MethodResults& r) {
  MethodSummary s;
  s.num_joints = r.num_joints;
  for (int j = 0; j < r.num_joints; ++j) {
    s.joints[j] = ScoreJoint(r.truth_deg[j], r.estimate_deg[j], r.status[j]);
  }
  s.all = Pooled(r, 0, kPaperJoints);
  if (r.num_joints > kPaperJoints) s.wrist = Pooled(r, kPaperJoints, r.num_joints);
  if (!r.ms.empty()) {
    const double total = std::accumulate(r.ms.begin(), r.ms.end(), 0.0);
    s.frames = static_cast<int>(r.ms.size());
    s.frames_per_second = total > 0 ? 1000.0 * static_cast<double>(r.ms.size()) / total : kNaN;
    s.ms_per_frame_median = Median(r.ms);
  }
  s.cameras = Corrections(r);
  return s;
}

std::map<std::string, MethodSummary> SummarizeRows(const std::vector<ErrorRow>& rows) {
  std::map<std::string, MethodResults> results;
  for (const ErrorRow& r : rows) results[r.method].Add(r.truth_deg, r.estimate);
  std::map<std::string, MethodSummary> out;
  for (const auto& [name, r] : results) out[name] = Summarize(r);
  return out;
}

}  // namespace cylpose::reports
