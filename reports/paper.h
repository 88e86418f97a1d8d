#pragma once
// The figures Shi et al. 2019 report for the proposed method against the original (DESIGN.md
// section 3), written once: summary.json, report.md and the command line compare with these.

namespace cylpose::reports {

constexpr double kPaperMaeReductionPct = 27.97;  // average error, proposed vs original
constexpr double kPaperStdReductionPct = 54.21;  // sample standard deviation of the error
constexpr const char* kPaperSpeed = "about 6 -> 5 frames/s";  // original -> proposed

}  // namespace cylpose::reports
