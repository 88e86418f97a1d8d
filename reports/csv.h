#pragma once
// Reading the CSV contracts of DESIGN.md section 5 back: truth from frames.csv and estimates
// from estimates.csv (ours or another estimator's), by column name. Errors name the file, the
// line and the column.

#include <array>
#include <filesystem>
#include <map>

#include "core/joint_estimate.h"

namespace cylpose::reports {

// frame -> (q1, q2, q3) truth in degrees, from frames.csv.
std::map<int, std::array<double, 3>> ReadTruth(const std::filesystem::path& frames_csv);

// frame -> estimate (q_deg, status, times.total_ms), from estimates.csv. An empty angle must
// come with status unmeasurable; a number with measured or compensated.
std::map<int, JointEstimate> ReadEstimates(const std::filesystem::path& estimates_csv);

}  // namespace cylpose::reports
