#pragma once
// One view's colour image with the fitted cylinders drawn on it (OpenCV): for each cylinder the
// method fitted, its axis segment and its two silhouette lines in the link's paint colour, and
// a caption with the estimated and true angles.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/joint_estimate.h"
#include "core/observation.h"

namespace cylpose::reports {

// PNG bytes; empty when the view has no colour image.
std::vector<std::uint8_t> OverlayPng(const View& view, const JointEstimate& estimate,
                                     const JointDeg& truth_deg, const std::string& caption);

}  // namespace cylpose::reports
