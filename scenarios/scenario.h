#pragma once
// A scenario: which robot, which rig and sensor, which scene, which postures, which methods and
// which gates. Read from YAML (yaml-cpp, kept out of this header):
//
//   name: paper_table1
//   include: base.yaml            # optional: start from another scenario, then override
//   robot: ../robots/ur5/ur5.urdf # relative to this file; default: the shipped UR5
//   seed: 1
//   rig:
//     sensor: kinect_v2           # or kinect_v1; resets the noise to the model's defaults
//     preset: paper               # the paper's two cameras, or:
//     cameras: [{name: c1, position_m: [x, y, z], look_at_m: [x, y, z]}, {name: c2, X_BC: [16]}]
//     noise: {axial: kinect_v2, axial_scale: 1, lateral: true, flying_pixels: true,
//             dropouts: true, amplitude_threshold: 0.02, colour_sigma: 3,
//             multipath: false, multipath_scale: 1}   # multipath: off by default
//     colour: {registration: false, baseline_m: 0.052, registration_error_px: 1,
//              specular: false, specular_reflectance: 0.04, shininess: 100, shadows: false,
//              exposure: false, exposure_sigma: 0.1, white_balance_sigma: 0.03,
//              paint_variation: false, paint_sigma: 0.1, paint_scale_m: 0.02}
//                                 # the lab's colour, each artefact off by default
//                                 # (simulator/sensor.h ColourOptions, with the sources)
//   scene:
//     floor: true
//     operator: {height_m: 1.75, path: [[x, y, yaw_deg], ...]}   # feet on the floor; the path
//                                                                # runs once over the frames
//     occluders:                  # in every frame; position_m: the middle of what it stands on
//       - {kind: box, size_m: [x, y, z], position_m: [x, y, z], yaw_deg: 0, rgb: [r, g, b]}
//       - {kind: cylinder, radius_m: 0.1, height_m: 1, position_m: [x, y, z], rgb: [...]}
//       - {kind: person, height_m: 1.75, position_m: [x, y, z], yaw_deg: 0, rgb: [...]}  # shirt
//       - {kind: table, size_m: [l, w], height_m: 0.75, position_m: [...], yaw_deg: 0, rgb: [...]}
//   occlusion:                    # occluders drawn per frame until a link's visibility is in a
//                                 # band (simulator/occlusion_sampler.h); one target or a list,
//                                 # frame f taking target f mod (their number)
//     - {link: 3, visible_fraction: [0.4, 0.8],   # or occluded_fraction: [lo, hi]
//        occluders: [box, cylinder, person, table, arm], confusers: 0.3, seed: 11,
//        max_tries: 2000, unreachable: error}   # or next: a frame that cannot meet the band
//                                               # takes the next target it can meet
//   calibration_error: {rotation_deg: 0, translation_m: 0}
//   calibration_uncertainty: {rotation_deg: 1, translation_m: 0.01, refine: true}
//                                 # what the rig's calibration claims (one sigma per camera):
//                                 # model_fit's camera refinement and its prior
//   postures:                     # concatenated in order
//     - sweep: {joint: 1, from_deg: -90, to_deg: 90, step_deg: 1, rest_deg: [0, -90, 0, -90, 0, 0]}
//     - random: {count: 20, seed: 3, min_deg: [6 numbers], max_deg: [6 numbers]}
//     - list: [[q1, ..., q6], ...]
//   methods: [original, proposed]
//   gates: [{name: q1 accuracy, method: proposed, metric: q1.mae_deg, op: "<=", threshold: 1}]
//
// An included file's keys are applied first, then this file's: a key present here replaces the
// included value (maps key by key, lists whole). Unknown keys are errors. Every error is an
// InputError "file:line: field: what".

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "reports/gates.h"
#include "simulator/occluder.h"
#include "simulator/occlusion_sampler.h"
#include "simulator/rig.h"
#include "simulator/scene.h"

namespace cylpose::scenarios {

struct OperatorSpec {
  bool enabled{false};
  double height_m{1.75};
  std::vector<Eigen::Isometry3d> path;  // feet frames on the floor
};

struct Scenario {
  std::string name;
  std::filesystem::path source;      // the top-level file
  std::filesystem::path robot_urdf;  // resolved
  std::uint64_t seed{1};
  simulator::Rig rig;  // nominal
  simulator::SceneOptions scene;
  OperatorSpec operator_spec;
  simulator::CalibrationError calibration_error;
  // The stated calibration uncertainty, model_fit's camera refinement's prior (and whether it
  // refines at all); not what the simulator injects (calibration_error).
  struct CalibrationUncertainty {
    double rotation_deg{1.0};
    double translation_m{0.01};
    bool refine{true};
  } calibration_uncertainty;
  std::vector<Eigen::VectorXd> postures_rad;  // one per frame
  std::vector<int> swept_joint;               // per frame: the joint (1-6) its sweep moves, or 0
  std::vector<simulator::Occluder> fixed_occluders;  // scene.occluders
  struct Occlusion {
    simulator::OcclusionTarget target;
    std::string where;  // "file:line" of the target, for the error of a band out of reach
    std::string field;  // "occlusion[k]"
  };
  std::vector<Occlusion> occlusion;
  std::vector<std::string> methods{"original", "proposed"};
  std::vector<reports::Gate> gates;

  int num_frames() const { return static_cast<int>(postures_rad.size()); }
  // The occluders at a frame: the operator moved along its path, then the fixed ones (without the
  // ones an occlusion target draws: harness/occlusion_plan.h).
  std::vector<simulator::Occluder> OccludersAt(int frame) const;
  // The index of a frame's first occlusion target, frame mod their number; -1 without targets.
  int OcclusionAt(int frame) const {
    return occlusion.empty() ? -1 : frame % static_cast<int>(occlusion.size());
  }
};

Scenario LoadScenario(const std::filesystem::path& path);

}  // namespace cylpose::scenarios
