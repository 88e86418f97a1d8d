#pragma once
// Reading the CSV contracts of DESIGN.md section 5 back: truth from frames.csv and estimates
// from estimates.csv (ours or another estimator's), by column name. Errors name the file, the
// line and the column.

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/joint_estimate.h"
#include "core/paper_link.h"

namespace cylpose::reports {

// frame -> (q1 .. q6) truth in degrees, from frames.csv; q4-q6 NaN when their columns are
// missing (a recording that knows only the paper's joints).
std::map<int, JointDeg> ReadTruth(const std::filesystem::path& frames_csv);

// frame -> estimate (q_deg, status, times.total_ms, and sigma_deg where given), from
// estimates.csv. An empty angle must come with status unmeasurable; a number with measured or
// compensated. Columns q4..q6 are optional: present (with a status) for six-joint methods,
// whose num_joints is then 6; a row may leave both of a joint's fields empty (not estimated).
std::map<int, JointEstimate> ReadEstimates(const std::filesystem::path& estimates_csv);

// estimates.csv (DESIGN.md section 5, then each cluster's points after filtering; for a method
// of more joints, then q4..q6's estimate and status, each joint's sigma_deg, and the camera
// refinement's largest rotation and translation and its statistic (empty without); last the
// estimator's note, why a joint is unmeasurable, commas written as semicolons): the header
// line for a method of `num_joints` joints and one frame's row, each without the newline; an
// unmeasurable joint is an empty field.
std::string EstimatesCsvHeader(int num_joints = kPaperJoints);
std::string EstimatesCsvRow(int frame, const JointEstimate& estimate);

// One row of errors.csv: one frame as one method saw it.
using PerLinkFraction = std::array<double, kNumPaperLinks + 1>;
inline PerLinkFraction NoFractions() {
  PerLinkFraction f;
  f.fill(kNaN);
  return f;
}

struct ErrorRow {
  int frame{0};
  std::string method;
  JointDeg truth_deg{};
  JointEstimate estimate;  // num_joints, q_deg, status, sigma_deg and times.total_ms
  int link2_visible_points{0};
  int swept_joint{0};  // the joint the scenario's sweep moves at this frame, 0 outside sweeps
  // Each paper link's visible fraction (frames.csv's link<N>_visible_fraction), by link number;
  // NaN where unknown (index 0, and errors.csv files written before the columns).
  PerLinkFraction visible_fraction = NoFractions();
};

// A row with its numbers rounded as errors.csv writes them (angles to 1e-6 degrees, ms to
// 1e-3), so that a summary of rows read back from errors.csv (a merge of shards) equals the
// summary of the rows as evaluated.
ErrorRow MakeErrorRow(int frame, const std::string& method, const JointDeg& truth,
                      const JointEstimate& estimate, int link2_visible_points, int swept_joint,
                      const PerLinkFraction& visible_fraction = NoFractions());

// errors.csv (DESIGN.md section 5; then q4..q6's truth, estimate and status, empty for methods
// of the paper's three joints; then each joint's sigma_deg; then model_fit's camera refinement,
// as in estimates.csv, empty without; then link1_visible_fraction .. link8_visible_fraction,
// empty where unknown): the header line and one row, each without the newline.
std::string ErrorsCsvHeader();
std::string ErrorsCsvRow(const ErrorRow& row);

// The rows of an errors.csv, in file order.
std::vector<ErrorRow> ReadErrors(const std::filesystem::path& errors_csv);

}  // namespace cylpose::reports
