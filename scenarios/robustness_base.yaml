# The base of the robustness sweeps (scripts/robustness): 100 random postures in the paper's
# ranges, wrist at the paper's rest, paper rig, Kinect v2 noise, no operator. The sweeps vary the
# axial noise's scale and the calibration error on top of it.
name: robustness_base
seed: 31
rig: {preset: paper}
postures:
  - random: {count: 100, seed: 32, min_deg: [-90, -180, -90, -90, 0, 0], max_deg: [90, 0, 90, -90, 0, 0]}
methods: [original, proposed, model_fit]
