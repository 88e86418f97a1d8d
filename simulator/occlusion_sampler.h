#pragma once
// Occlusion on demand: occluders drawn at random, under placement constraints, until a paper
// link's true visible fraction (the merged visib_fract of frames.csv) falls in a band.
//
// A draw places one or two occluders, each of a kind from the target's list, on the line of
// sight from a camera (chosen in turn) to a point of the link that camera sees, a random share
// of the way, shifted sideways by up to its own half width: boxes and cylinders stand on the
// floor and reach near the line's height, a person stands on it, a table stands under it with
// one to three objects on its top, an operator stands back from it and reaches an arm into it.
// A draw is rejected when an occluder's bounds meet the robot's (each visual's, 2 cm wider) or
// come within 0.1 m of a camera. A draw's visibility is first estimated against the occluders'
// primitives (capsules, boxes, cylinders) along the rays that hit the link without them; only a
// draw within 0.05 of the band is checked exactly (Simulator::LinkVisibility, the renderer's own
// rays), and the first whose exact measure is in the band is kept. Every draw comes from
// (target seed, frame, try): the same occluders whatever the thread count.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/paper_link.h"
#include "simulator/occluder.h"
#include "simulator/simulator.h"

namespace cylpose::simulator {

enum class OccluderKind { kBox, kCylinder, kPerson, kTable, kArm };
// "box", "cylinder", "person", "table", "arm"; false for anything else.
bool ParseOccluderKind(const std::string& name, OccluderKind* kind);
const char* OccluderKindName(OccluderKind kind);

struct OcclusionTarget {
  PaperLink link{PaperLink::kShoulder};
  // What the band bounds, both ends included:
  //   kVisibleFraction   the merged visible fraction (BOP's visib_fract, frames.csv's
  //                      link<N>_visible_fraction): the robot's own links hide too, so a band
  //                      above what the posture shows unoccluded cannot be met (the UR5's link
  //                      2, half inside link 1's housing, shows at most about half);
  //   kOccludedFraction  the share of the link's visible pixels without the drawn occluders
  //                      that they hide: 1 - visible / visible without them.
  enum class Measure { kVisibleFraction, kOccludedFraction } measure{Measure::kVisibleFraction};
  double lo{0.0};
  double hi{1.0};
  std::vector<OccluderKind> kinds{OccluderKind::kBox, OccluderKind::kCylinder,
                                  OccluderKind::kPerson, OccluderKind::kTable, OccluderKind::kArm};
  // The chance that an occluder (a person's shirt, a table's objects) wears one of the robot's
  // paint colours: a colour confuser. 0: dull colours only.
  double confusers{0.0};
  std::uint64_t seed{1};
  int max_tries{2000};  // draws per frame before the band is called unreachable
  // A frame whose posture cannot meet this band: an error (the default), or it takes the next
  // target of the scenario's list that it can meet.
  bool next_when_unreachable{false};
};

// The scenario key of a measure: "visible_fraction" or "occluded_fraction".
const char* MeasureName(OcclusionTarget::Measure measure);

struct OcclusionDraw {
  bool found{false};
  std::vector<Occluder> occluders;  // the kept draw's, after the fixed ones
  int tries{0};  // draws made, the kept one included (0: the band is out of reach from the start)
  int exact_checks{0};            // of them, checked exactly
  double visible_fraction{0.0};   // the kept draw's exact merged visible fraction
  double occluded_fraction{0.0};  // and the share of the link it hid (see Measure)
};

// Draws occluders for `frame` at posture q_rad until `target` is met, on top of `fixed` (the
// scenario's own occluders, which stay). `paint_rgb`: the colours confusers take.
OcclusionDraw DrawOcclusion(Simulator& sim, int frame, const Eigen::VectorXd& q_rad,
                            const OcclusionTarget& target, const std::vector<Occluder>& fixed,
                            const std::vector<Eigen::Vector3d>& paint_rgb);

// The colours of the robot's paper links 2, 3 and 5 in `scene` (the paint hues).
std::vector<Eigen::Vector3d> PaintColours(const Scene& scene);

}  // namespace cylpose::simulator
