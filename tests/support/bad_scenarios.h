#pragma once
// Bad scenarios, one per validation rule, with the message each must give: shared by the
// loader's test and the command line's (exit code 2 and the same line).

#include <string>
#include <vector>

namespace cylpose::testing {

inline constexpr const char* kOnePosture = "postures:\n  - list: [[0, -90, 0, -90, 0, 0]]\n";

struct BadScenario {
  std::string yaml;     // written as s.yaml
  std::string message;  // what the error must say
};

// One case per validation rule of the scenario loader.
inline std::vector<BadScenario> BadScenarios() {
  return {
      {std::string(kOnePosture) + "colour: red\n", "s.yaml:3: colour: unknown key"},
      {"name: [1\n", "s.yaml:2: not valid YAML"},
      {"name: x\n", "s.yaml: postures: no postures given"},
      {"postures:\n  - list: [[0, -90, 0]]\n",
       "s.yaml:2: postures[0].list[0]: must be a list of 6 numbers"},
      {"postures:\n  - sweep: {joint: 7, from_deg: 0, to_deg: 1, step_deg: 1}\n",
       "s.yaml:2: postures[0].sweep.joint: must be 1 to 6"},
      {"postures:\n  - sweep: {joint: 1, from_deg: 0, to_deg: 1, step_deg: 0}\n",
       "s.yaml:2: postures[0].sweep.step_deg: must be > 0"},
      {"postures:\n  - sweep: {joint: 1, from_deg: abc, to_deg: 1, step_deg: 1}\n",
       "postures[0].sweep.from_deg: must be a number, got 'abc'"},
      {"postures:\n  - random: {count: 5, min_deg: [0,0,0,0,0,0], max_deg: [1,1,-1,1,1,1]}\n",
       "postures[0].random.max_deg: must be >= min_deg on every joint"},
      {std::string(kOnePosture) + "rig:\n  cameras:\n    - {name: a, position_m: [0, -1, 0.5], "
                                  "look_at_m: [0, 0, 0.3], fx_px: -5}\n",
       "s.yaml:5: rig.cameras[0].fx_px: must be > 0"},
      {std::string(kOnePosture) +
           "rig:\n  cameras:\n    - {name: a, position_m: [0, -1, 0.5], look_at_m: [0, 0, 0.3]}\n"
           "    - {name: a, position_m: [1, -1, 0.5], look_at_m: [0, 0, 0.3]}\n",
       "s.yaml: cameras[1].name: duplicate camera name 'a'"},
      {std::string(kOnePosture) +
           "rig:\n  cameras:\n    - {name: a, X_BC: [1,0,0,0, 0,1,0,0, 0,0,2,0, 0,0,0,1]}\n",
       "rig.cameras[0].X_BC: is not a rigid transform"},
      {std::string(kOnePosture) + "rig: {sensor: realsense}\n",
       "s.yaml:3: rig.sensor: unknown sensor model 'realsense'"},
      {std::string(kOnePosture) + "rig: {noise: {axial: kinect_v3}}\n",
       "rig.noise.axial: unknown noise model 'kinect_v3'"},
      {std::string(kOnePosture) + "rig: {noise: {flying_probability: 2}}\n",
       "s.yaml:3: rig.noise.flying_probability: must be in [0"},
      {std::string(kOnePosture) + "rig: {colour: {shininess: 0}}\n",
       "s.yaml:3: rig.colour.shininess: must be in [1"},
      {std::string(kOnePosture) + "rig: {colour: {registration: maybe}}\n",
       "rig.colour.registration"},
      {std::string(kOnePosture) + "rig: {noise: {multipath_scale: -1}}\n",
       "s.yaml:3: rig.noise.multipath_scale: must be in [0"},
      {std::string(kOnePosture) + "rig: {noise: {multipath: often}}\n", "rig.noise.multipath"},
      {std::string(kOnePosture) + "rig: {colour: {glare: true}}\n",
       "rig.colour.glare: unknown key"},
      {std::string(kOnePosture) + "rig: {preset: lab}\n", "rig.preset: unknown preset"},
      {std::string(kOnePosture) + "methods: [original, magic]\n",
       "s.yaml:3: methods[1]: unknown method 'magic'"},
      {std::string(kOnePosture) +
           "gates: [{name: g, method: proposed, metric: q1.mae_deg, op: '=', threshold: 1}]\n",
       "gates[0].op: must be <=, <, >= or >"},
      {std::string(kOnePosture) +
           "methods: [original]\ngates: [{name: g, method: proposed, metric: "
           "q1.mae_deg, op: '<', threshold: 1}]\n",
       "s.yaml:4: gates: gate 'g' names method 'proposed', which the scenario does not run"},
      // Metrics are checked when the scenario is read, not after every frame has run.
      {std::string(kOnePosture) +
           "gates: [{name: g, method: proposed, metric: q9.mae_deg, op: '<', threshold: 1}]\n",
       "s.yaml:3: gates[0].metric: unknown metric 'q9.mae_deg' for proposed"},
      {std::string(kOnePosture) +
           "gates: [{name: g, method: proposed, metric: q4.mae_deg, op: '<', threshold: 1}]\n",
       "s.yaml:3: gates[0].metric: unknown metric 'q4.mae_deg' for proposed"},
      {std::string(kOnePosture) +
           "gates: [{name: g, method: proposed, metric: q1.median_deg, op: '<', threshold: 1}]\n",
       "s.yaml:3: gates[0].metric: unknown metric 'q1.median_deg' for proposed"},
      {std::string(kOnePosture) +
           "gates: [{name: g, method: magic, metric: q1.mae_deg, op: '<', threshold: 1}]\n",
       "s.yaml:3: gates[0].method: unknown method 'magic'"},
      // A relative speed gate needs its reference, run in the same scenario.
      {std::string(kOnePosture) +
           "gates: [{name: g, method: proposed, metric: speedup, op: '>', threshold: 1}]\n",
       "s.yaml:3: gates[0].speedup_vs: goes with metric speedup, and speedup with it"},
      {std::string(kOnePosture) +
           "gates: [{name: g, method: proposed, metric: speedup, speedup_vs: original/slow, "
           "op: '>', threshold: 1}]\n",
       "gates[0].speedup_vs: unknown implementation 'slow'"},
      {std::string(kOnePosture) +
           "methods: [proposed]\ngates: [{name: g, method: proposed, metric: speedup, "
           "speedup_vs: proposed/pcl_reference, op: '>', threshold: 1}]\n",
       "s.yaml:4: gates: gate 'g' is timed against 'proposed/pcl_reference', which the scenario "
       "does not run"},
      {std::string(kOnePosture) + "methods: [proposed/fastest]\n",
       "s.yaml:3: methods[0]: unknown implementation 'fastest'"},
      {std::string(kOnePosture) + "scene: {operator: {height_m: 1.8}}\n",
       "scene.operator.path: needs a list"},
      {std::string(kOnePosture) + "scene: {occluders: [{kind: crate, position_m: [0, 0, 0]}]}\n",
       "s.yaml:3: scene.occluders[0].kind: must be box, cylinder, person or table"},
      {std::string(kOnePosture) + "scene: {occluders: [{kind: box, position_m: [0, 0, 0]}]}\n",
       "s.yaml:3: scene.occluders[0].size_m: is missing"},
      {std::string(kOnePosture) +
           "scene: {occluders: [{kind: box, size_m: [1, 0, 1], position_m: [0, 0, 0]}]}\n",
       "s.yaml:3: scene.occluders[0].size_m: must be a finite number > 0"},
      {std::string(kOnePosture) + "occlusion: {link: 9, visible_fraction: [0, 1]}\n",
       "s.yaml:3: occlusion.link: must be 1 to 8"},
      {std::string(kOnePosture) + "occlusion: {link: 3}\n",
       "s.yaml:3: occlusion: needs exactly one of visible_fraction, occluded_fraction"},
      {std::string(kOnePosture) + "occlusion: [{link: 3, visible_fraction: [0.8, 0.4]}]\n",
       "s.yaml:3: occlusion[0].visible_fraction: must be [lo, hi] with 0 <= lo <= hi <= 1"},
      {std::string(kOnePosture) +
           "occlusion: {link: 3, occluded_fraction: [0, 1], occluders: [box, crate]}\n",
       "s.yaml:3: occlusion.occluders[1]: must be box, cylinder, person, table or arm"},
      {std::string(kOnePosture) + "occlusion: {link: 3, occluded_fraction: [0, 1], confusers: 2}\n",
       "s.yaml:3: occlusion.confusers: must be a chance in [0, 1]"},
      {std::string(kOnePosture) +
           "occlusion: {link: 3, occluded_fraction: [0, 1], unreachable: skip}\n",
       "s.yaml:3: occlusion.unreachable: must be error or next"},
      {std::string(kOnePosture) + "calibration_error: {rotation_deg: -1}\n",
       "calibration_error.rotation_deg: must be in [0, 90]"},
      {std::string(kOnePosture) + "robot: missing.urdf\n", "s.yaml:3: robot: file not found"},
      {std::string(kOnePosture) + "include: nowhere.yaml\n", "nowhere.yaml: file not found"},
  };
}

}  // namespace cylpose::testing
